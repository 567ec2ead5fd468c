// The restricted unpickler: every opcode family numpy / cPickle produce, the whitelist, and
// robustness against hostile or corrupt input (fixtures from fixtures/make_fixtures.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>

#include "oakink/core/errors.hpp"
#include "oakink/hand/model_io.hpp"
#include "oakink/hand/pickle.hpp"
#include "testing/testing.hpp"
#include "pickle_fixtures.hpp"

namespace oakink::hand {
namespace {

using pickle::Kind;
using pickle::Value;
using test::fixture;

pickle::Document parse_bytes(const std::string& s, const std::string& name = "mem.pkl") {
  return pickle::parse(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(s.data()), s.size()), name);
}

// "s12" (GCC 12 warns falsely about "s" + std::to_string(k)).
std::string numbered(const char* prefix, int k) {
  std::string s(prefix);
  s += std::to_string(k);
  return s;
}

TEST(Pickle, TinyArraysMatchNumpy) {
  pickle::Document doc = pickle::parse_file(fixture("tiny_arrays_p2.pkl"));
  EXPECT_EQ(doc.protocol(), 2);
  const Value& root = doc.root();
  ASSERT_EQ(root.kind, Kind::Dict);
  const auto& exp = test::small_expected().at("tiny_arrays_p2.pkl");
  int checked = 0;
  for (auto it = exp.begin(); it != exp.end(); ++it) {
    SCOPED_TRACE(it.key());
    const Value* v = root.get(it.key());
    ASSERT_NE(v, nullptr);
    ASSERT_EQ(v->kind, Kind::Array);
    test::Expected e = test::expected_array(*it);
    EXPECT_EQ(v->array.shape, e.shape);
    if (it->contains("numpy_dtype")) {
      EXPECT_EQ(v->array.dtype.str(), (*it)["numpy_dtype"].get<std::string>());
    }
    if (e.is_float) {
      std::vector<double> got = v->array.to_double();
      ASSERT_EQ(got.size(), e.f.size());
      EXPECT_TRUE(test::same_bits(got.data(), e.f.data(), got.size()));
    } else {
      EXPECT_EQ(v->array.to_int64(), e.i);
    }
    ++checked;
  }
  EXPECT_GE(checked, 19);
  EXPECT_TRUE(root.get("f_f8")->array.fortran);
  EXPECT_EQ(root.get("be_f8")->array.dtype.byteorder, '>');
  EXPECT_TRUE(root.get("scalar_f8")->array.shape.empty());
  // The same ndarray object, referenced twice through the memo.
  EXPECT_EQ(root.get("shared_a"), root.get("shared_b"));

  const Value* set = root.get("set");
  ASSERT_EQ(set->kind, Kind::Set);
  ASSERT_EQ(set->items.size(), 3u);
  EXPECT_EQ(set->items[2]->i, 3);
  EXPECT_EQ(root.get("str")->kind, Kind::Bytes);  // Python 2 str
  EXPECT_EQ(root.get("str")->s, "hello");
  EXPECT_EQ(root.get("unicode")->kind, Kind::Str);
  EXPECT_EQ(root.get("unicode")->s, "h\xc3\xa9llo \xe2\x9c\x93");
  EXPECT_EQ(root.get("long")->kind, Kind::BigInt);
  EXPECT_EQ(root.get("neg")->i, -123456);
  EXPECT_EQ(root.get("int2")->i, 40000);
  EXPECT_EQ(root.get("float")->f, 3.25);
  EXPECT_TRUE(root.get("true")->b);
  EXPECT_FALSE(root.get("false")->b);
  EXPECT_EQ(root.get("none")->kind, Kind::None);
  const Value* t = root.get("tuple");
  ASSERT_EQ(t->kind, Kind::Tuple);
  ASSERT_EQ(t->items.size(), 5u);
  EXPECT_EQ(t->items[1]->s, "a");
  EXPECT_EQ(t->items[4]->items[0]->i, 5);
  const Value* nested = root.get("nested");
  ASSERT_EQ(nested->kind, Kind::List);
  EXPECT_EQ(nested->items[1]->items[1]->items[0]->i, 4);
  // Only whitelisted names are referenced.
  for (const std::string& g : doc.globals())
    EXPECT_TRUE(g == "numpy.core.multiarray._reconstruct" || g == "numpy.ndarray" || g == "numpy.dtype" ||
                g == "numpy.core.multiarray.scalar" || g == "__builtin__.set")
        << g;
}

TEST(Pickle, HandParamsEveryProtocol) {
  int n = 0;
  for (const char* dt : {"f4", "f8"}) {
    for (int proto = 0; proto <= 5; ++proto) {
      std::string name = "hand_param_p" + std::to_string(proto) + "_" + dt + ".pkl";
      SCOPED_TRACE(name);
      pickle::Document doc = pickle::parse_file(fixture(name));
      EXPECT_EQ(doc.protocol(), proto >= 2 ? proto : 0);
      HandParams p = hand_params_from_pickle(doc);
      const auto& exp = test::small_expected().at(name);
      test::Expected pose = test::expected_array(exp.at("pose")), shape = test::expected_array(exp.at("shape")),
                     tsl = test::expected_array(exp.at("tsl"));
      ASSERT_EQ(p.pose.size(), 48);
      ASSERT_EQ(p.shape.size(), 10);
      EXPECT_TRUE(test::same_bits(p.pose.data(), pose.f.data(), 48));
      EXPECT_TRUE(test::same_bits(p.shape.data(), shape.f.data(), 10));
      EXPECT_TRUE(test::same_bits(p.tsl.data(), tsl.f.data(), 3));
      ++n;
    }
  }
  EXPECT_EQ(n, 12);
}

TEST(Pickle, HandParamsShapedAndNumpy2) {
  for (const char* name : {"hand_param_p4_shaped.pkl", "hand_param_numpy2_p4.pkl"}) {
    SCOPED_TRACE(name);
    HandParams p = read_hand_params(fixture(name));
    const auto& exp = test::small_expected().at(name);
    test::Expected pose = test::expected_array(exp.at("pose"));
    ASSERT_EQ(p.pose.size(), 48);
    EXPECT_TRUE(test::same_bits(p.pose.data(), pose.f.data(), 48));
    EXPECT_EQ(p.tsl, Eigen::Vector3d(test::expected_array(exp.at("tsl")).f.data()));
  }
  pickle::Document doc = pickle::parse_file(fixture("hand_param_numpy2_p4.pkl"));
  EXPECT_EQ(doc.globals().front(), "numpy._core.multiarray._reconstruct");
}

TEST(Pickle, ForbiddenGlobalsAreRefusedByName) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"forbidden_os_system_p0.pkl", "'os.system'"},
      {"forbidden_posix_system_p2.pkl", "'posix.system'"},
      {"forbidden_builtins_eval_p4.pkl", "'builtins.eval'"},
      // Python 3's protocol-2 pickler maps subprocess back to its Python 2 name.
      {"forbidden_in_dict_p2.pkl", "'commands.check_output'"},
      {"forbidden_reconstructor.pkl", "'__builtin__.set'"},
      {"forbidden_torch.pkl", "'torch.load'"},
  };
  for (const auto& [file, name] : cases) {
    SCOPED_TRACE(file);
    try {
      pickle::parse_file(fixture(file));
      ADD_FAILURE() << "no exception";
    } catch (const SecurityError& e) {
      std::string msg = e.what();
      EXPECT_NE(msg.find(name), std::string::npos) << msg;
      EXPECT_NE(msg.find(file), std::string::npos) << msg;
    }
    // The model and parameter readers let the same error through.
    EXPECT_THROW(read_hand_params(fixture(file)), SecurityError);
    EXPECT_THROW(load_model(fixture(file)), SecurityError);
  }
}

TEST(Pickle, MalformedInputThrowsIOErrorWithOffset) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"truncated_p2.pkl", "runs past the end"},
      {"deep_nesting.pkl", "nesting deeper"},
      {"bad_opcode.pkl", "unknown opcode"},
      {"stack_underflow.pkl", "stack underflow"},
      {"no_mark.pkl", "no MARK"},
      {"memo_missing.pkl", "memo entry 7"},
      {"huge_length.pkl", "runs past the end"},
      {"huge_binstring.pkl", "runs past the end"},
      {"negative_length.pkl", "negative length"},
      {"huge_frame.pkl", "frame"},
      {"array_size_mismatch.pkl", "needs 72 bytes but holds 64"},
      {"array_shape_overflow.pkl", "overflows"},
      {"build_on_dict.pkl", "BUILD on a dict"},
      {"newobj_dtype.pkl", "NEWOBJ of numpy.dtype"},
      {"bad_proto.pkl", "protocol 9"},
  };
  for (const auto& [file, what] : cases) {
    SCOPED_TRACE(file);
    try {
      pickle::parse_file(fixture(file));
      ADD_FAILURE() << "no exception";
    } catch (const IOError& e) {
      std::string msg = e.what();
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_NE(msg.find("at byte"), std::string::npos) << msg;
      EXPECT_NE(msg.find(file), std::string::npos) << msg;
    }
  }
  EXPECT_THROW(pickle::parse_file(fixture("no_such_file.pkl")), IOError);
  EXPECT_THROW(parse_bytes(""), IOError);
  try {
    parse_bytes("\x80\x02}q\x01");
    ADD_FAILURE() << "no exception";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("ends before its STOP opcode (truncated file?) at byte 5"), std::string::npos)
        << e.what();
  }
}

// Files that are not pickles at all are named for what they are, with the conversion.
TEST(Pickle, OtherFormatsAreNamedWithTheirConversion) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {std::string("PK\x03\x04\x14\0\0\0", 8), "zip archive (a PyTorch torch.save file"},
      {std::string("\x93NUMPY\x01\0v\0", 10), "NumPy .npy array"},
      {std::string("\x1f\x8b\x08\0", 4), "gzip-compressed"},
      {std::string("\x80\x02\x8a\x0a\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19.", 15), "legacy (pre-1.6)"},
      {std::string(), "the file is empty"},
  };
  for (const auto& [bytes, what] : cases) {
    SCOPED_TRACE(what);
    try {
      parse_bytes(bytes);
      ADD_FAILURE() << "no exception";
    } catch (const IOError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
  // A real torch.save file, when python3-torch is there (the adversarial run's case: it was
  // "persistent ids are not supported").
  const std::string dir = oakink::testing::temp_dir();
  const std::string pt = dir + "/hand_param.pkl";
  if (std::system(("/usr/bin/python3 -c \"import torch; torch.save({'pose': torch.zeros(48)}, '" + pt + "')\" 2>/dev/null").c_str()) != 0) {
    GTEST_SKIP() << "python3-torch not available to write a torch.save file";
  }
  try {
    read_hand_params(pt);
    ADD_FAILURE() << "no exception";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("torch.save file"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("persistent ids"), std::string::npos) << e.what();
  }
}

// PyTorch tensors pickled with pickle.dump (OakInk-Image's general_info files): every protocol,
// the storage types, a view with an offset and strides, nested in dicts; the values as torch
// has them. Written by python3-torch at test time.
TEST(Pickle, TorchTensorsPickledByPythonReadAsArrays) {
  const std::string dir = oakink::testing::temp_dir();
  const std::string script = dir + "/make.py";
  {
    std::ofstream f(script);
    f << "import pickle, sys, torch\n"
         "d = sys.argv[1]\n"
         "q = torch.arange(64, dtype=torch.float32).reshape(16, 4) / 7\n"
         "info = {'hand_anno': {'hand_pose': q, 'hand_shape': torch.linspace(-1, 1, 10, dtype=torch.float64),\n"
         "        'hand_tsl': torch.tensor([0.1, -0.2, 0.3])},\n"
         "        'cam_extr': torch.eye(4, dtype=torch.float64)[:, [1, 0, 2, 3]],\n"
         "        'view': torch.arange(30, dtype=torch.int64).reshape(5, 6)[1:4, ::2].t(),\n"
         "        'flags': torch.tensor([True, False]), 'bytes': torch.tensor([1, 255], dtype=torch.uint8),\n"
         "        'half': torch.tensor([0.5, -2.0], dtype=torch.float16), 'grad': torch.ones(3, requires_grad=True)}\n"
         "for p in (2, 3, 4, 5):\n"
         "    pickle.dump(info, open(d + '/general_info_p%d.pkl' % p, 'wb'), protocol=p)\n"
         "pickle.dump(torch.zeros(2, 3)[:, 1], open(d + '/column.pkl', 'wb'))\n"
         "import collections, torch._utils\n"
         "class Hostile:\n"
         "    def __init__(self, size, stride): self.size, self.stride = size, stride\n"
         "    def __reduce__(self):\n"
         "        st = torch.zeros(4).storage()\n"
         "        return (torch._utils._rebuild_tensor_v2, (st, 0, self.size, self.stride, False, collections.OrderedDict()))\n"
         "pickle.dump(Hostile((3,), (2 ** 62,)), open(d + '/overflow.pkl', 'wb'))\n"
         "pickle.dump(Hostile((3,), (2,)), open(d + '/past.pkl', 'wb'))\n";
  }
  if (std::system(("/usr/bin/python3 " + script + " " + dir + " 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "python3-torch is needed to write the tensor pickles";
  for (int p = 2; p <= 5; ++p) {
    SCOPED_TRACE(numbered("protocol ", p));
    const pickle::Document doc = pickle::parse_file(dir + "/general_info_p" + std::to_string(p) + ".pkl");
    const Value* ha = doc.root().get("hand_anno");
    ASSERT_NE(ha, nullptr);
    const Value* pose = ha->get("hand_pose");
    ASSERT_EQ(pose->kind, Kind::Array);
    EXPECT_EQ(pose->array.dtype.str(), "<f4");
    EXPECT_EQ(pose->array.shape, (std::vector<int64_t>{16, 4}));
    const std::vector<double> q = pose->array.to_double();
    for (int i = 0; i < 64; ++i) EXPECT_EQ(q[std::size_t(i)], double(float(i) / 7.0f));
    const std::vector<double> shape = ha->get("hand_shape")->array.to_double();
    ASSERT_EQ(shape.size(), 10u);
    EXPECT_DOUBLE_EQ(shape[0], -1.0);
    EXPECT_DOUBLE_EQ(shape[9], 1.0);
    EXPECT_EQ(ha->get("hand_tsl")->array.to_double(), (std::vector<double>{double(0.1f), double(-0.2f), double(0.3f)}));
    // Columns swapped: a strided view, read in C order.
    const std::vector<double> extr = doc.root().get("cam_extr")->array.to_double();
    EXPECT_EQ(extr, (std::vector<double>{0, 1, 0, 0, 1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}));
    // arange(30).reshape(5, 6)[1:4, ::2].t(): an offset, strides (1*... , 2) and a transpose.
    const Value* view = doc.root().get("view");
    EXPECT_EQ(view->array.shape, (std::vector<int64_t>{3, 3}));
    EXPECT_EQ(view->array.to_double(), (std::vector<double>{6, 12, 18, 8, 14, 20, 10, 16, 22}));
    EXPECT_EQ(doc.root().get("flags")->array.to_double(), (std::vector<double>{1, 0}));
    EXPECT_EQ(doc.root().get("bytes")->array.to_double(), (std::vector<double>{1, 255}));
    EXPECT_EQ(doc.root().get("half")->array.to_double(), (std::vector<double>{0.5, -2.0}));
    EXPECT_EQ(doc.root().get("grad")->array.to_double(), (std::vector<double>{1, 1, 1}));
    EXPECT_EQ(doc.protocol(), p);
  }
  EXPECT_EQ(pickle::parse_file(dir + "/column.pkl").root().array.to_double(), (std::vector<double>{0, 0}));
  // Views beyond their storage, or whose strides overflow, are refused.
  for (const auto& [file, what] : std::vector<std::pair<std::string, std::string>>{
           {"overflow.pkl", "strides overflow"}, {"past.pkl", "runs past its storage"}}) {
    try {
      pickle::parse_file(dir + "/" + file);
      ADD_FAILURE() << file << ": no exception";
    } catch (const IOError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }
  // A storage stream with its element count changed is refused, naming it.
  std::string bytes = oakink::testing::read_text(dir + "/column.pkl");
  const std::size_t at = bytes.find(std::string("\x06\x00\x00\x00\x00\x00\x00\x00", 8));
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 5;
  try {
    parse_bytes(bytes, "column.pkl");
    ADD_FAILURE() << "no exception";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("storage"), std::string::npos) << e.what();
  }
}

// The committed tensor pickles (also the fuzzer's seeds) read without python3-torch.
TEST(Pickle, TorchTensorFixturesRead) {
  for (const char* file : {"torch_general_info_p2.pkl", "torch_general_info_p4.pkl"}) {
    SCOPED_TRACE(file);
    const pickle::Document doc = pickle::parse_file(fixture(file));
    EXPECT_EQ(doc.root().get("hand_anno")->get("hand_pose")->array.to_double(), (std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7}));
    EXPECT_EQ(doc.root().get("hand_anno")->get("hand_tsl")->array.to_double(), (std::vector<double>{0.1, 0.2, 0.3}));
    EXPECT_EQ(doc.root().get("view")->array.shape, (std::vector<int64_t>{2, 2}));
    EXPECT_EQ(doc.root().get("view")->array.to_double(), (std::vector<double>{4, 8, 6, 10}));
  }
}

TEST(Pickle, MemoryBudgetStopsAmplification) {
  // A 50 kB string re-encoded 2000 times through the memo would need 100 MB from a 86 kB
  // file. The budget (default 64 MiB + 4 x file size; 2 MiB + 4 x file size here, to keep the
  // test fast) stops it.
  std::string big(50000, 'x');
  std::string s = "\x80\x02X";
  for (int k = 0; k < 4; ++k) s.push_back(char((big.size() >> (8 * k)) & 0xFF));
  s += big + std::string("q\0", 2) + "c_codecs\nencode\nq\x01";
  const std::string step("h\x01h\x00X\x06\x00\x00\x00latin1\x86R0", 18);
  std::string ok = s;
  for (int k = 0; k < 2000; ++k) s += step;
  for (int k = 0; k < 10; ++k) ok += step;
  s += "N.";
  ok += "N.";
  pickle::ParseOptions opts;
  opts.budget_base = size_t(2) << 20;
  auto parse_with = [&](const std::string& b) {
    return pickle::parse(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(b.data()), b.size()), "amp.pkl", opts);
  };
  try {
    parse_with(s);
    ADD_FAILURE() << "no exception";
  } catch (const IOError& e) {
    EXPECT_NE(std::string(e.what()).find("more memory"), std::string::npos) << e.what();
  }
  EXPECT_EQ(parse_with(ok).root().kind, Kind::None);
}

TEST(Pickle, CyclesAndProtocol0Text) {
  // A list that contains itself parses and can be described (no recursion).
  pickle::Document doc = parse_bytes(std::string("\x80\x02]q\x00h\x00" "a.", 9));
  ASSERT_EQ(doc.root().kind, Kind::List);
  EXPECT_EQ(doc.root().items[0], &doc.root());
  EXPECT_EQ(doc.root().describe(), "list (1)");
  // Protocol 0 scalars: escapes in STRING, INT bools, LONG, FLOAT, UNICODE escapes, DICT.
  pickle::Document d0 = parse_bytes(
      "(dp0\nS'a\\nb\\x41\\'c\\\\'\np1\nI01\nsS'l'\nL123456789012L\nsS'f'\nF-2.5e-3\nsS'u'\nV\\u00e9\\u2713x\nsS'i'\nI-7\ns.");
  const Value& r = d0.root();
  ASSERT_EQ(r.kind, Kind::Dict);
  ASSERT_EQ(r.entries.size(), 5u);
  EXPECT_EQ(r.entries[0].first->s, "a\nbA'c\\");
  EXPECT_EQ(r.entries[0].second->kind, Kind::Bool);
  EXPECT_EQ(r.get("l")->i, 123456789012);
  EXPECT_EQ(r.get("f")->f, -2.5e-3);
  EXPECT_EQ(r.get("u")->s, "\xc3\xa9\xe2\x9c\x93x");
  EXPECT_EQ(r.get("i")->i, -7);
  // Python's POP semantics: POP with nothing above the mark pops the mark.
  EXPECT_EQ(parse_bytes("\x80\x02(0K\x05.").root().i, 5);
}

TEST(Pickle, WriterRoundTrip) {
  pickle::Writer w(2);
  w.empty_dict();
  w.put();
  w.mark();
  const std::vector<int64_t> ints = {0, 255, 256, 65535, 65536, -1, -2147483648LL, 2147483647, 4294967295LL,
                                     -4294967296LL, INT64_MAX, INT64_MIN};
  for (size_t k = 0; k < ints.size(); ++k) {
    w.py2_str(numbered("i", int(k)));
    w.put();
    w.integer(ints[k]);
  }
  w.py2_str("long_str");
  w.put();
  std::string long_str(300, 'z');
  long_str[7] = '\0';
  w.py2_str(long_str);
  w.put();
  w.py2_str("uni");
  w.put();
  w.unicode("\xe2\x9c\x93");
  w.py2_str("real");
  w.put();
  w.real(-0.0);
  w.py2_str("arr");
  w.put();
  const double vals[6] = {1, 2, 3, 4, 5, 6};  // column-major 2x3: [[1,3,5],[2,4,6]]
  w.ndarray({2, 3}, "<f8", std::string_view(reinterpret_cast<const char*>(vals), sizeof(vals)), true);
  // Many memo entries: indices above 255 use LONG_BINPUT / LONG_BINGET.
  w.py2_str("many");
  w.put();
  w.empty_list();
  w.put();
  w.mark();
  uint32_t idx280 = 0;
  for (int k = 0; k < 300; ++k) {
    w.py2_str(numbered("s", k));
    uint32_t idx = w.put();
    if (k == 280) idx280 = idx;
  }
  w.appends();
  EXPECT_GT(idx280, 255u);
  w.py2_str("again");
  w.put();
  w.get(idx280);
  w.py2_str("arr2");  // a second array: globals and dtype come from the memo
  w.put();
  w.ndarray({3}, "<f8", std::string_view(reinterpret_cast<const char*>(vals), 24));
  w.setitems();
  std::string s = w.finish();

  pickle::Document doc = parse_bytes(s);
  const Value& r = doc.root();
  for (size_t k = 0; k < ints.size(); ++k) EXPECT_EQ(r.get(numbered("i", int(k)))->i, ints[k]) << k;
  EXPECT_EQ(r.get("long_str")->s, long_str);
  EXPECT_EQ(r.get("uni")->s, "\xe2\x9c\x93");
  EXPECT_TRUE(std::signbit(r.get("real")->f));
  const Value* arr = r.get("arr");
  ASSERT_EQ(arr->kind, Kind::Array);
  EXPECT_TRUE(arr->array.fortran);
  EXPECT_EQ(arr->array.to_double(), (std::vector<double>{1, 3, 5, 2, 4, 6}));
  EXPECT_EQ(r.get("many")->items.size(), 300u);
  EXPECT_EQ(r.get("again"), r.get("many")->items[280]);
  EXPECT_EQ(r.get("again")->s, "s280");
  EXPECT_EQ(r.get("arr2")->array.to_double(), (std::vector<double>{1, 2, 3}));
  // Each global is written once (the second array reuses them through BINGET).
  EXPECT_EQ(s.find("_reconstruct"), s.rfind("_reconstruct"));
  EXPECT_EQ(s.find("numpy\ndtype"), s.rfind("numpy\ndtype"));
}

// Random truncations and byte flips of valid files: each must parse or throw oakink::Error.
TEST(Pickle, FuzzTruncationsAndFlipsNeverCrash) {
  OAKINK_REQUIRE_MINI_FIXTURES();
  const std::vector<std::string> files = {test::mini_fixture("mini_mano_right.pkl"), fixture("hand_param_p2_f8.pkl"),
                                          fixture("hand_param_p4_f4.pkl"), fixture("hand_param_p0_f4.pkl"),
                                          fixture("tiny_arrays_p2.pkl")};
  const char* seed = std::getenv("OAKINK_FUZZ_SEED");
  std::mt19937 rng(seed ? unsigned(std::atol(seed)) : 12345u);
  LoadOptions opts;
  opts.tip_vertex_ids = std::array<int, 5>{0, 1, 2, 3, 4};
  // OAKINK_FUZZ_ITERATIONS=N runs N mutations per file and OAKINK_FUZZ_SEED another seed
  // (deeper local runs, e.g. under ASan). The time is printed, not asserted: speed belongs in
  // the benchmarks, and a busy machine must not fail the suite.
  const char* env = std::getenv("OAKINK_FUZZ_ITERATIONS");
  const int per_file = env ? std::max(1, std::atoi(env)) : 800;
  int parsed = 0, rejected = 0, iterations = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (const std::string& f : files) {
    const std::vector<uint8_t> orig = pickle::read_bytes(f);
    for (int it = 0; it < per_file; ++it, ++iterations) {
      std::vector<uint8_t> d = orig;
      const int mode = int(rng() % 3);
      if (mode == 0 || mode == 2) d.resize(rng() % d.size());
      if (mode >= 1) {
        const int flips = 1 + int(rng() % 4);
        for (int k = 0; k < flips && !d.empty(); ++k) d[rng() % d.size()] = uint8_t(rng());
      }
      try {
        pickle::Document doc = pickle::parse(d, f);
        for (const auto& [k, v] : doc.root().entries) (void)v->describe();
        if (f.rfind("mini_mano", 0) == 0) mano_from_pickle(doc, opts);
        else if (f.rfind("hand_param", 0) == 0) hand_params_from_pickle(doc);
        ++parsed;
      } catch (const oakink::Error&) {
        ++rejected;
      }
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(parsed + rejected, iterations);
  EXPECT_GT(rejected, iterations / 2);
  std::cout << "[ fuzz     ] " << iterations << " mutations: " << parsed << " parsed, " << rejected
            << " rejected with oakink::Error, " << secs << " s\n";
}

}  // namespace
}  // namespace oakink::hand
