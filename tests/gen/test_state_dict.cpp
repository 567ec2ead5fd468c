// The torch.save state dict reader against hand-written archives (every opcode chosen here):
// tensors, strided views, integer buffers, the OrderedDict metadata, forbidden globals, the
// legacy format. Files written by PyTorch itself are read in test_networks.cpp.
#include <gtest/gtest.h>

#include "testing/npy_fixtures.hpp"
#include "oakink/core/errors.hpp"
#include "oakink/gen/state_dict.hpp"
#include "testing/testing.hpp"

namespace oakink::gen {
namespace {

using test::Bytes;

// Pickle opcodes of protocol 2, as torch.save writes them.
struct Pickle {
  std::string s = "\x80\x02";
  Pickle& raw(const std::string& x) { return s += x, *this; }
  Pickle& global(const std::string& module, const std::string& name) { return raw("c" + module + "\n" + name + "\n"); }
  Pickle& str(const std::string& x) {
    s += 'X';
    for (int i = 0; i < 4; ++i) s += char(x.size() >> (8 * i));
    return raw(x);
  }
  Pickle& small(int v) { return raw(std::string("K") + char(v)); }
  Pickle& mark() { return raw("("); }
  // _rebuild_tensor_v2(('storage', torch.<type>, key, 'cpu', numel), offset, size, stride, False, OrderedDict())
  Pickle& tensor(const std::string& type, const std::string& key, int numel, int offset, std::vector<int> size,
                 std::vector<int> stride) {
    global("torch._utils", "_rebuild_tensor_v2").mark();
    mark().str("storage").global("torch", type).str(key).str("cpu").small(numel).raw("t").raw("Q");
    small(offset);
    mark();
    for (int v : size) small(v);
    raw("t").mark();
    for (int v : stride) small(v);
    raw("t").raw("\x89").global("collections", "OrderedDict").raw(")R");
    return raw("t").raw("R");
  }
};

std::string write_archive(const std::string& dir, const std::string& pickle, const std::vector<float>& floats,
                          const std::vector<std::int64_t>& longs) {
  Bytes f, l;
  test::append_values(f, floats);
  test::append_values(l, longs);
  const std::string path = dir + "/sd.pt";
  test::write_file(path, test::zip_stored({{"sd/data.pkl", Bytes(pickle.begin(), pickle.end())},
                                           {"sd/byteorder", Bytes{'l', 'i', 't', 't', 'l', 'e'}},
                                           {"sd/data/0", f},
                                           {"sd/data/1", l},
                                           {"sd/version", Bytes{'3', '\n'}}}));
  return path;
}

TEST(StateDict, ReadsTensorsViewsAndBuffers) {
  Pickle p;
  p.global("collections", "OrderedDict").raw(")R").raw("q\x01").mark();
  p.str("w").tensor("FloatStorage", "0", 6, 0, {2, 3}, {3, 1});
  p.str("wt").tensor("FloatStorage", "0", 6, 0, {3, 2}, {1, 3});  // the transposed view of the same storage
  p.str("tail").tensor("FloatStorage", "0", 6, 4, {2}, {1});
  p.str("bn.num_batches_tracked").tensor("LongStorage", "1", 1, 0, {}, {});
  p.raw("u");
  // state_dict()'s _metadata attribute, restored by BUILD
  p.raw("}").mark().str("_metadata").raw("}").raw("u").raw("b").raw(".");
  const std::string path = write_archive(oakink::testing::temp_dir(), p.s, {1, 2, 3, 4, 5, 6.5f}, {1234});
  const StateDict sd = read_state_dict(path);
  ASSERT_EQ(sd.size(), 4u);
  EXPECT_EQ(sd.at("w").dtype, "float32");
  EXPECT_EQ(sd.at("w").shape_str(), "[2, 3]");
  EXPECT_EQ(sd.at("w").values, (std::vector<double>{1, 2, 3, 4, 5, 6.5}));
  EXPECT_EQ(sd.at("wt").values, (std::vector<double>{1, 4, 2, 5, 3, 6.5}));
  EXPECT_EQ(sd.at("tail").values, (std::vector<double>{5, 6.5}));
  EXPECT_EQ(sd.at("bn.num_batches_tracked").dtype, "int64");
  EXPECT_TRUE(sd.at("bn.num_batches_tracked").shape.empty());
  EXPECT_EQ(sd.at("bn.num_batches_tracked").values, (std::vector<double>{1234}));
}

TEST(StateDict, RefusesForbiddenGlobalsWithoutRunningThem) {
  Pickle p;
  p.global("collections", "OrderedDict").raw(")R").mark().str("w");
  p.global("os", "system").str("touch /tmp/oakink_pwned").raw("\x85R").raw("u.");
  const std::string path = write_archive(oakink::testing::temp_dir(), p.s, {1}, {1});
  try {
    read_state_dict(path);
    FAIL() << "os.system accepted";
  } catch (const SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("'os.system'"), std::string::npos) << e.what();
  }
}

TEST(StateDict, ReportsCorruptOrForeignFiles) {
  const std::string dir = oakink::testing::temp_dir();
  // A view past the end of its storage.
  Pickle p;
  p.global("collections", "OrderedDict").raw(")R").mark().str("w").tensor("FloatStorage", "0", 6, 3, {4}, {1}).raw("u.");
  EXPECT_THROW(read_state_dict(write_archive(dir, p.s, {1, 2, 3, 4, 5, 6}, {0})), IOError);
  // A storage whose member is shorter than its numel.
  Pickle q;
  q.global("collections", "OrderedDict").raw(")R").mark().str("w").tensor("FloatStorage", "0", 6, 0, {6}, {1}).raw("u.");
  EXPECT_THROW(read_state_dict(write_archive(dir, q.s, {1, 2}, {0})), IOError);
  // Not a dict of tensors (a whole pickled model would be refused earlier by its globals).
  Pickle r;
  r.small(3).raw(".");
  try {
    read_state_dict(write_archive(dir, r.s, {1}, {0}));
    FAIL();
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("not a dict of tensors"), std::string::npos) << e.what();
  }
  // The legacy format (a bare pickle stream, PyTorch < 1.6).
  test::write_file(dir + "/legacy.pt", Bytes{0x80, 0x02, 0x8a, 0x0a, 0x6c, 0xfc});
  try {
    read_state_dict(dir + "/legacy.pt");
    FAIL();
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("legacy torch.save"), std::string::npos) << e.what();
  }
  // A ZIP that is not a torch archive.
  test::write_file(dir + "/other.zip", test::zip_stored({{"a.txt", Bytes{'h', 'i'}}}));
  EXPECT_THROW(read_state_dict(dir + "/other.zip"), IOError);
}

}  // namespace
}  // namespace oakink::gen
