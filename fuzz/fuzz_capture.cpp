// libFuzzer target: the annotation's input files as they arrive from a lab: cameras.json,
// EasyMocap's intri.yml / extri.yml, OpenPose / COCO-WholeBody keypoint JSON, MoCap marker
// JSON and Motive CSV. The readers take paths, so each input is written to a file in a
// folder of its own (under $TMPDIR) first. The first byte picks the reader.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "oakink/annotate/io.hpp"
#include "oakink/annotate/mocap.hpp"
#include "oakink/core/errors.hpp"

namespace {

std::string folder() {
  static const std::string dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("oakink-fuzz-capture-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d.string();
  }();
  return dir;
}

void write(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data), std::streamsize(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  using namespace oakink::annotate;
  const std::string d = folder();
  const std::uint8_t pick = data[0] % 6;
  ++data;
  --size;
  try {
    switch (pick) {
      case 0:
        write(d + "/cameras.json", data, size);
        (void)read_cameras_json(d + "/cameras.json");
        break;
      case 1: {  // intri.yml from the first half, extri.yml from the second
        write(d + "/intri.yml", data, size / 2);
        write(d + "/extri.yml", data + size / 2, size - size / 2);
        (void)read_easymocap_cameras(d + "/intri.yml", d + "/extri.yml");
        break;
      }
      case 2:
        write(d + "/kp.json", data, size);
        (void)read_keypoints_file(d + "/kp.json", oakink::hand::Side::Right);
        break;
      case 3:
        write(d + "/kp.json", data, size);
        (void)read_keypoints_file(d + "/kp.json", oakink::hand::Side::Left, KeypointFormat::Auto);
        break;
      case 4:
        write(d + "/markers.json", data, size);
        (void)read_markers_json(d + "/markers.json");
        break;
      default:
        write(d + "/take.csv", data, size);
        (void)read_mocap_csv(d + "/take.csv");
        break;
    }
  } catch (const oakink::Error&) {
  }
  return 0;
}
