// The .npy / .npz reader against hand-written bytes (every header field chosen here) and,
// when python3 with numpy is present, against files numpy itself wrote.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "testing/npy_fixtures.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/core/npy.hpp"
#include "oakink/core/zip.hpp"
#include "testing/testing.hpp"

namespace oakink {
namespace {

using test::Bytes;

Bytes doubles(const std::vector<double>& v) {
  Bytes b;
  test::append_values(b, v);
  return b;
}

// The IOError message parse_npy gives for these bytes ("" when it parses).
std::string npy_error(const Bytes& b, const std::string& what = "x.npy") {
  try {
    parse_npy(b, what);
  } catch (const IOError& e) {
    return e.what();
  }
  return "";
}

TEST(Npy, ReadsFloat64AndFloat32InCOrder) {
  const NpyArray a = parse_npy(test::npy(test::header("<f8", "(2, 3)"), doubles({1, 2, 3, 4, 5, 6.25})), "a.npy");
  EXPECT_EQ(a.dtype, "<f8");
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(a.shape_str(), "(2, 3)");
  EXPECT_EQ(a.values, (std::vector<double>{1, 2, 3, 4, 5, 6.25}));

  Bytes f;
  test::append_values(f, std::vector<float>{0.1f, -2.5f, 3e-8f});
  const NpyArray b = parse_npy(test::npy("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }", f), "b.npy");
  EXPECT_EQ(b.shape_str(), "(3,)");
  EXPECT_EQ(b.values, (std::vector<double>{double(0.1f), -2.5, double(3e-8f)}));
}

TEST(Npy, ReadsZeroDimensionalAndVersion2AndIntegers) {
  const NpyArray s = parse_npy(test::npy(test::header("<f8", "()"), doubles({42})), "s.npy");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.size(), 1);
  EXPECT_EQ(s.values[0], 42);

  const NpyArray v2 = parse_npy(test::npy(test::header("<f8", "(1,)"), doubles({7}), 2), "v2.npy");
  EXPECT_EQ(v2.values[0], 7);

  Bytes i;
  test::append_values(i, std::vector<std::int64_t>{-3, 0, 9007199254740992LL});
  EXPECT_EQ(parse_npy(test::npy(test::header("<i8", "(3,)"), i), "i.npy").values,
            (std::vector<double>{-3, 0, 9007199254740992.0}));
  Bytes u = {255, 0, 7};
  EXPECT_EQ(parse_npy(test::npy(test::header("|u1", "(3,)"), u), "u.npy").values, (std::vector<double>{255, 0, 7}));
  // 2^53 + 1 has no exact double: refused, not rounded.
  Bytes big;
  test::append_values(big, std::vector<std::int64_t>{9007199254740993LL});
  EXPECT_NE(npy_error(test::npy(test::header("<i8", "(1,)"), big)).find("not exact"), std::string::npos);
}

TEST(Npy, RefusesWhatItDoesNotRead) {
  const Bytes eight = doubles({1});
  struct Case {
    Bytes bytes;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {test::npy(test::header("|O", "(1,)"), eight), "object array"},
      {test::npy(test::header(">f8", "(1,)"), eight), "big-endian"},
      {test::npy(test::header("<f8", "(1,)", true), eight), "Fortran"},
      {test::npy(test::header("<c16", "(1,)"), doubles({1, 2})), "complex"},
      {test::npy(test::header("<f2", "(4,)"), eight), "'<f2'"},
      {test::npy(test::header("|b1", "(8,)"), eight), "boolean"},
      {test::npy("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (1,), }", eight), "structured"},
      {test::npy(test::header("<f8", "(2,)"), eight), "data section has 8 bytes"},
      {test::npy("{'descr': '<f8', 'shape': (1,), }", eight), "lacks"},
      {test::npy("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), 'extra': 1, }", eight), "unexpected key"},
      {Bytes{'N', 'U', 'M', 'P', 'Y', 0, 0, 0, 0, 0, 0}, "magic"},
  };
  for (const Case& c : cases) {
    const std::string msg = npy_error(c.bytes, "f.npz:key");
    EXPECT_NE(msg.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << msg;
    EXPECT_EQ(msg.rfind("f.npz:key: ", 0), 0u) << msg;
  }
}

TEST(Npz, ReadsStoredMembersAndNamesMissingKeys) {
  const std::string dir = oakink::testing::temp_dir();
  const std::string path = dir + "/a.npz";
  test::write_file(path, test::zip_stored({{"basis.npy", test::npy(test::header("<f8", "(1, 3)"), doubles({1, 2, 3}))},
                                           {"w.npy", test::npy(test::header("<f8", "(2,)"), doubles({4, 5}))}}));
  const auto all = read_npz(path);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all.at("basis").values, (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(read_npz_array(path, "w").values, (std::vector<double>{4, 5}));
  try {
    read_npz_array(path, "nope");
    FAIL() << "no error for a missing key";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("no array 'nope'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("basis.npy, w.npy"), std::string::npos) << e.what();
  }
  // A bad member is named with its key.
  test::write_file(path, test::zip_stored({{"obj.npy", test::npy(test::header("|O", "(1,)"), doubles({0}))}}));
  try {
    read_npz(path);
    FAIL() << "object array accepted";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":obj: found an object array"), std::string::npos) << e.what();
  }
  try {
    require_shape(all.at("basis"), {4096, 3}, "bps.npz:basis");
    FAIL();
  } catch (const IOError& e) {
    EXPECT_STREQ(e.what(), "bps.npz:basis: expected shape (4096, 3), found (1, 3)");
  }
}

TEST(Zip, DetectsCorruptionAndUnsupportedMembers) {
  Bytes z = test::zip_stored({{"a.npy", test::npy(test::header("<f8", "(1,)"), doubles({1}))}});
  Bytes flipped = z;
  flipped[30 + 5 + 64] ^= 0x01;  // the first data byte of the member: its CRC no longer matches
  const ZipArchive archive(flipped, "flipped.zip");
  EXPECT_THROW(archive.read(archive.entries()[0]), IOError);

  Bytes method = z;
  const std::size_t central = z.size() - 22 - (46 + 5);
  method[central + 10] = 12;  // bzip2
  try {
    ZipArchive(method, "bz.zip");
    FAIL();
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("compression method 12"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ZipArchive(Bytes(z.begin(), z.begin() + 40), "cut.zip"), IOError);
  EXPECT_THROW(ZipArchive(Bytes(10, 0), "tiny.zip"), IOError);
}

TEST(Npz, ReadsFilesNumpyWrote) {
  const auto py = test::find_python("import numpy");
  if (!py) GTEST_SKIP() << "python3 with numpy not found: the numpy-written .npz fixtures are made at test time";
  const std::string dir = oakink::testing::temp_dir();
  const std::string script =
      "import numpy as np, sys\n"
      "d = sys.argv[1]\n"
      "a = np.arange(12, dtype=np.float64).reshape(4, 3) / 7\n"
      "b = np.linspace(-1, 1, 5).astype(np.float32)\n"
      "np.savez(d + '/plain.npz', basis=a, b=b)\n"
      "np.savez_compressed(d + '/deflated.npz', basis=a, b=b)\n"
      "np.save(d + '/one.npy', a)\n"
      "np.save(d + '/fortran.npy', np.asfortranarray(a))\n"
      "np.save(d + '/ints.npy', np.array([1, 2], dtype=np.int32))\n";
  test::write_file(dir + "/make.py", Bytes(script.begin(), script.end()));
  ASSERT_EQ(std::system(("'" + *py + "' '" + dir + "/make.py' '" + dir + "'").c_str()), 0);
  std::vector<double> a(12), b(5);
  for (int i = 0; i < 12; ++i) a[std::size_t(i)] = i / 7.0;
  for (int i = 0; i < 5; ++i) b[std::size_t(i)] = double(float(-1 + 0.5 * i));
  for (const char* name : {"plain.npz", "deflated.npz"}) {
    const auto arrays = read_npz(dir + "/" + name);
    EXPECT_EQ(arrays.at("basis").shape, (std::vector<std::int64_t>{4, 3})) << name;
    EXPECT_EQ(arrays.at("basis").values, a) << name;
    EXPECT_EQ(arrays.at("b").dtype, "<f4") << name;
    EXPECT_EQ(arrays.at("b").values, b) << name;
  }
  EXPECT_EQ(read_npy(dir + "/one.npy").values, a);
  EXPECT_EQ(read_npy(dir + "/ints.npy").values, (std::vector<double>{1, 2}));
  EXPECT_THROW(read_npy(dir + "/fortran.npy"), IOError);
}

// write_npz: what it writes reads back here exactly and numpy.load reads the same values.
TEST(Npz, WrittenArchivesReadBackAndNumpyReadsThem) {
  const std::string dir = oakink::testing::temp_dir();
  std::vector<double> joints(2 * 21 * 3), corners(2 * 8 * 3);
  for (std::size_t i = 0; i < joints.size(); ++i) joints[i] = 0.001 * double(i) - 0.05;
  for (std::size_t i = 0; i < corners.size(); ++i) corners[i] = 1.0 / (1.0 + double(i));
  write_npz(dir + "/pred.npz", {{"joints", {{2, 21, 3}, joints}}, {"corners", {{2, 8, 3}, corners}}});
  const auto back = read_npz(dir + "/pred.npz");
  EXPECT_EQ(back.at("joints").shape, (std::vector<std::int64_t>{2, 21, 3}));
  EXPECT_EQ(back.at("joints").values, joints);
  EXPECT_EQ(back.at("corners").values, corners);
  EXPECT_FALSE(std::filesystem::exists(dir + "/pred.npz.tmp"));
  EXPECT_THROW(write_npz(dir + "/bad.npz", {{"x", {{2, 3}, {1, 2, 3}}}}), IOError);  // 3 values for 6 elements
  const auto py = test::find_python("import numpy");
  if (!py) GTEST_SKIP() << "python3 with numpy not found: numpy.load of the written archive is not checked";
  const std::string script =
      "import numpy as np, sys\n"
      "z = np.load(sys.argv[1] + '/pred.npz')\n"
      "assert sorted(z.files) == ['corners', 'joints'], z.files\n"
      "j = z['joints']\n"
      "assert j.shape == (2, 21, 3) and j.dtype == np.float64\n"
      "assert (j.ravel() == np.arange(126) * 0.001 - 0.05).all()\n"
      "assert (z['corners'].ravel() == 1.0 / (1.0 + np.arange(48))).all()\n";
  test::write_file(dir + "/check.py", Bytes(script.begin(), script.end()));
  EXPECT_EQ(std::system(("'" + *py + "' '" + dir + "/check.py' '" + dir + "'").c_str()), 0);
}

// The archive mapped and its stored members read in place: the values read_npz gives; a
// corrupted member fails its CRC; a deflated member cannot be viewed; integers are refused.
TEST(Npz, MappedMembersAreReadInPlace) {
  const std::string dir = oakink::testing::temp_dir();
  std::vector<double> a(4 * 3);
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = std::sqrt(double(i));
  write_npz(dir + "/m.npz", {{"a", {{4, 3}, a}}});
  {
    const ZipArchive zip = ZipArchive::map(dir + "/m.npz");
    const ZipEntry* e = zip.find("a.npy");
    ASSERT_NE(e, nullptr);
    const NpyView v = view_npy(zip.stored_view(*e), "m.npz:a");
    EXPECT_EQ(v.shape, (std::vector<std::int64_t>{4, 3}));
    EXPECT_EQ(v.size(), 12);
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(v.at(i), a[i]);
  }
  // One byte of the data changed: the CRC says so.
  std::string bytes = oakink::testing::read_text(dir + "/m.npz");
  const std::size_t at = bytes.rfind(std::string(reinterpret_cast<const char*>(&a[5]), 8));
  ASSERT_NE(at, std::string::npos);
  bytes[at] ^= 1;
  test::write_file(dir + "/bad.npz", Bytes(bytes.begin(), bytes.end()));
  const ZipArchive bad = ZipArchive::map(dir + "/bad.npz");
  try {
    (void)bad.stored_view(*bad.find("a.npy"));
    ADD_FAILURE() << "no exception";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("CRC-32"), std::string::npos) << e.what();
  }
  EXPECT_THROW(view_npy(test::npy(test::header("<i8", "(1,)"), Bytes(8, 0)), "i.npy"), IOError);
  EXPECT_THROW(ZipArchive::map(dir + "/missing.npz"), IOError);
  EXPECT_THROW(ZipArchive::map(dir), IOError);  // a directory
}

TEST(Npy, MissingFileIsAnIOErrorNamingIt) {
  try {
    read_npy("/nonexistent/x.npy");
    FAIL();
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x.npy"), std::string::npos);
  }
}

}  // namespace
}  // namespace oakink
