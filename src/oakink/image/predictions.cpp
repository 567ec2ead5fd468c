#include "oakink/image/predictions.hpp"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"
#include "oakink/core/zip.hpp"

namespace oakink::image {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string shape_text(const std::vector<std::int64_t>& shape) {
  NpyArray a;
  a.shape = shape;
  return a.shape_str();
}

void check_finite(const double* v, std::size_t n, const std::string& stem, const char* field) {
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" row " + std::to_string(i / 3) +
                              " is not finite");
}

// rows x 3 numbers of a JSON prediction's field (rows = 0: any number of rows).
Points json_rows(const json& p, const char* field, int rows, const std::string& stem) {
  const auto it = p.find(field);
  if (it == p.end()) throw InvalidInputError("prediction of sample " + stem + " has no \"" + field + "\"");
  const json& a = *it;
  if (!a.is_array() || (rows > 0 && int(a.size()) != rows) || a.empty())
    throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" must be " +
                            (rows > 0 ? std::to_string(rows) : std::string("V")) + " x 3 numbers, not " +
                            (a.is_array() ? std::to_string(a.size()) + " rows" : a.type_name()));
  Points out(Eigen::Index(a.size()), 3);
  for (std::size_t r = 0; r < a.size(); ++r) {
    if (!a[r].is_array() || a[r].size() != 3)
      throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" row " + std::to_string(r) +
                              " is not 3 numbers");
    for (int c = 0; c < 3; ++c) {
      if (!a[r][c].is_number())
        throw InvalidInputError("prediction of sample " + stem + ": \"" + field + "\" row " + std::to_string(r) +
                                " holds " + a[r][c].dump() + ", not a number");
      out(Eigen::Index(r), c) = a[r][c].get<double>();
    }
  }
  check_finite(out.data(), std::size_t(out.size()), stem, field);
  return out;
}

}  // namespace

struct Predictions::Source {
  enum class Form { Json, Npz, Anno } form = Form::Json;
  json doc;                                  // Json
  std::optional<ZipArchive> zip;             // Npz: the mapped archive
  std::map<std::string, NpyArray> owned;     // Npz: deflated members, converted
  std::map<std::string, NpyView> arrays;     // Npz: every member, in place
  std::optional<Dataset> anno;               // Anno: one folder
  std::vector<std::unique_ptr<Dataset>> fit_folders;      // Anno: a fit root's folders
  std::map<std::pair<std::string, int>, const Dataset*> fits;  // by (seq id, sbj_flag) of their samples
  std::size_t n = 0;                         // Npz rows
  std::int64_t verts = 0;                    // Npz: V
};

Predictions::Predictions(const std::string& path, const std::vector<SampleKey>& samples)
    : path_(path), source_(std::make_unique<Source>()) {
  Source& s = *source_;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    s.form = Source::Form::Anno;
    if (fs::is_directory(fs::path(path) / "anno", ec) || fs::is_directory(fs::path(path) / "image" / "anno", ec)) {
      s.anno.emplace(path);
      return;
    }
    // The root of `annotate fit --capture ROOT`: <folder>/oakink_image/anno per sequence (a
    // handover's receiver has a folder of its own), found by the samples it holds.
    for (const auto& e : fs::directory_iterator(path))
      if (fs::is_directory(e.path() / "oakink_image" / "anno", ec)) {
        s.fit_folders.push_back(std::make_unique<Dataset>((e.path() / "oakink_image").string()));
        for (const SampleKey& k : s.fit_folders.back()->samples())
          s.fits.emplace(std::make_pair(k.seq_id(), k.subject_flag), s.fit_folders.back().get());
      }
    if (s.fits.empty())
      throw IOError("prediction folder " + path + " has no anno/ (an annotation layout) and no <sequence>/oakink_image/anno "
                    "(the output of `oakink annotate fit --capture ROOT`)");
    return;
  }
  if (!fs::is_regular_file(path, ec)) throw IOError("prediction file " + path + " does not exist");
  if (fs::path(path).extension() == ".npz") {
    s.form = Source::Form::Npz;
    // Mapped, and stored members read in place: 77,000 samples with vertices are 1.4 GB.
    s.zip.emplace(ZipArchive::map(path));
    for (const ZipEntry& e : s.zip->entries()) {
      if (e.name.size() < 5 || e.name.compare(e.name.size() - 4, 4, ".npy") != 0) continue;
      const std::string key = e.name.substr(0, e.name.size() - 4);
      if (e.method == 0) {
        s.arrays[key] = view_npy(s.zip->stored_view(e), path + ":" + key);
      } else {  // np.savez_compressed: inflated and converted
        const NpyArray& a = s.owned[key] = parse_npy(s.zip->read(e), path + ":" + key);
        NpyView v;
        v.dtype = "<f8";
        v.shape = a.shape;
        v.data = reinterpret_cast<const std::uint8_t*>(a.values.data());
        s.arrays[key] = v;
      }
    }
    const auto need = [&](const char* key, std::int64_t rows) {
      const auto it = s.arrays.find(key);
      if (it == s.arrays.end()) return false;
      const NpyView& a = it->second;
      if (a.shape.size() != 3 || a.shape[0] != std::int64_t(samples.size()) || (rows > 0 && a.shape[1] != rows) ||
          a.shape[1] < 1 || a.shape[2] != 3)
        throw InvalidInputError("prediction file " + path + ": \"" + key + "\" has shape " + shape_text(a.shape) + "; expected (" +
                                std::to_string(samples.size()) + ", " + (rows > 0 ? std::to_string(rows) : "V") +
                                ", 3), one row per sample of the split's test list, in its order");
      return true;
    };
    if (!need("joints", 21))
      throw InvalidInputError("prediction file " + path + " has no \"joints\" array (N, 21, 3)");
    if (need("verts", 0)) s.verts = s.arrays.at("verts").shape[1];
    need("corners", 8);
    s.n = samples.size();
    return;
  }
  try {
    s.doc = json::parse(read_file(path, "prediction file"));
  } catch (const json::exception& e) {
    throw IOError("prediction file " + path + " is not valid JSON (" + e.what() + ")");
  }
  if (!s.doc.is_object())
    throw InvalidInputError("prediction file " + path + ": expected an object {\"<sample stem>\": {\"joints\": 21 x 3, "
                            "\"verts\": V x 3, \"corners\": 8 x 3}, ...} (camera frame, metres), or an .npz");
}

Predictions::~Predictions() = default;
Predictions::Predictions(Predictions&&) noexcept = default;
Predictions& Predictions::operator=(Predictions&&) noexcept = default;

std::string Predictions::form() const {
  switch (source_->form) {
    case Source::Form::Json: return "json";
    case Source::Form::Npz: return "npz";
    case Source::Form::Anno: return "annotation folder";
  }
  return "";
}

Prediction Predictions::get(std::size_t index, const SampleKey& key) const {
  const Source& s = *source_;
  const std::string stem = key.stem();
  Prediction p;
  switch (s.form) {
    case Source::Form::Json: {
      const auto it = s.doc.find(stem);
      if (it == s.doc.end())
        throw InvalidInputError("prediction file " + path_ + " has no prediction for sample " + stem);
      if (!it->is_object()) throw InvalidInputError("prediction of sample " + stem + " is not an object");
      p.joints = json_rows(*it, "joints", 21, stem);
      if (it->contains("verts")) p.verts = json_rows(*it, "verts", 0, stem);
      if (it->contains("corners")) p.corners = Corners8(json_rows(*it, "corners", 8, stem));
      break;
    }
    case Source::Form::Npz: {
      if (index >= s.n) throw InvalidInputError("prediction file " + path_ + " has no row " + std::to_string(index));
      const auto rows = [&](const char* field, std::size_t n) {
        const NpyView& a = s.arrays.at(field);
        std::vector<double> v(n);
        for (std::size_t i = 0; i < n; ++i) v[i] = a.at(index * n + i);
        check_finite(v.data(), n, stem, field);
        return v;
      };
      const std::vector<double> j = rows("joints", 63);
      p.joints = Eigen::Map<const Joints21>(j.data());
      if (s.verts > 0) {
        const std::vector<double> v = rows("verts", std::size_t(s.verts) * 3);
        p.verts = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(v.data(), s.verts, 3);
      }
      if (s.arrays.count("corners")) p.corners = Eigen::Map<const Corners8>(rows("corners", 24).data());
      break;
    }
    case Source::Form::Anno: {
      try {
        const Dataset* d = s.anno ? &*s.anno : nullptr;
        if (!d) {
          const auto it = s.fits.find({key.seq_id(), key.subject_flag});
          if (it == s.fits.end())
            throw IOError("no fit of sequence " + key.seq_id() + (key.subject_flag ? " (the receiver's hand)" : "") +
                          " (no <folder>/oakink_image/anno holds its samples)");
          d = it->second;
        }
        p.joints = d->hand_joints(key);
        p.verts = d->hand_verts(key);
      } catch (const IOError& e) {
        throw InvalidInputError("prediction folder " + path_ + ": " + e.what());
      }
      break;
    }
  }
  return p;
}

}  // namespace oakink::image
