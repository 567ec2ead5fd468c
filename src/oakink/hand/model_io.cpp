#include "oakink/hand/model_io.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "oakink/core/errors.hpp"

namespace oakink::hand {

using pickle::Kind;
using pickle::Value;

namespace {

constexpr char kMagic[8] = {'O', 'A', 'K', 'H', 'A', 'N', 'D', '1'};
constexpr int64_t kMaxDenseElements = int64_t(1) << 22;  // densified sparse matrices (MANO: 16 x 778)
constexpr uint32_t kRootParentInFile = 4294967295u;      // MANO's kintree_table root parent (2^32 - 1)

std::string shape_str(const std::vector<int64_t>& s) {
  if (s.empty()) return "scalar";
  std::string out;
  for (size_t k = 0; k < s.size(); ++k) {
    if (k) out += 'x';
    out += std::to_string(s[k]);
  }
  return out;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](char c) { return char(std::tolower(uint8_t(c))); });
  return s;
}

// ---------------------------------------------------------------- little-endian bytes

template <class T>
std::string le_bytes(const T* p, size_t n) {
  std::string out(n * sizeof(T), '\0');
  if (n == 0) return out;  // p may be null for an empty matrix
  std::memcpy(out.data(), p, out.size());
  if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1)
    for (size_t i = 0; i < n; ++i) std::reverse(out.begin() + std::ptrdiff_t(i * sizeof(T)),
                                                out.begin() + std::ptrdiff_t((i + 1) * sizeof(T)));
  return out;
}

template <class T>
void from_le_bytes(const uint8_t* src, size_t n, T* dst) {
  if (n == 0) return;
  std::memcpy(dst, src, n * sizeof(T));
  if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1)
    for (size_t i = 0; i < n; ++i) {
      auto* b = reinterpret_cast<uint8_t*>(dst + i);
      std::reverse(b, b + sizeof(T));
    }
}

uint32_t crc32(const uint8_t* p, size_t n) {
  static const auto table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

void write_file(const std::string& path, const void* data, size_t n) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IOError("cannot open '" + path + "' for writing");
  out.write(static_cast<const char*>(data), std::streamsize(n));
  out.close();
  if (!out) throw IOError("cannot write '" + path + "'");
}

Side side_from_name(const std::string& path, std::string* source) {
  std::string base = lower(std::filesystem::path(path).filename().string());
  if (base.find("left") != std::string::npos) {
    if (source) *source = "file name";
    return Side::Left;
  }
  if (source) *source = base.find("right") != std::string::npos ? "file name" : "assumed (file name says neither)";
  return Side::Right;
}

// ---------------------------------------------------------------- MANO pickle reading

struct Dense {
  std::vector<int64_t> shape;
  std::vector<double> data;  // C order
};

class ManoReader {
 public:
  explicit ManoReader(const pickle::Document& doc) : doc_(doc), src_(doc.source()) {
    if (doc.root().kind != Kind::Dict)
      throw InvalidInputError("MANO pickle '" + src_ + "' is not a MANO model: its top level is a " +
                              doc.root().describe() + ", expected a dict");
  }

  [[noreturn]] void bad(const std::string& key, const std::string& msg) const {
    throw InvalidInputError("MANO pickle '" + src_ + "': key '" + key + "' " + msg);
  }
  const Value* find(const std::string& key) const { return doc_.root().get(key); }
  const Value& need(const std::string& key) const {
    const Value* v = find(key);
    if (!v) throw InvalidInputError("MANO pickle '" + src_ + "' has no key '" + key + "' (not a MANO model file?)");
    return *v;
  }

  // Evaluates an ndarray, chumpy Ch / Select or scipy csc_matrix to a dense array.
  Dense dense(const Value& v, const std::string& key, int depth = 0) const {
    if (depth > 8) bad(key, "nests chumpy objects too deeply");
    if (v.kind == Kind::Array) {
      Dense d;
      d.shape = v.array.shape;
      d.data = numbers(v, key);
      return d;
    }
    if (v.kind == Kind::Object && v.global == pickle::GlobalId::ChClass) {
      const Value* x = v.get("x");
      if (!x) bad(key, "is a chumpy Ch without its 'x' array");
      return dense(*x, key, depth + 1);
    }
    if (v.kind == Kind::Object && v.global == pickle::GlobalId::SelectClass) return select(v, key, depth);
    if (v.kind == Kind::Object && v.global == pickle::GlobalId::CscClass) return csc(v, key);
    bad(key, "is a " + v.describe() + ", expected an array");
  }

  std::vector<double> numbers(const Value& v, const std::string& key) const {
    try {
      return v.array.to_double();
    } catch (const IOError& e) {
      throw IOError("MANO pickle '" + src_ + "': key '" + key + "': " + e.what());
    }
  }
  std::vector<int64_t> ints(const Value& v, const std::string& key, std::vector<int64_t>* shape) const {
    if (v.kind != Kind::Array) bad(key, "is a " + v.describe() + ", expected an integer array");
    if (shape) *shape = v.array.shape;
    try {
      return v.array.to_int64();
    } catch (const IOError& e) {
      throw IOError("MANO pickle '" + src_ + "': key '" + key + "': " + e.what());
    }
  }
  std::vector<int64_t> int_tuple(const Value& v, const std::string& key, const std::string& what) const {
    if (v.kind != Kind::Tuple && v.kind != Kind::List) bad(key, what + " is a " + v.describe() + ", expected a tuple");
    std::vector<int64_t> out;
    for (const Value* e : v.items) {
      if (e->kind != Kind::Int) bad(key, what + " holds a " + e->describe() + ", expected ints");
      out.push_back(e->i);
    }
    return out;
  }

  Dense select(const Value& v, const std::string& key, int depth) const {
    const Value* a = v.get("a");
    const Value* idxs = v.get("idxs");
    if (!a || !idxs) bad(key, "is a chumpy Select without 'a' and 'idxs'");
    Dense src = dense(*a, key, depth + 1);
    std::vector<int64_t> ishape;
    std::vector<int64_t> idx;
    if (idxs->kind == Kind::Array) {
      idx = ints(*idxs, key, &ishape);
    } else {
      idx = int_tuple(*idxs, key, "Select.idxs");
    }
    const int64_t n = int64_t(src.data.size());
    Dense out;
    out.data.resize(idx.size());
    for (size_t k = 0; k < idx.size(); ++k) {
      int64_t i = idx[k] < 0 ? idx[k] + n : idx[k];  // numpy negative indices
      if (i < 0 || i >= n)
        bad(key, "Select index " + std::to_string(idx[k]) + " is outside the " + std::to_string(n) + " values of its Ch");
      out.data[k] = src.data[size_t(i)];
    }
    const Value* ps = v.get("preferred_shape");
    if (ps && ps->kind != Kind::None) {
      out.shape = int_tuple(*ps, key, "Select.preferred_shape");
      int64_t prod = 1;
      for (int64_t d : out.shape) {
        if (d < 0 || __builtin_mul_overflow(prod, d, &prod)) bad(key, "has a bad Select.preferred_shape");
      }
      if (prod != int64_t(idx.size()))
        bad(key, "Select.preferred_shape " + shape_str(out.shape) + " does not hold its " + std::to_string(idx.size()) +
                     " selected values");
    } else {
      out.shape = {int64_t(idx.size())};
    }
    return out;
  }

  Dense csc(const Value& v, const std::string& key) const {
    const Value* data = v.get("data");
    const Value* indices = v.get("indices");
    const Value* indptr = v.get("indptr");
    const Value* shp = v.get("_shape");
    if (!shp) shp = v.get("shape");
    if (!data || !indices || !indptr || !shp)
      bad(key, "is a scipy csc_matrix without data, indices, indptr and _shape");
    std::vector<int64_t> shape = int_tuple(*shp, key, "csc_matrix._shape");
    if (shape.size() != 2 || shape[0] < 0 || shape[1] < 0) bad(key, "has a bad csc_matrix shape " + shape_str(shape));
    int64_t total;
    if (__builtin_mul_overflow(shape[0], shape[1], &total) || total > kMaxDenseElements)
      bad(key, "csc_matrix of shape " + shape_str(shape) + " is too large to densify");
    if (data->kind != Kind::Array) bad(key, "csc_matrix.data is a " + data->describe());
    std::vector<double> vals = numbers(*data, key);
    std::vector<int64_t> rows = ints(*indices, key, nullptr);
    std::vector<int64_t> ptr = ints(*indptr, key, nullptr);
    const int64_t R = shape[0], C = shape[1];
    if (int64_t(ptr.size()) != C + 1) bad(key, "csc_matrix.indptr has " + std::to_string(ptr.size()) +
                                                   " entries, expected " + std::to_string(C + 1));
    if (rows.size() != vals.size()) bad(key, "csc_matrix.indices and .data differ in length");
    if (ptr[0] != 0 || ptr[size_t(C)] > int64_t(vals.size())) bad(key, "csc_matrix.indptr is out of range");
    for (int64_t c = 0; c < C; ++c)
      if (ptr[size_t(c + 1)] < ptr[size_t(c)]) bad(key, "csc_matrix.indptr is not increasing");
    Dense out;
    out.shape = shape;
    out.data.assign(size_t(total), 0.0);
    std::vector<bool> set(size_t(total), false);
    for (int64_t c = 0; c < C; ++c) {
      for (int64_t k = ptr[size_t(c)]; k < ptr[size_t(c + 1)]; ++k) {
        int64_t r = rows[size_t(k)];
        if (r < 0 || r >= R) bad(key, "csc_matrix row index " + std::to_string(r) + " is outside [0, " + std::to_string(R) + ")");
        size_t at = size_t(r * C + c);
        // Assign the first entry (keeps -0.0 bit-exact); duplicates add up like scipy.
        out.data[at] = set[at] ? out.data[at] + vals[size_t(k)] : vals[size_t(k)];
        set[at] = true;
      }
    }
    return out;
  }

  // Shape check: -1 in `expected` matches any size.
  void expect(const std::string& key, const std::vector<int64_t>& actual, const std::vector<int64_t>& expected) const {
    bool ok = actual.size() == expected.size();
    for (size_t k = 0; ok && k < actual.size(); ++k) ok = expected[k] < 0 || expected[k] == actual[k];
    if (!ok) {
      std::string e;
      for (size_t k = 0; k < expected.size(); ++k) {
        if (k) e += 'x';
        e += expected[k] < 0 ? std::string("N") : std::to_string(expected[k]);
      }
      bad(key, "has shape " + shape_str(actual) + ", expected " + e);
    }
  }
  void finite(const std::string& key, const std::vector<double>& d) const {
    for (double x : d)
      if (!std::isfinite(x)) bad(key, "holds non-finite values");
  }
  std::optional<std::string> text(const std::string& key) const {
    const Value* v = find(key);
    if (!v) return std::nullopt;
    if (!v->is_string()) bad(key, "is a " + v->describe() + ", expected a string");
    return v->s;
  }

 private:
  const pickle::Document& doc_;
  std::string src_;
};

RowMatXd to_matrix(const std::vector<double>& d, int64_t rows, int64_t cols) {
  return Eigen::Map<const RowMatXd>(d.data(), Eigen::Index(rows), Eigen::Index(cols));
}

void validate_with_source(const HandModel& model, const std::string& what, const std::string& src) {
  try {
    validate(model);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(what + " '" + src + "': " + e.what());
  }
}

// ---------------------------------------------------------------- MANO pickle writing

std::string f8_bytes(const double* p, size_t n) { return le_bytes(p, n); }

void write_set(pickle::Writer& w) {
  w.global("__builtin__", "set");
  w.empty_list();
  w.put();
  w.tuple(1);
  w.put();
  w.reduce();
  w.put();
}

void write_key(pickle::Writer& w, const char* key);

// The bookkeeping attributes chumpy's Ch.__new__ creates and Ch.__getstate__ keeps
// (__setstate__ and later evaluation rely on them being present).
void write_chumpy_bookkeeping(pickle::Writer& w) {
  write_key(w, "_dirty_vars");
  write_set(w);
  write_key(w, "_itr");
  w.none();
  write_key(w, "_make_dense");
  w.boolean(false);
  write_key(w, "_make_sparse");
  w.boolean(false);
  write_key(w, "_depends_on_deps");
  w.empty_dict();
  w.put();
}

void write_key(pickle::Writer& w, const char* key) {
  w.py2_str(key);
  w.put();
}

void write_matrix(pickle::Writer& w, const RowMatXd& m, const std::vector<int64_t>& shape) {
  w.ndarray(shape, "<f8", f8_bytes(m.data(), size_t(m.size())));
}

}  // namespace

namespace {
std::atomic<LeftShapedirs> g_left_shapedirs{LeftShapedirs::Manotorch};
}  // namespace

LeftShapedirs parse_left_shapedirs(const std::string& name) {
  if (name == "manotorch") return LeftShapedirs::Manotorch;
  if (name == "smplx") return LeftShapedirs::Smplx;
  throw InvalidInputError("left shapedirs convention '" + name +
                          "': use 'manotorch' (the file's values, as OakInk's data) or 'smplx' (shapedirs[:, 0, :] "
                          "negated)");
}
const char* left_shapedirs_name(LeftShapedirs c) { return c == LeftShapedirs::Smplx ? "smplx" : "manotorch"; }
LeftShapedirs default_left_shapedirs() { return g_left_shapedirs.load(); }
void set_default_left_shapedirs(LeftShapedirs c) { g_left_shapedirs.store(c); }

std::array<int, 5> mano_tip_vertex_ids(Side side) {
  if (side == Side::Left) return {745, 317, 445, 556, 673};
  return {745, 317, 444, 556, 673};
}

HandModel mano_from_pickle(const pickle::Document& doc, const LoadOptions& options) {
  ManoReader r(doc);
  const std::string& src = doc.source();
  HandModel m;
  std::string side_source;
  m.side = options.side ? *options.side : side_from_name(src, &side_source);
  m.name = std::filesystem::path(src).stem().string();
  m.tip_vertex_ids = options.tip_vertex_ids ? *options.tip_vertex_ids : mano_tip_vertex_ids(m.side);

  if (auto t = r.text("bs_type"); t && *t != "lrotmin")
    throw InvalidInputError("MANO pickle '" + src + "': bs_type is '" + t->substr(0, 40) +
                            "', only 'lrotmin' pose blend shapes are supported");
  if (auto t = r.text("bs_style"); t && *t != "lbs")
    throw InvalidInputError("MANO pickle '" + src + "': bs_style is '" + t->substr(0, 40) +
                            "', only 'lbs' (linear blend skinning) is supported");

  Dense vt = r.dense(r.need("v_template"), "v_template");
  r.expect("v_template", vt.shape, {-1, 3});
  const int64_t V = vt.shape[0];
  if (V < 1) r.bad("v_template", "has no vertices");
  r.finite("v_template", vt.data);
  m.v_template = to_matrix(vt.data, V, 3);

  Dense sd = r.dense(r.need("shapedirs"), "shapedirs");
  r.expect("shapedirs", sd.shape, {V, 3, -1});
  if (sd.shape[2] < 1) r.bad("shapedirs", "has no shape components");
  r.finite("shapedirs", sd.data);
  m.shapedirs = to_matrix(sd.data, 3 * V, sd.shape[2]);
  if (m.side == Side::Left && options.left_shapedirs.value_or(default_left_shapedirs()) == LeftShapedirs::Smplx) {
    for (int64_t v = 0; v < V; ++v) m.shapedirs.row(Eigen::Index(3 * v)) *= -1.0;  // smplx's sign
    m.left_shapedirs_negated = true;
  }

  Dense pd = r.dense(r.need("posedirs"), "posedirs");
  r.expect("posedirs", pd.shape, {V, 3, 135});
  r.finite("posedirs", pd.data);
  m.posedirs = to_matrix(pd.data, 3 * V, 135);

  Dense jr = r.dense(r.need("J_regressor"), "J_regressor");
  r.expect("J_regressor", jr.shape, {16, V});
  r.finite("J_regressor", jr.data);
  m.J_regressor = to_matrix(jr.data, 16, V);

  Dense w = r.dense(r.need("weights"), "weights");
  r.expect("weights", w.shape, {V, 16});
  r.finite("weights", w.data);
  m.weights = to_matrix(w.data, V, 16);

  std::vector<int64_t> kshape;
  std::vector<int64_t> kt = r.ints(r.need("kintree_table"), "kintree_table", &kshape);
  r.expect("kintree_table", kshape, {2, 16});
  m.parents.assign(16, -1);
  for (int j = 0; j < 16; ++j) {
    const int64_t p = kt[size_t(j)];
    if (p == int64_t(kRootParentInFile) || p == -1) continue;
    int col = -1;
    for (int c = 0; c < 16; ++c)
      if (kt[size_t(16 + c)] == p) col = c;
    if (col < 0) r.bad("kintree_table", "names parent " + std::to_string(p) + " of joint " + std::to_string(j) + ", which is no joint id");
    m.parents[size_t(j)] = col;
  }

  std::vector<int64_t> fshape;
  std::vector<int64_t> f = r.ints(r.need("f"), "f", &fshape);
  r.expect("f", fshape, {-1, 3});
  if (fshape[0] < 1) r.bad("f", "has no faces");
  m.faces.resize(Eigen::Index(fshape[0]), 3);
  for (size_t k = 0; k < f.size(); ++k) {
    if (f[k] < 0 || f[k] >= V)
      r.bad("f", "holds vertex index " + std::to_string(f[k]) + ", outside [0, " + std::to_string(V) + ")");
    m.faces.data()[k] = int(f[k]);
  }

  const Value* hc = r.find("hands_components");
  const Value* hm = r.find("hands_mean");
  if (hc || hm) {
    if (!hc) r.need("hands_components");
    if (!hm) r.need("hands_mean");
    Dense c = r.dense(*hc, "hands_components");
    r.expect("hands_components", c.shape, {-1, 45});
    if (c.shape[0] > 45) r.bad("hands_components", "has " + std::to_string(c.shape[0]) + " components, at most 45 expected");
    r.finite("hands_components", c.data);
    m.hands_components = to_matrix(c.data, c.shape[0], 45);
    Dense mean = r.dense(*hm, "hands_mean");
    if (mean.data.size() != 45) r.bad("hands_mean", "has shape " + shape_str(mean.shape) + ", expected 45");
    r.finite("hands_mean", mean.data);
    m.hands_mean = Eigen::Map<const Eigen::VectorXd>(mean.data.data(), 45);
  }
  if (options.validate) validate_with_source(m, "MANO pickle", src);
  return m;
}

HandModel load_mano_pickle(const std::string& path, const LoadOptions& options) {
  return mano_from_pickle(pickle::parse_file(path), options);
}

HandModel load_model(const std::string& path, const LoadOptions& options) {
  std::vector<uint8_t> data = pickle::read_bytes(path);
  if (data.size() >= 8 && std::memcmp(data.data(), kMagic, 8) == 0) return oakhand_from_bytes(data, path, options);
  return mano_from_pickle(pickle::parse(data, path), options);
}

std::string mano_pickle_bytes(const HandModel& model) {
  validate(model);
  const int64_t V = model.num_vertices(), S = model.num_shape();
  pickle::Writer w(2);
  w.empty_dict();
  w.put();
  w.mark();

  write_key(w, "v_template");
  write_matrix(w, model.v_template, {V, 3});

  // shapedirs: Select over a Ch holding V x 3 x S (MANO's Ch has 20 components; we keep #S).
  write_key(w, "shapedirs");
  {
    RowMatXd sd = model.shapedirs;
    if (model.side == Side::Left && model.left_shapedirs_negated)
      for (int64_t v = 0; v < V; ++v) sd.row(Eigen::Index(3 * v)) *= -1.0;
    w.global("chumpy.reordering", "Select");
    w.empty_tuple();
    w.newobj();
    w.put();
    w.empty_dict();
    w.put();
    w.mark();
    write_key(w, "a");
    w.global("chumpy.ch", "Ch");
    w.empty_tuple();
    w.newobj();
    w.put();
    w.empty_dict();
    w.put();
    w.mark();
    write_key(w, "x");
    write_matrix(w, sd, {V, 3, S});
    write_chumpy_bookkeeping(w);
    w.setitems();
    w.build();
    write_key(w, "idxs");
    std::vector<int64_t> idx(static_cast<size_t>(V * 3 * S));
    for (size_t k = 0; k < idx.size(); ++k) idx[k] = int64_t(k);
    w.ndarray({int64_t(idx.size())}, "<i8", le_bytes(idx.data(), idx.size()));
    write_key(w, "preferred_shape");
    w.integer(V);
    w.integer(3);
    w.integer(S);
    w.tuple(3);
    w.put();
    write_chumpy_bookkeeping(w);
    w.setitems();
    w.build();
  }

  write_key(w, "posedirs");
  write_matrix(w, model.posedirs, {V, 3, 135});

  // J_regressor as scipy csc_matrix; every entry except +0.0 is kept (so -0.0 round-trips).
  write_key(w, "J_regressor");
  {
    std::vector<double> data;
    std::vector<int32_t> indices, indptr{0};
    for (int64_t c = 0; c < V; ++c) {
      for (int r = 0; r < 16; ++r) {
        double x = model.J_regressor(r, Eigen::Index(c));
        if (x != 0.0 || std::signbit(x)) {
          data.push_back(x);
          indices.push_back(r);
        }
      }
      indptr.push_back(int32_t(data.size()));
    }
    w.global("scipy.sparse.csc", "csc_matrix");
    w.empty_tuple();
    w.newobj();
    w.put();
    w.empty_dict();
    w.put();
    w.mark();
    write_key(w, "_shape");
    w.integer(16);
    w.integer(V);
    w.tuple(2);
    w.put();
    write_key(w, "maxprint");
    w.integer(50);
    write_key(w, "indices");
    w.ndarray({int64_t(indices.size())}, "<i4", le_bytes(indices.data(), indices.size()));
    write_key(w, "indptr");
    w.ndarray({int64_t(indptr.size())}, "<i4", le_bytes(indptr.data(), indptr.size()));
    write_key(w, "data");
    w.ndarray({int64_t(data.size())}, "<f8", f8_bytes(data.data(), data.size()));
    w.setitems();
    w.build();
  }

  write_key(w, "J");
  {
    RowMatXd J = model.J_regressor * model.v_template;
    write_matrix(w, J, {16, 3});
  }
  write_key(w, "weights");
  write_matrix(w, model.weights, {V, 16});

  write_key(w, "kintree_table");
  {
    std::vector<int64_t> kt(32);
    for (int j = 0; j < 16; ++j) {
      kt[size_t(j)] = model.parents[size_t(j)] < 0 ? int64_t(kRootParentInFile) : model.parents[size_t(j)];
      kt[size_t(16 + j)] = j;
    }
    w.ndarray({2, 16}, "<i8", le_bytes(kt.data(), kt.size()));
  }
  write_key(w, "f");
  {
    std::vector<uint32_t> f(static_cast<size_t>(model.faces.size()));
    for (size_t k = 0; k < f.size(); ++k) f[k] = uint32_t(model.faces.data()[k]);
    w.ndarray({int64_t(model.faces.rows()), 3}, "<u4", le_bytes(f.data(), f.size()));
  }
  if (model.hands_components.rows() > 0) {
    write_key(w, "hands_components");
    write_matrix(w, model.hands_components, {int64_t(model.hands_components.rows()), 45});
    write_key(w, "hands_mean");
    w.ndarray({45}, "<f8", f8_bytes(model.hands_mean.data(), 45));
  }
  write_key(w, "bs_type");
  w.py2_str("lrotmin");
  w.put();
  write_key(w, "bs_style");
  w.py2_str("lbs");
  w.put();
  w.setitems();
  return w.finish();
}

void save_mano_pickle(const HandModel& model, const std::string& path) {
  std::string bytes = mano_pickle_bytes(model);
  write_file(path, bytes.data(), bytes.size());
}

// ---------------------------------------------------------------- .oakhand

std::vector<uint8_t> oakhand_bytes(const HandModel& model) {
  validate(model);
  struct Blob {
    std::string name, dtype;
    std::vector<int64_t> shape;
    std::string bytes;
  };
  std::vector<Blob> blobs;
  auto mat = [&](const char* name, const RowMatXd& m) {
    blobs.push_back({name, "<f8", {int64_t(m.rows()), int64_t(m.cols())}, le_bytes(m.data(), size_t(m.size()))});
  };
  auto ints = [&](const char* name, const std::vector<int>& v, std::vector<int64_t> shape) {
    std::vector<int32_t> i32(v.begin(), v.end());
    blobs.push_back({name, "<i4", std::move(shape), le_bytes(i32.data(), i32.size())});
  };
  mat("v_template", model.v_template);
  mat("shapedirs", model.shapedirs);
  mat("posedirs", model.posedirs);
  mat("J_regressor", model.J_regressor);
  mat("weights", model.weights);
  ints("parents", model.parents, {int64_t(model.parents.size())});
  ints("faces", std::vector<int>(model.faces.data(), model.faces.data() + model.faces.size()),
       {int64_t(model.faces.rows()), 3});
  mat("hands_components", model.hands_components);
  blobs.push_back({"hands_mean", "<f8", {int64_t(model.hands_mean.size())},
                   le_bytes(model.hands_mean.data(), size_t(model.hands_mean.size()))});
  ints("vertex_regions", model.vertex_regions, {int64_t(model.vertex_regions.size())});
  std::vector<int> av;
  for (const auto& a : model.anchor_vertices) av.insert(av.end(), a.begin(), a.end());
  ints("anchor_vertices", av, {int64_t(model.anchor_vertices.size()), 3});
  std::vector<double> aw;
  for (const auto& a : model.anchor_weights) aw.insert(aw.end(), a.begin(), a.end());
  blobs.push_back({"anchor_weights", "<f8", {int64_t(model.anchor_weights.size()), 2}, le_bytes(aw.data(), aw.size())});

  nlohmann::json header;
  header["format"] = "oakhand";
  header["version"] = 1;
  header["name"] = model.name;
  header["side"] = model.side == Side::Left ? "left" : "right";
  header["tip_vertex_ids"] = model.tip_vertex_ids;
  if (model.left_shapedirs_negated) header["left_shapedirs"] = "smplx";
  nlohmann::json arrays = nlohmann::json::object();
  uint64_t offset = 0;
  for (const Blob& b : blobs) {
    arrays[b.name] = {{"dtype", b.dtype},
                      {"shape", b.shape},
                      {"offset", offset},
                      {"nbytes", b.bytes.size()},
                      {"crc32", crc32(reinterpret_cast<const uint8_t*>(b.bytes.data()), b.bytes.size())}};
    offset += (b.bytes.size() + 7) / 8 * 8;
  }
  header["arrays"] = arrays;
  std::string h = header.dump();
  std::vector<uint8_t> out(kMagic, kMagic + 8);
  uint64_t hl = h.size();
  for (int k = 0; k < 8; ++k) out.push_back(uint8_t((hl >> (8 * k)) & 0xFF));
  out.insert(out.end(), h.begin(), h.end());
  while (out.size() % 8) out.push_back(0);
  for (const Blob& b : blobs) {
    out.insert(out.end(), b.bytes.begin(), b.bytes.end());
    while (out.size() % 8) out.push_back(0);
  }
  return out;
}

void save_model(const HandModel& model, const std::string& path) {
  std::vector<uint8_t> bytes = oakhand_bytes(model);
  write_file(path, bytes.data(), bytes.size());
}

HandModel oakhand_from_bytes(const std::vector<uint8_t>& data, const std::string& source, const LoadOptions& options) {
  auto fail = [&](const std::string& msg) -> IOError { return IOError("hand model '" + source + "': " + msg); };
  if (data.size() < 16 || std::memcmp(data.data(), kMagic, 8) != 0) throw fail("not an .oakhand file (bad magic)");
  uint64_t hl = 0;
  for (int k = 7; k >= 0; --k) hl = (hl << 8) | data[size_t(8 + k)];
  if (hl > data.size() - 16) throw fail("header length " + std::to_string(hl) + " runs past the end of the file");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(data.begin() + 16, data.begin() + 16 + std::ptrdiff_t(hl));
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("header is not valid JSON (") + e.what() + ")");
  }
  const size_t data_start = (16 + size_t(hl) + 7) / 8 * 8;
  if (data_start > data.size()) throw fail("file ends inside the header padding");
  const size_t data_size = data.size() - data_start;
  // An integer of the header within [lo, hi]. A float is refused, even a whole one: converting
  // a float outside int's range to int is undefined behaviour, which fuzzing found here
  // (tip_vertex_ids of 7.8e30).
  auto integer = [&](const nlohmann::json& v, const std::string& what, int64_t lo, int64_t hi) -> int64_t {
    if (!v.is_number_integer()) throw fail(what + " is " + v.dump().substr(0, 40) + ", not an integer");
    const bool too_big = v.is_number_unsigned() && v.get<uint64_t>() > uint64_t(std::numeric_limits<int64_t>::max());
    const int64_t x = too_big ? std::numeric_limits<int64_t>::max() : v.get<int64_t>();
    if (too_big || x < lo || x > hi)
      throw fail(what + " is " + v.dump().substr(0, 40) + ", outside " + std::to_string(lo) + ".." + std::to_string(hi));
    return x;
  };
  constexpr int64_t kMaxInt64 = std::numeric_limits<int64_t>::max();
  HandModel m;
  try {
    if (header.value("format", std::string()) != "oakhand") throw fail("header format is not 'oakhand'");
    if (!header.contains("version") || !header["version"].is_number_integer() || header["version"].get<int64_t>() != 1)
      throw fail("unsupported .oakhand version " + header.value("version", nlohmann::json(0)).dump().substr(0, 40));
    m.name = header.value("name", std::string());
    const std::string side = header.value("side", std::string("right"));
    if (side != "right" && side != "left") throw fail("side is '" + side + "', expected 'right' or 'left'");
    m.side = side == "left" ? Side::Left : Side::Right;
    const nlohmann::json& tips = header.at("tip_vertex_ids");
    if (!tips.is_array() || tips.size() != 5) throw fail("tip_vertex_ids must list 5 vertex ids");
    for (int k = 0; k < 5; ++k)
      m.tip_vertex_ids[std::size_t(k)] = int(integer(tips[std::size_t(k)], "tip_vertex_ids[" + std::to_string(k) + "]", 0,
                                                     std::numeric_limits<int>::max()));
    if (header.contains("left_shapedirs"))
      m.left_shapedirs_negated = parse_left_shapedirs(header.at("left_shapedirs").get<std::string>()) == LeftShapedirs::Smplx;
    const nlohmann::json& arrays = header.at("arrays");

    // Returns the array's raw bytes after checking dtype, shape, bounds and checksum.
    auto blob = [&](const std::string& name, const std::string& dtype, size_t ndim,
                    std::vector<int64_t>& shape) -> const uint8_t* {
      if (!arrays.contains(name)) throw fail("array '" + name + "' is missing");
      const nlohmann::json& a = arrays.at(name);
      if (a.at("dtype").get<std::string>() != dtype)
        throw fail("array '" + name + "' has dtype " + a.at("dtype").dump() + ", expected " + dtype);
      const nlohmann::json& dims = a.at("shape");
      if (!dims.is_array()) throw fail("array '" + name + "' has no shape list");
      shape.clear();
      for (const nlohmann::json& d : dims) shape.push_back(integer(d, "array '" + name + "' shape", 0, kMaxInt64));
      if (shape.size() != ndim) throw fail("array '" + name + "' has " + std::to_string(shape.size()) + " dimensions, expected " + std::to_string(ndim));
      int64_t count = 1;
      for (int64_t d : shape)
        if (d < 0 || __builtin_mul_overflow(count, d, &count)) throw fail("array '" + name + "' has a bad shape");
      const uint64_t offset = uint64_t(integer(a.at("offset"), "array '" + name + "' offset", 0, kMaxInt64));
      const uint64_t nbytes = uint64_t(integer(a.at("nbytes"), "array '" + name + "' nbytes", 0, kMaxInt64));
      int64_t need;
      if (__builtin_mul_overflow(count, int64_t(dtype == "<f8" ? 8 : 4), &need) || uint64_t(need) != nbytes)
        throw fail("array '" + name + "' of shape " + shape_str(shape) + " declares " + std::to_string(nbytes) + " bytes");
      if (offset > data_size || nbytes > data_size - offset) throw fail("array '" + name + "' runs past the end of the file (truncated?)");
      const uint8_t* p = data.data() + data_start + offset;
      if (crc32(p, size_t(nbytes)) != uint32_t(integer(a.at("crc32"), "array '" + name + "' crc32", 0, 0xFFFFFFFFLL))) throw fail("array '" + name + "' fails its CRC-32 check (corrupt file)");
      return p;
    };
    auto mat = [&](const std::string& name) {
      std::vector<int64_t> s;
      const uint8_t* p = blob(name, "<f8", 2, s);
      RowMatXd out(static_cast<Eigen::Index>(s[0]), static_cast<Eigen::Index>(s[1]));
      from_le_bytes(p, size_t(out.size()), out.data());
      return out;
    };
    auto ints = [&](const std::string& name, size_t ndim, std::vector<int64_t>& s) {
      const uint8_t* p = blob(name, "<i4", ndim, s);
      int64_t n = 1;
      for (int64_t d : s) n *= d;
      std::vector<int32_t> v(static_cast<size_t>(n));
      from_le_bytes(p, v.size(), v.data());
      return std::vector<int>(v.begin(), v.end());
    };
    m.v_template = mat("v_template");
    m.shapedirs = mat("shapedirs");
    m.posedirs = mat("posedirs");
    m.J_regressor = mat("J_regressor");
    m.weights = mat("weights");
    std::vector<int64_t> s;
    m.parents = ints("parents", 1, s);
    std::vector<int> f = ints("faces", 2, s);
    if (s[1] != 3) throw fail("array 'faces' has shape " + shape_str(s) + ", expected Nx3");
    m.faces.resize(Eigen::Index(s[0]), 3);
    std::copy(f.begin(), f.end(), m.faces.data());
    m.hands_components = mat("hands_components");
    {
      std::vector<int64_t> hs;
      const uint8_t* p = blob("hands_mean", "<f8", 1, hs);
      m.hands_mean.resize(Eigen::Index(hs[0]));
      from_le_bytes(p, size_t(hs[0]), m.hands_mean.data());
    }
    m.vertex_regions = ints("vertex_regions", 1, s);
    std::vector<int> av = ints("anchor_vertices", 2, s);
    if (s[1] != 3) throw fail("array 'anchor_vertices' has shape " + shape_str(s) + ", expected Nx3");
    for (size_t k = 0; k < av.size(); k += 3) m.anchor_vertices.push_back({av[k], av[k + 1], av[k + 2]});
    {
      std::vector<int64_t> ws;
      const uint8_t* p = blob("anchor_weights", "<f8", 2, ws);
      if (ws[1] != 2) throw fail("array 'anchor_weights' has shape " + shape_str(ws) + ", expected Nx2");
      std::vector<double> aw(static_cast<size_t>(ws[0] * 2));
      from_le_bytes(p, aw.size(), aw.data());
      for (size_t k = 0; k < aw.size(); k += 2) m.anchor_weights.push_back({aw[k], aw[k + 1]});
    }
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("malformed header (") + e.what() + ")");
  }
  if (options.side) m.side = *options.side;
  if (options.tip_vertex_ids) m.tip_vertex_ids = *options.tip_vertex_ids;
  if (options.validate) validate_with_source(m, "hand model", source);
  return m;
}

HandModel load_oakhand(const std::string& path, const LoadOptions& options) {
  return oakhand_from_bytes(pickle::read_bytes(path), path, options);
}

// ---------------------------------------------------------------- hand_param.pkl

HandParams hand_params_from_pickle(const pickle::Document& doc) {
  const std::string& src = doc.source();
  const Value& root = doc.root();
  if (root.kind != Kind::Dict)
    throw InvalidInputError("hand parameters '" + src + "': top level is a " + root.describe() + ", expected a dict");
  auto values = [&](const char* key) {
    const Value* v = root.get(key);
    if (!v) throw InvalidInputError("hand parameters '" + src + "' have no key '" + key + "'");
    std::vector<double> out;
    if (v->kind == Kind::Array) {
      try {
        out = v->array.to_double();
      } catch (const IOError& e) {
        throw IOError("hand parameters '" + src + "': key '" + key + "': " + e.what());
      }
    } else if (v->kind == Kind::List || v->kind == Kind::Tuple) {
      for (const Value* e : v->items) {
        if (e->kind == Kind::Float) out.push_back(e->f);
        else if (e->kind == Kind::Int) out.push_back(double(e->i));
        else throw InvalidInputError("hand parameters '" + src + "': key '" + key + "' holds a " + e->describe());
      }
    } else {
      throw InvalidInputError("hand parameters '" + src + "': key '" + key + "' is a " + v->describe() + ", expected an array");
    }
    for (double x : out)
      if (!std::isfinite(x)) throw InvalidInputError("hand parameters '" + src + "': key '" + key + "' holds non-finite values");
    return out;
  };
  std::vector<double> pose = values("pose"), shape = values("shape"), tsl = values("tsl");
  if (pose.size() != 48)
    throw InvalidInputError("hand parameters '" + src + "': 'pose' has " + std::to_string(pose.size()) + " values, expected 48");
  if (shape.empty() || shape.size() > 300)
    throw InvalidInputError("hand parameters '" + src + "': 'shape' has " + std::to_string(shape.size()) + " values, expected 10");
  if (tsl.size() != 3)
    throw InvalidInputError("hand parameters '" + src + "': 'tsl' has " + std::to_string(tsl.size()) + " values, expected 3");
  HandParams p;
  p.pose = Eigen::Map<Eigen::VectorXd>(pose.data(), 48);
  p.shape = Eigen::Map<Eigen::VectorXd>(shape.data(), Eigen::Index(shape.size()));
  p.tsl = Eigen::Vector3d(tsl[0], tsl[1], tsl[2]);
  return p;
}

HandParams read_hand_params(const std::string& path) { return hand_params_from_pickle(pickle::parse_file(path)); }

void write_hand_params(const std::string& path, const HandParams& params, bool float32) {
  require(params.shape.size() >= 1, "write_hand_params: shape is empty");
  require(params.pose.allFinite() && params.shape.allFinite() && params.tsl.allFinite(),
          "write_hand_params: parameters hold non-finite values");
  pickle::Writer w(3);
  w.empty_dict();
  w.put();
  w.mark();
  auto arr = [&](const char* key, const double* p, size_t n) {
    w.unicode(key);
    w.put();
    if (float32) {
      std::vector<float> f(p, p + n);
      w.ndarray({int64_t(n)}, "<f4", le_bytes(f.data(), n));
    } else {
      w.ndarray({int64_t(n)}, "<f8", le_bytes(p, n));
    }
  };
  arr("pose", params.pose.data(), 48);
  arr("shape", params.shape.data(), size_t(params.shape.size()));
  arr("tsl", params.tsl.data(), 3);
  w.setitems();
  std::string bytes = w.finish();
  write_file(path, bytes.data(), bytes.size());
}

// ---------------------------------------------------------------- describe

namespace {

HandFileEntry entry_of(const std::string& key, const Value& v) {
  HandFileEntry e;
  e.key = key;
  auto int_tuple = [](const Value* t) {
    std::vector<int64_t> out;
    if (t && (t->kind == Kind::Tuple || t->kind == Kind::List))
      for (const Value* x : t->items)
        if (x->kind == Kind::Int) out.push_back(x->i);
    return out;
  };
  switch (v.kind) {
    case Kind::Array:
      e.type = v.array.shape.empty() ? "numpy scalar" : "ndarray";
      e.dtype = v.array.dtype.str();
      e.shape = v.array.shape;
      if (v.array.fortran) e.value = "Fortran order";
      break;
    case Kind::Object: {
      const Value* inner = nullptr;
      if (v.global == pickle::GlobalId::ChClass) {
        e.type = "chumpy Ch";
        inner = v.get("x");
        if (inner && inner->kind == Kind::Array) e.shape = inner->array.shape;
      } else if (v.global == pickle::GlobalId::SelectClass) {
        e.type = "chumpy Select";
        e.shape = int_tuple(v.get("preferred_shape"));
        const Value* a = v.get("a");
        inner = a && a->kind == Kind::Object ? a->get("x") : nullptr;
        if (inner && inner->kind == Kind::Array) e.value = "selected from a Ch of shape " + inner->array.shape_str();
      } else {
        e.type = "scipy csc_matrix";
        e.shape = int_tuple(v.get("_shape"));
        inner = v.get("data");
        if (inner && inner->kind == Kind::Array) e.value = std::to_string(inner->array.size()) + " non-zeros";
      }
      if (inner && inner->kind == Kind::Array) e.dtype = inner->array.dtype.str();
      break;
    }
    case Kind::Bytes:
    case Kind::Str:
      e.type = "str";
      e.value = v.s.size() <= 64 ? v.s : v.s.substr(0, 64) + "...";
      for (char& c : e.value)
        if (uint8_t(c) < 0x20 || uint8_t(c) >= 0x7f) c = '?';
      break;
    case Kind::Int:
      e.type = "int";
      e.value = std::to_string(v.i);
      break;
    case Kind::Float:
      e.type = "float";
      e.value = v.describe().substr(6);
      break;
    case Kind::Bool:
      e.type = "bool";
      e.value = v.b ? "True" : "False";
      break;
    default:
      e.type = v.describe();
  }
  return e;
}

}  // namespace

HandFileInfo describe_hand_file(const std::string& path) {
  HandFileInfo info;
  info.path = path;
  std::vector<uint8_t> data = pickle::read_bytes(path);
  auto fill_model = [&](const HandModel& m) {
    info.side = m.side;
    info.tip_vertex_ids = m.tip_vertex_ids;
    info.num_vertices = m.num_vertices();
    info.num_faces = int(m.faces.rows());
    info.num_joints = m.num_joints();
    info.num_shape = m.num_shape();
    info.num_pose_components = int(m.hands_components.rows());
    if (m.side == Side::Left)
      info.left_shapedirs = left_shapedirs_name(m.left_shapedirs_negated ? LeftShapedirs::Smplx : LeftShapedirs::Manotorch);
  };
  if (data.size() >= 8 && std::memcmp(data.data(), kMagic, 8) == 0) {
    info.format = "oakhand";
    info.side_source = "header";
    try {
      uint64_t hl = 0;
      for (int k = 7; k >= 0 && data.size() >= 16; --k) hl = (hl << 8) | data[size_t(8 + k)];
      if (data.size() >= 16 && hl <= data.size() - 16) {
        nlohmann::json h = nlohmann::json::parse(data.begin() + 16, data.begin() + 16 + std::ptrdiff_t(hl), nullptr, false);
        if (h.is_object() && h.contains("arrays") && h["arrays"].is_object())
          for (auto it = h["arrays"].begin(); it != h["arrays"].end(); ++it) {
            HandFileEntry e;
            e.key = it.key();
            e.type = "array";
            if (it->contains("dtype") && (*it)["dtype"].is_string()) e.dtype = (*it)["dtype"].get<std::string>();
            if (it->contains("shape") && (*it)["shape"].is_array())
              for (const auto& d : (*it)["shape"])
                if (d.is_number_integer()) e.shape.push_back(d.get<int64_t>());
            info.entries.push_back(e);
          }
      }
      fill_model(oakhand_from_bytes(data, path));
      info.loads = true;
    } catch (const Error& e) {
      info.error = e.what();
    }
    return info;
  }
  try {
    pickle::Document doc = pickle::parse(data, path);
    info.format = "pickle";
    info.pickle_protocol = doc.protocol();
    info.globals = doc.globals();
    const Value& root = doc.root();
    if (root.kind == Kind::Dict) {
      for (const auto& [k, v] : root.entries)
        info.entries.push_back(entry_of(k->is_string() ? k->s : k->describe(), *v));
      if (root.get("v_template")) {
        info.format = "mano-pickle";
        side_from_name(path, &info.side_source);
        fill_model(mano_from_pickle(doc));
      } else if (root.get("pose") && root.get("tsl")) {
        info.format = "hand-params";
        hand_params_from_pickle(doc);
      } else {
        throw InvalidInputError("pickle '" + path + "' is neither a MANO model nor hand parameters");
      }
    } else {
      info.entries.push_back(entry_of("(top level)", root));
      throw InvalidInputError("pickle '" + path + "' holds a " + root.describe() + ", not a dict of hand data");
    }
    info.loads = true;
  } catch (const Error& e) {
    if (info.format.empty()) info.format = "unknown";
    info.error = e.what();
  }
  return info;
}

nlohmann::json to_json(const HandFileInfo& info) {
  nlohmann::json j;
  j["path"] = info.path;
  j["format"] = info.format;
  if (info.pickle_protocol >= 0) j["pickle_protocol"] = info.pickle_protocol;
  if (!info.globals.empty()) j["globals"] = info.globals;
  nlohmann::json entries = nlohmann::json::array();
  for (const auto& e : info.entries) {
    nlohmann::json x{{"key", e.key}, {"type", e.type}};
    if (!e.dtype.empty()) x["dtype"] = e.dtype;
    if (!e.shape.empty() || e.type == "ndarray") x["shape"] = e.shape;
    if (!e.value.empty()) x["value"] = e.value;
    entries.push_back(x);
  }
  j["entries"] = entries;
  j["loads"] = info.loads;
  if (!info.error.empty()) j["error"] = info.error;
  if (info.side) {
    j["side"] = *info.side == Side::Left ? "left" : "right";
    j["side_source"] = info.side_source;
    if (!info.left_shapedirs.empty()) j["left_shapedirs"] = info.left_shapedirs;
    j["tip_vertex_ids"] = info.tip_vertex_ids;
    j["num_vertices"] = info.num_vertices;
    j["num_faces"] = info.num_faces;
    j["num_joints"] = info.num_joints;
    j["num_shape"] = info.num_shape;
    j["num_pose_components"] = info.num_pose_components;
  }
  return j;
}

}  // namespace oakink::hand
