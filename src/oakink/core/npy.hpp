#pragma once
// A small strict reader of numpy's .npy files and .npz archives (the format of numpy's
// `lib/format.py`, versions 1.0-3.0; .npz = a ZIP of .npy members, stored or deflated).
//
// Accepted: little-endian float32 ("<f4") and float64 ("<f8") arrays in C order, of any
// shape (0-d included), and little-endian integer arrays ("|i1", "|u1", "<i2", "<u2", "<i4",
// "<u4", "<i8", "<u8") whose values are converted to double exactly: an integer of magnitude
// above 2^53 is refused rather than rounded. Everything else is refused with an IOError
// naming the file (and .npz key) and what was found: object arrays (pickled Python objects,
// never executed), structured or string dtypes, booleans, float16, big-endian data, Fortran
// order, a data section whose size does not match the shape.
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

namespace oakink {

struct NpyArray {
  std::string dtype;                // as written in the file, e.g. "<f8"
  std::vector<std::int64_t> shape;  // empty for a 0-d array
  std::vector<double> values;       // all elements in C (row-major) order, converted exactly

  std::int64_t size() const;        // number of elements (1 for a 0-d array)
  std::string shape_str() const;    // numpy's spelling, e.g. "(4096, 3)"
};

// A float32 / float64 .npy array's elements where they are (a mapped file, an archive's
// stored member): no copy. Valid while those bytes are.
struct NpyView {
  std::string dtype;                // "<f4" or "<f8"
  std::vector<std::int64_t> shape;
  int itemsize = 8;
  const std::uint8_t* data = nullptr;

  std::int64_t size() const;
  double at(std::size_t i) const;   // element i in C order
};
// The checks of parse_npy, for float arrays only (an integer array is refused).
NpyView view_npy(std::span<const std::uint8_t> bytes, const std::string& what);

// Parses the bytes of one .npy file; `what` names it in messages (e.g. "bps.npz:basis").
NpyArray parse_npy(std::span<const std::uint8_t> bytes, const std::string& what);
// Reads a .npy file. Throws IOError.
NpyArray read_npy(const std::string& path);
// Every array of a .npz archive, by key (the member name without ".npy"). Throws IOError,
// also for members that are not .npy files.
std::map<std::string, NpyArray> read_npz(const std::string& path);
// One array of a .npz archive; IOError listing the keys present when `key` is absent.
NpyArray read_npz_array(const std::string& path, const std::string& key);

// Writes a little-endian float64 ("<f8") C-order .npy file (format 1.0) that numpy.load reads
// and read_npy reads back exactly. \pre values.size() == product of shape. Throws IOError.
void write_npy(const std::string& path, const std::vector<std::int64_t>& shape, const std::vector<double>& values);

// A stored (uncompressed) .npz of float64 arrays, keys in sorted order, that numpy.load reads
// (and read_npz), written to path.tmp and renamed. \pre each member's values fit its shape
struct NpzMember {
  std::vector<std::int64_t> shape;
  std::vector<double> values;
};
void write_npz(const std::string& path, const std::map<std::string, NpzMember>& arrays);

// Throws IOError "WHAT: expected shape (...), found (...)" unless array.shape == expected.
void require_shape(const NpyArray& array, const std::vector<std::int64_t>& expected, const std::string& what);

}  // namespace oakink
