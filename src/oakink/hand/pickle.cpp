#include "oakink/hand/pickle.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "oakink/core/errors.hpp"
#include "oakink/core/files.hpp"

namespace oakink::hand::pickle {

namespace {

constexpr bool kLittleHost = std::endian::native == std::endian::little;

// The allowed globals, by the (module, name) the file writes. Python 3 protocol < 3 maps
// builtins -> __builtin__ and copyreg -> copy_reg, so both spellings appear in files.
struct AllowedGlobal {
  const char* module;
  const char* name;
  GlobalId id;
};
constexpr AllowedGlobal kAllowed[] = {
    {"numpy.core.multiarray", "_reconstruct", GlobalId::Reconstruct},
    {"numpy._core.multiarray", "_reconstruct", GlobalId::Reconstruct},
    {"numpy", "ndarray", GlobalId::NdArrayClass},
    {"numpy", "dtype", GlobalId::DTypeClass},
    {"numpy.core.multiarray", "scalar", GlobalId::Scalar},
    {"numpy._core.multiarray", "scalar", GlobalId::Scalar},
    {"numpy.core.numeric", "_frombuffer", GlobalId::FromBuffer},
    {"numpy._core.numeric", "_frombuffer", GlobalId::FromBuffer},
    {"__builtin__", "set", GlobalId::SetClass},
    {"builtins", "set", GlobalId::SetClass},
    {"__builtin__", "frozenset", GlobalId::FrozenSetClass},
    {"builtins", "frozenset", GlobalId::FrozenSetClass},
    {"__builtin__", "bytes", GlobalId::BytesClass},
    {"builtins", "bytes", GlobalId::BytesClass},
    {"__builtin__", "object", GlobalId::ObjectClass},
    {"builtins", "object", GlobalId::ObjectClass},
    {"_codecs", "encode", GlobalId::CodecsEncode},
    {"copy_reg", "_reconstructor", GlobalId::Reconstructor},
    {"copyreg", "_reconstructor", GlobalId::Reconstructor},
    {"chumpy.ch", "Ch", GlobalId::ChClass},
    {"chumpy.reordering", "Select", GlobalId::SelectClass},
    {"scipy.sparse.csc", "csc_matrix", GlobalId::CscClass},
    {"scipy.sparse._csc", "csc_matrix", GlobalId::CscClass},
    {"scipy.sparse", "csc_matrix", GlobalId::CscClass},
    {"torch._utils", "_rebuild_tensor_v2", GlobalId::RebuildTensor},
    {"torch.storage", "_load_from_bytes", GlobalId::LoadFromBytes},
    {"collections", "OrderedDict", GlobalId::OrderedDictClass},
    {"torch", "DoubleStorage", GlobalId::TorchStorage},
    {"torch", "FloatStorage", GlobalId::TorchStorage},
    {"torch", "HalfStorage", GlobalId::TorchStorage},
    {"torch", "LongStorage", GlobalId::TorchStorage},
    {"torch", "IntStorage", GlobalId::TorchStorage},
    {"torch", "ShortStorage", GlobalId::TorchStorage},
    {"torch", "CharStorage", GlobalId::TorchStorage},
    {"torch", "ByteStorage", GlobalId::TorchStorage},
    {"torch", "BoolStorage", GlobalId::TorchStorage},
};

// The element type of a torch storage class ("torch.FloatStorage" -> <f4).
DType storage_dtype(const std::string& cls) {
  struct Entry {
    const char* name;
    char kind;
    int size;
  };
  static const Entry kTypes[] = {{"torch.DoubleStorage", 'f', 8}, {"torch.FloatStorage", 'f', 4}, {"torch.HalfStorage", 'f', 2},
                                 {"torch.LongStorage", 'i', 8},   {"torch.IntStorage", 'i', 4},   {"torch.ShortStorage", 'i', 2},
                                 {"torch.CharStorage", 'i', 1},   {"torch.ByteStorage", 'u', 1},  {"torch.BoolStorage", 'b', 1}};
  DType d;
  for (const auto& e : kTypes)
    if (cls == e.name) {
      d.kind = e.kind;
      d.itemsize = e.size;
      d.byteorder = e.size == 1 ? '|' : '<';
      d.name = std::string(1, e.kind) + std::to_string(e.size);
    }
  return d;
}

bool is_data_class(GlobalId id) {
  return id == GlobalId::ChClass || id == GlobalId::SelectClass || id == GlobalId::CscClass;
}

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::None: return "None";
    case Kind::Bool: return "bool";
    case Kind::Int: return "int";
    case Kind::BigInt: return "int";
    case Kind::Float: return "float";
    case Kind::Bytes: return "bytes";
    case Kind::Str: return "str";
    case Kind::Tuple: return "tuple";
    case Kind::List: return "list";
    case Kind::Dict: return "dict";
    case Kind::Set: return "set";
    case Kind::Array: return "ndarray";
    case Kind::DType: return "dtype";
    case Kind::Object: return "object";
    case Kind::Global: return "global";
  }
  return "?";
}

std::string opcode_name(uint8_t c) {
  if (c >= 0x20 && c < 0x7f) return std::string("'") + char(c) + "'";
  static const char* hex = "0123456789abcdef";
  return std::string("0x") + hex[c >> 4] + hex[c & 15];
}

// Appends code point cp as UTF-8.
void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out.push_back(char(cp));
  } else if (cp < 0x800) {
    out.push_back(char(0xC0 | (cp >> 6)));
    out.push_back(char(0x80 | (cp & 0x3F)));
  } else if (cp < 0x10000) {
    out.push_back(char(0xE0 | (cp >> 12)));
    out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(char(0x80 | (cp & 0x3F)));
  } else {
    out.push_back(char(0xF0 | (cp >> 18)));
    out.push_back(char(0x80 | ((cp >> 12) & 0x3F)));
    out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
    out.push_back(char(0x80 | (cp & 0x3F)));
  }
}

// Decodes UTF-8 text whose code points are all below 256 into those bytes (latin-1);
// false on malformed UTF-8 or a larger code point.
bool latin1_from_utf8(std::string_view s, std::string& out) {
  out.clear();
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    const uint8_t c = uint8_t(s[i]);
    if (c < 0x80) {
      out.push_back(char(c));
    } else if ((c >> 5) == 6 && i + 1 < s.size() && (uint8_t(s[i + 1]) >> 6) == 2) {
      const uint32_t cp = (uint32_t(c & 0x1F) << 6) | (uint8_t(s[i + 1]) & 0x3F);
      if (cp < 0x80 || cp > 0xFF) return false;  // overlong, or outside latin-1
      out.push_back(char(cp));
      ++i;
    } else {
      return false;
    }
  }
  return true;
}

bool mul_overflows(int64_t a, int64_t b, int64_t& r) {
  return __builtin_mul_overflow(a, b, &r);
}

double half_to_double(uint16_t h) {
  int sign = (h >> 15) & 1, exp = (h >> 10) & 0x1F, mant = h & 0x3FF;
  double v;
  if (exp == 0) v = std::ldexp(double(mant), -24);
  else if (exp == 31) v = mant ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity();
  else v = std::ldexp(double(mant | 0x400), exp - 25);
  return sign ? -v : v;
}

}  // namespace

// ---------------------------------------------------------------- DType / NdArray / Value

bool DType::supported() const {
  if (structured) return false;
  switch (kind) {
    case 'b': return itemsize == 1;
    case 'i':
    case 'u': return itemsize == 1 || itemsize == 2 || itemsize == 4 || itemsize == 8;
    case 'f': return itemsize == 2 || itemsize == 4 || itemsize == 8;
    default: return false;
  }
}

std::string DType::str() const {
  if (!supported()) return name.empty() ? std::string("?") : name;
  return std::string(1, itemsize == 1 ? '|' : byteorder) + kind + std::to_string(itemsize);
}

int64_t NdArray::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;  // checked for overflow when the array was built
  return n;
}

std::string NdArray::shape_str() const {
  if (shape.empty()) return "scalar";
  std::string s;
  for (size_t k = 0; k < shape.size(); ++k) {
    if (k) s += 'x';
    s += std::to_string(shape[k]);
  }
  return s;
}

namespace {

// Calls f(c_index, storage_index) for every element, in C order.
template <class F>
void for_each_element(const NdArray& a, F&& f) {
  const int64_t n = a.size();
  if (!a.fortran || a.shape.size() < 2) {
    for (int64_t i = 0; i < n; ++i) f(i, i);
    return;
  }
  const size_t nd = a.shape.size();
  std::vector<int64_t> fstride(nd), idx(nd, 0);
  int64_t st = 1;
  for (size_t k = 0; k < nd; ++k) {
    fstride[k] = st;
    st *= a.shape[k];
  }
  int64_t off = 0;
  for (int64_t i = 0; i < n; ++i) {
    f(i, off);
    for (size_t k = nd; k-- > 0;) {  // C-order odometer: last index fastest
      if (++idx[k] < a.shape[k]) {
        off += fstride[k];
        break;
      }
      off -= fstride[k] * (a.shape[k] - 1);
      idx[k] = 0;
    }
  }
}

// Reads element bytes into a host-order unsigned integer.
uint64_t load_bits(const uint8_t* p, int size, bool swap) {
  uint8_t tmp[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 0; k < size; ++k) tmp[k] = swap ? p[size - 1 - k] : p[k];
  switch (size) {
    case 1: return tmp[0];
    case 2: { uint16_t v; std::memcpy(&v, tmp, 2); return v; }
    case 4: { uint32_t v; std::memcpy(&v, tmp, 4); return v; }
    default: { uint64_t v; std::memcpy(&v, tmp, 8); return v; }
  }
}

void require_readable(const NdArray& a) {
  if (!a.built) throw IOError("ndarray was never given its data (no BUILD)");
  if (a.object_data || !a.dtype.supported())
    throw IOError("ndarray of dtype '" + a.dtype.str() + "' cannot be read as numbers");
  if (!a.raw || int64_t(a.raw->size()) != a.size() * a.dtype.itemsize)
    throw IOError("ndarray data size does not match its shape " + a.shape_str());
}

bool needs_swap(const DType& d) {
  if (d.itemsize == 1 || d.byteorder == '|') return false;
  return (d.byteorder == '>') == kLittleHost;
}

}  // namespace

std::vector<double> NdArray::to_double() const {
  require_readable(*this);
  std::vector<double> out(static_cast<size_t>(size()));
  const auto* base = reinterpret_cast<const uint8_t*>(raw->data());
  const int is = dtype.itemsize;
  const bool swap = needs_swap(dtype);
  const char k = dtype.kind;
  for_each_element(*this, [&](int64_t ci, int64_t si) {
    uint64_t bits = load_bits(base + si * is, is, swap);
    double v = 0;
    if (k == 'f') {
      if (is == 8) { std::memcpy(&v, &bits, 8); }
      else if (is == 4) { uint32_t b32 = uint32_t(bits); float fv; std::memcpy(&fv, &b32, 4); v = fv; }
      else v = half_to_double(uint16_t(bits));
    } else if (k == 'u' || k == 'b') {
      v = double(bits);
    } else {
      int shift = 64 - 8 * is;
      v = double(int64_t(bits << shift) >> shift);
    }
    out[size_t(ci)] = v;
  });
  return out;
}

std::vector<int64_t> NdArray::to_int64() const {
  require_readable(*this);
  if (dtype.kind == 'f') {
    std::vector<double> d = to_double();
    std::vector<int64_t> out(d.size());
    for (size_t i = 0; i < d.size(); ++i) {
      if (!(std::abs(d[i]) < 9.2e18) || d[i] != std::floor(d[i]))
        throw IOError("float ndarray holds a value that is not a whole number (" + std::to_string(d[i]) + ")");
      out[i] = int64_t(d[i]);
    }
    return out;
  }
  std::vector<int64_t> out(static_cast<size_t>(size()));
  const auto* base = reinterpret_cast<const uint8_t*>(raw->data());
  const int is = dtype.itemsize;
  const bool swap = needs_swap(dtype);
  const bool sign = dtype.kind == 'i';
  for_each_element(*this, [&](int64_t ci, int64_t si) {
    uint64_t bits = load_bits(base + si * is, is, swap);
    if (sign) {
      int shift = 64 - 8 * is;
      out[size_t(ci)] = int64_t(bits << shift) >> shift;
    } else {
      out[size_t(ci)] = int64_t(bits);  // uint64 above 2^63 wraps (documented)
    }
  });
  return out;
}

const Value* Value::get(std::string_view key) const {
  if (kind != Kind::Dict && kind != Kind::Object) return nullptr;
  for (size_t k = entries.size(); k-- > 0;) {
    const Value* kv = entries[k].first;
    if (kv->is_string() && kv->s == key) return entries[k].second;
  }
  return nullptr;
}

std::string Value::describe() const {
  switch (kind) {
    case Kind::None: return "None";
    case Kind::Bool: return b ? "True" : "False";
    case Kind::Int: return "int " + std::to_string(i);
    case Kind::BigInt: return "int (large)";
    case Kind::Float: {
      std::ostringstream o;
      o << "float " << f;
      return o.str();
    }
    case Kind::Bytes:
    case Kind::Str: {
      bool printable = s.size() <= 32 && std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c < 0x7f; });
      std::string t = kind == Kind::Bytes ? "bytes" : "str";
      return printable ? t + " '" + s + "'" : t + " (" + std::to_string(s.size()) + " bytes)";
    }
    case Kind::Tuple: return "tuple (" + std::to_string(items.size()) + ")";
    case Kind::List: return "list (" + std::to_string(items.size()) + ")";
    case Kind::Set: return "set (" + std::to_string(items.size()) + ")";
    case Kind::Dict: return "dict (" + std::to_string(entries.size()) + " keys)";
    case Kind::Array: return "ndarray " + array.dtype.str() + " " + array.shape_str() + (array.fortran ? " (Fortran order)" : "");
    case Kind::DType: return "dtype " + dtype.str();
    case Kind::Object: return s + " object";
    case Kind::Global: return "global " + s;
  }
  return "?";
}

// ---------------------------------------------------------------- Parser

class Parser {
 public:
  Parser(std::span<const uint8_t> data, const std::string& source, const ParseOptions& options, Document& doc)
      : d_(data), opt_(options), doc_(doc) {
    doc_.source_ = source;
    budget_ = opt_.budget_base + opt_.budget_factor * data.size();
  }

  void run() {
    while (true) {
      if (pos_ >= d_.size()) fail_at(pos_, "the pickle ends before its STOP opcode (truncated file?)");
      op_pos_ = pos_;
      op_ = d_[pos_++];
      if (dispatch()) return;
    }
  }

 private:
  // ------------------------------------------------------------ errors and input
  [[noreturn]] void fail_at(size_t offset, const std::string& msg) {
    throw IOError("pickle '" + doc_.source_ + "': " + msg + " at byte " + std::to_string(offset));
  }
  [[noreturn]] void fail(const std::string& msg) {
    fail_at(op_pos_, msg + " (opcode " + opcode_name(op_) + ")");
  }
  size_t remaining() const { return d_.size() - pos_; }
  std::string_view take(size_t n) {
    if (n > remaining())
      fail("a length of " + std::to_string(n) + " bytes runs past the end of the file (" +
           std::to_string(remaining()) + " bytes left)");
    std::string_view v(reinterpret_cast<const char*>(d_.data()) + pos_, n);
    pos_ += n;
    return v;
  }
  uint64_t le(int n) {
    std::string_view b = take(size_t(n));
    uint64_t v = 0;
    for (int k = n; k-- > 0;) v = (v << 8) | uint8_t(b[size_t(k)]);
    return v;
  }
  std::string_view line() {
    const uint8_t* start = d_.data() + pos_;
    const void* nl = std::memchr(start, '\n', remaining());
    if (!nl) fail("a text argument has no terminating newline (truncated file?)");
    size_t n = size_t(static_cast<const uint8_t*>(nl) - start);
    std::string_view v(reinterpret_cast<const char*>(start), n);
    pos_ += n + 1;
    if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
    return v;
  }
  void charge(size_t bytes) {
    if (bytes > budget_) fail("the pickle needs more memory than its size justifies (hostile or corrupt file)");
    budget_ -= bytes;
  }

  // ------------------------------------------------------------ values and stack
  Value* make(Kind k) {
    charge(sizeof(Value));
    doc_.values_.push_back(std::make_unique<Value>());
    Value* v = doc_.values_.back().get();
    v->kind = k;
    return v;
  }
  Value* make_string(Kind k, std::string_view s) {
    charge(s.size());
    Value* v = make(k);
    v->s.assign(s);
    return v;
  }
  Value* make_int(int64_t i) {
    Value* v = make(Kind::Int);
    v->i = i;
    return v;
  }
  size_t floor() const { return marks_.empty() ? 0 : marks_.back(); }
  void push(Value* v) {
    if (stack_.size() >= opt_.max_stack) fail("the stack grows beyond " + std::to_string(opt_.max_stack) + " values");
    stack_.push_back(v);
  }
  Value* top() {
    if (stack_.size() <= floor()) fail("stack underflow");
    return stack_.back();
  }
  Value* pop() {
    Value* v = top();
    stack_.pop_back();
    return v;
  }
  // Pops everything above the last MARK (and the mark itself).
  std::vector<Value*> pop_mark() {
    if (marks_.empty()) fail("no MARK on the stack");
    size_t m = marks_.back();
    marks_.pop_back();
    std::vector<Value*> items(stack_.begin() + std::ptrdiff_t(m), stack_.end());
    stack_.resize(m);
    return items;
  }
  void add_items(Value* target, const std::vector<Value*>& items) {
    charge(items.size() * sizeof(Value*));
    target->items.insert(target->items.end(), items.begin(), items.end());
  }
  void set_items(Value* dict, const std::vector<Value*>& kv) {
    if (kv.size() % 2) fail("odd number of items for a dict");
    charge(kv.size() * sizeof(Value*));
    for (size_t k = 0; k < kv.size(); k += 2) dict->entries.emplace_back(kv[k], kv[k + 1]);
  }
  void memo_put(uint64_t idx) {
    Value* v = top();
    charge(48);
    memo_[idx] = v;
  }
  void memo_get(uint64_t idx) {
    auto it = memo_.find(idx);
    if (it == memo_.end()) fail("memo entry " + std::to_string(idx) + " is missing");
    push(it->second);
  }

  // ------------------------------------------------------------ numbers and strings
  Value* int_from_text(std::string_view t) {
    if (!t.empty() && t.back() == 'L') t.remove_suffix(1);
    std::string_view digits = t;
    if (!digits.empty() && (digits[0] == '+' || digits[0] == '-')) digits.remove_prefix(1);
    if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      fail("malformed integer '" + std::string(t.substr(0, 40)) + "'");
    if (!t.empty() && t[0] == '+') t.remove_prefix(1);
    int64_t v = 0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec == std::errc::result_out_of_range) return make_string(Kind::BigInt, t);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size()) fail("malformed integer");
    return make_int(v);
  }
  // LONG1 / LONG4 payload: little-endian two's complement.
  Value* int_from_bytes(std::string_view b) {
    if (b.empty()) return make_int(0);
    bool neg = uint8_t(b.back()) & 0x80;
    size_t n = b.size();
    // Drop redundant sign-extension bytes.
    while (n > 1 && uint8_t(b[n - 1]) == (neg ? 0xFF : 0x00) && ((uint8_t(b[n - 2]) & 0x80) != 0) == neg) --n;
    if (n > 8) {
      Value* v = make_string(Kind::BigInt, b);
      return v;
    }
    uint64_t u = neg ? ~uint64_t(0) : 0;
    for (size_t k = 0; k < n; ++k) {
      u &= ~(uint64_t(0xFF) << (8 * k));
      u |= uint64_t(uint8_t(b[k])) << (8 * k);
    }
    return make_int(int64_t(u));
  }
  // Protocol 0 STRING: a Python repr, quoted, with backslash escapes.
  Value* quoted_string(std::string_view t) {
    if (t.size() < 2 || (t[0] != '\'' && t[0] != '"') || t.back() != t[0]) fail("STRING argument is not quoted");
    t = t.substr(1, t.size() - 2);
    std::string out;
    out.reserve(t.size());
    for (size_t k = 0; k < t.size(); ++k) {
      char c = t[k];
      if (c != '\\') {
        out.push_back(c);
        continue;
      }
      if (++k >= t.size()) fail("STRING ends with a backslash");
      char e = t[k];
      switch (e) {
        case 'n': out.push_back('\n'); break;
        case 't': out.push_back('\t'); break;
        case 'r': out.push_back('\r'); break;
        case 'a': out.push_back('\a'); break;
        case 'b': out.push_back('\b'); break;
        case 'f': out.push_back('\f'); break;
        case 'v': out.push_back('\v'); break;
        case '\\': out.push_back('\\'); break;
        case '\'': out.push_back('\''); break;
        case '"': out.push_back('"'); break;
        case '\n': break;
        case 'x': {
          if (k + 2 >= t.size()) fail("bad \\x escape in STRING");
          unsigned v = 0;
          auto r = std::from_chars(t.data() + k + 1, t.data() + k + 3, v, 16);
          if (r.ptr != t.data() + k + 3) fail("bad \\x escape in STRING");
          out.push_back(char(v));
          k += 2;
          break;
        }
        default:
          if (e >= '0' && e <= '7') {
            unsigned v = 0;
            size_t n = 0;
            while (n < 3 && k + n < t.size() && t[k + n] >= '0' && t[k + n] <= '7') v = v * 8 + unsigned(t[k + n++] - '0');
            out.push_back(char(v & 0xFF));
            k += n - 1;
          } else {
            out.push_back('\\');
            out.push_back(e);
          }
      }
    }
    return make_string(Kind::Bytes, out);
  }
  // Protocol 0 UNICODE: raw-unicode-escape (latin-1 bytes, \uXXXX and \UXXXXXXXX escapes).
  Value* raw_unicode(std::string_view t) {
    std::string out;
    out.reserve(t.size());
    for (size_t k = 0; k < t.size(); ++k) {
      uint8_t c = uint8_t(t[k]);
      if (c == '\\' && k + 1 < t.size() && (t[k + 1] == 'u' || t[k + 1] == 'U')) {
        size_t n = t[k + 1] == 'u' ? 4 : 8;
        if (k + 2 + n > t.size()) fail("bad \\u escape in UNICODE");
        uint32_t cp = 0;
        auto r = std::from_chars(t.data() + k + 2, t.data() + k + 2 + n, cp, 16);
        if (r.ptr != t.data() + k + 2 + n || cp > 0x10FFFF) fail("bad \\u escape in UNICODE");
        append_utf8(out, cp);
        k += 1 + n;
      } else {
        append_utf8(out, c);
      }
    }
    return make_string(Kind::Str, out);
  }

  // ------------------------------------------------------------ globals and calls
  Value* resolve_global(std::string_view module, std::string_view name) {
    std::string full = std::string(module) + "." + std::string(name);
    for (const auto& a : kAllowed) {
      if (module == a.module && name == a.name) {
        if (std::find(doc_.globals_.begin(), doc_.globals_.end(), full) == doc_.globals_.end()) {
          charge(full.size() + 32);
          doc_.globals_.push_back(full);
        }
        Value* v = make_string(Kind::Global, full);
        v->global = a.id;
        return v;
      }
    }
    std::string shown = full.size() > 120 ? full.substr(0, 120) + "..." : full;
    for (char& c : shown)
      if (uint8_t(c) < 0x20 || uint8_t(c) >= 0x7f) c = '?';
    throw SecurityError("pickle '" + doc_.source_ + "' references the forbidden global '" + shown + "' at byte " +
                        std::to_string(op_pos_) +
                        "; only numpy, chumpy and scipy data classes are allowed and nothing is executed");
  }

  bool as_int(const Value* v, int64_t& out) const {
    if (v->kind == Kind::Int) { out = v->i; return true; }
    if (v->kind == Kind::Bool) { out = v->b; return true; }
    return false;
  }
  std::vector<int64_t> shape_of(const Value* v) {
    std::vector<int64_t> shape;
    if (v->kind == Kind::Int) {
      shape.push_back(v->i);
    } else if (v->kind == Kind::Tuple || v->kind == Kind::List) {
      for (const Value* e : v->items) {
        int64_t d;
        if (!as_int(e, d)) fail("ndarray shape holds a " + std::string(kind_name(e->kind)) + ", not an int");
        shape.push_back(d);
      }
    } else {
      fail("ndarray shape is a " + std::string(kind_name(v->kind)) + ", not a tuple");
    }
    if (shape.size() > 32) fail("ndarray has more than 32 dimensions");
    int64_t n = 1;
    for (int64_t d : shape) {
      if (d < 0) fail("ndarray shape has a negative dimension");
      if (mul_overflows(n, d, n)) fail("ndarray shape overflows");
    }
    return shape;
  }
  void check_data_size(const NdArray& a, size_t bytes) {
    if (!a.dtype.supported()) return;  // only numeric dtypes are read; others fail on access
    int64_t need;
    if (mul_overflows(a.size(), int64_t(a.dtype.itemsize), need) || uint64_t(need) != bytes)
      fail("ndarray of shape " + a.shape_str() + " and dtype " + a.dtype.str() + " needs " +
           (need >= 0 ? std::to_string(need) : std::string("too many")) + " bytes but holds " + std::to_string(bytes));
  }

  DType parse_dtype(std::string_view t) {
    DType d;
    d.name.assign(t.substr(0, 32));
    charge(d.name.size());
    if (!t.empty() && (t[0] == '<' || t[0] == '>' || t[0] == '|' || t[0] == '=')) {
      d.byteorder = t[0] == '=' ? (kLittleHost ? '<' : '>') : t[0];
      t.remove_prefix(1);
    }
    if (t.empty()) fail("empty dtype name");
    d.kind = t[0];
    int size = 0;
    auto r = std::from_chars(t.data() + 1, t.data() + t.size(), size);
    if (t.size() == 1 || r.ptr != t.data() + t.size() || size <= 0) {
      d.kind = '?';  // a type code numpy does not write in pickles; unsupported on access
      d.itemsize = 0;
    } else {
      d.itemsize = size;
    }
    if (d.kind == 'U') d.itemsize *= 4;
    return d;
  }

  // REDUCE / calls: emulates the few allowed callables on checked arguments.
  Value* call(const Value* fn, const Value* args) {
    if (fn->kind != Kind::Global) fail("REDUCE calls a " + std::string(kind_name(fn->kind)) + ", not a global");
    if (args->kind != Kind::Tuple) fail("REDUCE arguments are not a tuple");
    const auto& a = args->items;
    auto bad = [&]() { bad_call(fn, a.size()); };
    switch (fn->global) {
      case GlobalId::Reconstruct: {
        if (a.size() != 3 || a[0]->kind != Kind::Global || a[0]->global != GlobalId::NdArrayClass) bad();
        Value* v = make(Kind::Array);
        v->array.dtype.kind = 'u';
        v->array.dtype.itemsize = 1;
        return v;
      }
      case GlobalId::DTypeClass: {
        if (a.empty() || a.size() > 3 || !a[0]->is_string()) bad();
        Value* v = make(Kind::DType);
        v->dtype = parse_dtype(a[0]->s);
        return v;
      }
      case GlobalId::Scalar: {
        if (a.empty() || a.size() > 2 || a[0]->kind != Kind::DType) bad();
        Value* v = make(Kind::Array);
        v->array.dtype = a[0]->dtype;
        v->array.built = true;
        if (a.size() == 2 && a[1]->kind == Kind::Bytes) {
          v->array.raw = &a[1]->s;
          check_data_size(v->array, a[1]->s.size());
        } else {
          v->array.object_data = true;
        }
        return v;
      }
      case GlobalId::FromBuffer: {
        if (a.size() != 4 || a[0]->kind != Kind::Bytes || a[1]->kind != Kind::DType || !a[3]->is_string()) bad();
        Value* v = make(Kind::Array);
        v->array.dtype = a[1]->dtype;
        v->array.shape = shape_of(a[2]);
        v->array.fortran = a[3]->s == "F";
        v->array.built = true;
        v->array.raw = &a[0]->s;
        check_data_size(v->array, a[0]->s.size());
        return v;
      }
      case GlobalId::SetClass:
      case GlobalId::FrozenSetClass: {
        Value* v = make(Kind::Set);
        if (a.empty()) return v;
        if (a.size() != 1 || (a[0]->kind != Kind::List && a[0]->kind != Kind::Tuple && a[0]->kind != Kind::Set)) bad();
        add_items(v, a[0]->items);
        return v;
      }
      case GlobalId::BytesClass: {
        if (a.empty()) return make(Kind::Bytes);
        if (a.size() == 1 && a[0]->kind == Kind::Bytes) return make_string(Kind::Bytes, a[0]->s);
        bad_call(fn, a.size());
      }
      case GlobalId::CodecsEncode: {
        if (a.size() != 2 || a[0]->kind != Kind::Str || !a[1]->is_string()) bad();
        std::string enc = a[1]->s;
        std::transform(enc.begin(), enc.end(), enc.begin(), [](char c) { return char(std::tolower(uint8_t(c))); });
        if (enc != "latin1" && enc != "latin-1" && enc != "iso-8859-1" && enc != "iso8859-1" && enc != "l1")
          fail("_codecs.encode with encoding '" + a[1]->s.substr(0, 20) + "' is not supported");
        std::string out;
        if (!latin1_from_utf8(a[0]->s, out)) fail("_codecs.encode of text that is not valid latin-1 UTF-8");
        return make_string(Kind::Bytes, out);
      }
      case GlobalId::Reconstructor: {
        if (a.size() != 3 || a[0]->kind != Kind::Global) bad();
        if (!is_data_class(a[0]->global))
          throw SecurityError("pickle '" + doc_.source_ + "': copy_reg._reconstructor of '" + a[0]->s +
                              "' is not allowed (only chumpy and scipy data classes) at byte " + std::to_string(op_pos_));
        return make_object(a[0]);
      }
      case GlobalId::ChClass:
      case GlobalId::SelectClass:
      case GlobalId::CscClass:
        if (!a.empty()) bad();
        return make_object(fn);
      case GlobalId::OrderedDictClass:
        if (!a.empty()) bad();
        return make(Kind::Dict);
      case GlobalId::LoadFromBytes:
        // A storage stream holds storages only: a tensor inside one (and so a nesting as deep
        // as the file allows) is refused.
        if (storage_mode_) fail("a tensor inside a tensor's storage stream");
        if (a.size() != 1 || a[0]->kind != Kind::Bytes) bad();
        return load_torch_storage(a[0]->s);
      case GlobalId::RebuildTensor:
        if (storage_mode_) fail("a tensor inside a tensor's storage stream");
        return rebuild_tensor(a);
      default:
        bad_call(fn, a.size());
    }
  }
  // torch.storage._load_from_bytes: a legacy torch.save stream of one storage (torch/serialization.py
  // _legacy_save): the magic number, the protocol version 1001, system info, the storage's
  // persistent id ('storage', class, key, location, size, None), the list of keys, then per key
  // its element count (int64) and elements. Read with a nested parser on the same document.
  Value* load_torch_storage(const std::string& blob) {
    const std::span<const uint8_t> b(reinterpret_cast<const uint8_t*>(blob.data()), blob.size());
    Parser sub(b, doc_.source_, opt_, doc_);
    sub.storage_mode_ = true;
    sub.budget_ = budget_;  // one budget for the whole file: what the stream takes, the file has no more
    Value* const outer_root = doc_.root_;
    const int outer_protocol = doc_.protocol_;
    auto next = [&]() {
      if (sub.pos_ >= b.size()) fail("a tensor's storage bytes end early");
      sub.run();
      return doc_.root_;
    };
    const Value* magic = next();
    // 0x1950a86a20f9469cfc6c, written as LONG1 (little-endian two's complement bytes).
    static const std::string kMagic("\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8\x50\x19", 10);
    if (magic->kind != Kind::BigInt || magic->s != kMagic) fail("a tensor's storage is not a legacy torch.save stream");
    const Value* version = next();
    if (version->kind != Kind::Int || version->i != 1001)
      fail("a tensor's storage has torch.save protocol " + (version->kind == Kind::Int ? std::to_string(version->i) : "?") +
           ", not 1001");
    const Value* info = next();
    if (info->kind != Kind::Dict) fail("a tensor's storage has no system info");
    if (const Value* le = info->get("little_endian"); le && le->kind == Kind::Bool && !le->b)
      fail("a tensor's storage was written big-endian");
    Value* storage = next();
    if (storage->kind != Kind::Array || sub.storages_.size() != 1) fail("a tensor's storage stream holds no single storage");
    const Value* keys = next();
    if (keys->kind != Kind::List || keys->items.size() != 1 || !keys->items[0]->is_string())
      fail("a tensor's storage stream has no key list");
    sub.op_pos_ = sub.pos_;
    const int64_t count = int64_t(sub.le(8));
    NdArray& arr = storage->array;
    if (arr.shape.size() != 1 || count != arr.shape[0])
      fail("a tensor's storage holds " + std::to_string(count) + " elements where its header says " +
           (arr.shape.empty() ? std::string("?") : std::to_string(arr.shape[0])));
    const Value* data = make_string(Kind::Bytes, sub.take(size_t(count) * size_t(arr.dtype.itemsize)));
    arr.raw = &data->s;
    arr.built = true;
    budget_ = sub.budget_;
    doc_.root_ = outer_root;
    doc_.protocol_ = outer_protocol;
    return storage;
  }

  // torch._utils._rebuild_tensor_v2(storage, offset, size, stride, requires_grad, hooks[, metadata]):
  // the C-order array of the view.
  Value* rebuild_tensor(const std::vector<Value*>& a) {
    if (a.size() < 6 || a.size() > 7 || a[0]->kind != Kind::Array || !a[0]->array.built)
      fail("_rebuild_tensor_v2 needs a storage, offset, size, stride, requires_grad and hooks");
    if (a[5]->kind != Kind::Dict || !a[5]->entries.empty()) fail("a tensor with backward hooks is not supported");
    const NdArray& st = a[0]->array;
    int64_t offset = 0;
    if (!as_int(a[1], offset) || offset < 0) fail("a tensor's storage offset is not a non-negative integer");
    const std::vector<int64_t> size = shape_of(a[2]), stride = shape_of(a[3]);
    if (size.size() != stride.size()) fail("a tensor's size and stride differ in length");
    int64_t last = offset, n = 1;
    for (std::size_t k = 0; k < size.size(); ++k) {
      if (stride[k] < 0) fail("a tensor with a negative stride is not supported");
      int64_t span = 0;
      if (size[k] == 0) n = 0;
      else if (mul_overflows(size[k] - 1, stride[k], span) || span > std::numeric_limits<int64_t>::max() - last)
        fail("a tensor's strides overflow");
      else last += span;
      n *= size[k];  // shape_of checked the product
    }
    if (n > 0 && last >= st.shape[0]) fail("a tensor's view runs past its storage");
    Value* v = make(Kind::Array);
    v->array.dtype = st.dtype;
    v->array.shape = size;
    v->array.built = true;
    const std::size_t item = std::size_t(st.dtype.itemsize);
    charge(std::size_t(n) * item);
    std::string out(std::size_t(n) * item, '\0');
    std::vector<int64_t> idx(size.size(), 0);
    for (int64_t e = 0; e < n; ++e) {
      int64_t at = offset;
      for (std::size_t k = 0; k < size.size(); ++k) at += idx[k] * stride[k];
      std::memcpy(out.data() + std::size_t(e) * item, st.raw->data() + std::size_t(at) * item, item);
      for (std::size_t k = size.size(); k-- > 0;) {
        if (++idx[k] < size[k]) break;
        idx[k] = 0;
      }
    }
    const Value* raw = make_string(Kind::Bytes, out);
    v->array.raw = &raw->s;
    return v;
  }

  // BINPERSID inside _load_from_bytes: ('storage', class, key, location, size, view metadata).
  Value* persistent_storage(const Value* pid) {
    if (!storage_mode_) fail("persistent ids are not supported");
    if (pid->kind != Kind::Tuple || pid->items.size() != 6 || !pid->items[0]->is_string() || pid->items[0]->s != "storage" ||
        pid->items[1]->kind != Kind::Global || pid->items[1]->global != GlobalId::TorchStorage || !pid->items[3]->is_string())
      fail("a persistent id that is not a torch storage");
    if (pid->items[3]->s != "cpu") fail("a tensor on '" + pid->items[3]->s.substr(0, 20) + "' (only CPU tensors are read)");
    int64_t n = 0;
    if (!as_int(pid->items[4], n) || n < 0) fail("a torch storage with a bad size");
    if (pid->items[5]->kind != Kind::None) fail("a torch storage view is not supported");
    Value* v = make(Kind::Array);
    v->array.dtype = storage_dtype(pid->items[1]->s);
    v->array.shape = {n};
    storages_.push_back(v);
    return v;
  }

  [[noreturn]] void bad_call(const Value* fn, size_t nargs) {
    fail("unsupported call of " + fn->s + " with " + std::to_string(nargs) + " arguments");
  }
  Value* make_object(const Value* cls) {
    Value* v = make_string(Kind::Object, cls->s);
    v->global = cls->global;
    return v;
  }
  Value* new_object(const Value* cls, const Value* args) {
    if (cls->kind != Kind::Global || !is_data_class(cls->global))
      fail("NEWOBJ of " + (cls->kind == Kind::Global ? cls->s : std::string("a ") + kind_name(cls->kind)) +
           " is not supported");
    if (args->kind != Kind::Tuple) fail("NEWOBJ arguments are not a tuple");
    return make_object(cls);
  }

  void build(Value* target, Value* state) {
    switch (target->kind) {
      case Kind::Array: {
        NdArray& arr = target->array;
        if (arr.built) fail("BUILD on an ndarray that already has data");
        if (state->kind != Kind::Tuple || (state->items.size() != 5 && state->items.size() != 4))
          fail("ndarray state is not a tuple of 4 or 5 items");
        const auto& s = state->items;
        size_t o = s.size() == 5 ? 1 : 0;
        if (s[o + 1]->kind != Kind::DType) fail("ndarray state has no dtype");
        arr.shape = shape_of(s[o]);
        arr.dtype = s[o + 1]->dtype;
        int64_t fortran = 0;
        if (!as_int(s[o + 2], fortran)) fail("ndarray state has a bad is_fortran flag");
        arr.fortran = fortran != 0;
        const Value* raw = s[o + 3];
        if (raw->kind == Kind::Bytes || raw->kind == Kind::Str) {
          // A Str here is a Python 2 str read as unicode: not valid data for numbers.
          if (raw->kind == Kind::Str && arr.dtype.supported()) fail("ndarray data is text, not bytes");
          arr.raw = &raw->s;
          check_data_size(arr, raw->s.size());
        } else if (raw->kind == Kind::List) {
          arr.object_data = true;
        } else {
          fail("ndarray data is a " + std::string(kind_name(raw->kind)));
        }
        arr.built = true;
        return;
      }
      case Kind::DType: {
        if (state->kind != Kind::Tuple || state->items.size() < 2) fail("dtype state is not a tuple");
        const auto& s = state->items;
        if (!s[1]->is_string() || s[1]->s.size() != 1) fail("dtype state has a bad byte order");
        char e = s[1]->s[0];
        if (e != '<' && e != '>' && e != '|' && e != '=') fail("dtype state has a bad byte order");
        target->dtype.byteorder = e == '=' ? (kLittleHost ? '<' : '>') : e;
        if (s.size() >= 4 && s[3]->kind != Kind::None) target->dtype.structured = true;
        if (s.size() >= 6 && s[5]->kind == Kind::Int && s[5]->i > 0 && s[5]->i < (int64_t(1) << 30) &&
            target->dtype.kind != 'b' && target->dtype.kind != 'i' && target->dtype.kind != 'u' &&
            target->dtype.kind != 'f')
          target->dtype.itemsize = int(s[5]->i);
        return;
      }
      case Kind::Object: {
        auto merge = [&](const Value* d) {
          if (d->kind == Kind::None) return;
          if (d->kind != Kind::Dict) fail("object state is a " + std::string(kind_name(d->kind)) + ", not a dict");
          charge(d->entries.size() * 16);
          target->entries.insert(target->entries.end(), d->entries.begin(), d->entries.end());
        };
        if (state->kind == Kind::Tuple && state->items.size() == 2) {
          merge(state->items[0]);
          merge(state->items[1]);
        } else {
          merge(state);
        }
        return;
      }
      default:
        fail("BUILD on a " + std::string(kind_name(target->kind)) + " is not supported");
    }
  }

  // ------------------------------------------------------------ the opcode loop
  // Returns true at STOP.
  bool dispatch() {
    switch (op_) {
      case 0x80: {  // PROTO
        uint64_t p = le(1);
        if (p > 5) fail("unsupported pickle protocol " + std::to_string(p));
        doc_.protocol_ = int(p);
        return false;
      }
      case 0x95: {  // FRAME
        uint64_t n = le(8);
        if (n > remaining()) fail("a frame of " + std::to_string(n) + " bytes runs past the end of the file");
        return false;
      }
      case '.': {  // STOP
        doc_.root_ = pop();
        return true;
      }
      case '(': {
        if (marks_.size() >= opt_.max_marks) fail("nesting deeper than " + std::to_string(opt_.max_marks) + " levels");
        marks_.push_back(stack_.size());
        return false;
      }
      case '0':  // POP
        if (stack_.size() > floor()) stack_.pop_back();
        else pop_mark();
        return false;
      case '1': pop_mark(); return false;
      case '2': push(top()); return false;
      // ---- ints, floats
      case 'I': {
        std::string_view t = line();
        if (t == "00" || t == "01") {
          Value* v = make(Kind::Bool);
          v->b = t == "01";
          push(v);
        } else {
          push(int_from_text(t));
        }
        return false;
      }
      case 'L': push(int_from_text(line())); return false;
      case 'J': push(make_int(int32_t(uint32_t(le(4))))); return false;
      case 'K': push(make_int(int64_t(le(1)))); return false;
      case 'M': push(make_int(int64_t(le(2)))); return false;
      case 0x8a: {
        size_t n = size_t(le(1));
        push(int_from_bytes(take(n)));
        return false;
      }
      case 0x8b: {
        int32_t n = int32_t(uint32_t(le(4)));
        if (n < 0) fail("LONG4 with a negative length");
        push(int_from_bytes(take(size_t(n))));
        return false;
      }
      case 'F': {
        std::string_view t = line();
        double v = 0;
        auto r = std::from_chars(t.data(), t.data() + t.size(), v);
        if (r.ec != std::errc() || r.ptr != t.data() + t.size()) fail("malformed float");
        Value* x = make(Kind::Float);
        x->f = v;
        push(x);
        return false;
      }
      case 'G': {
        uint64_t bits = 0;
        std::string_view b = take(8);
        for (int k = 0; k < 8; ++k) bits = (bits << 8) | uint8_t(b[size_t(k)]);
        Value* x = make(Kind::Float);
        std::memcpy(&x->f, &bits, 8);
        push(x);
        return false;
      }
      case 'N': push(make(Kind::None)); return false;
      case 0x88:
      case 0x89: {
        Value* v = make(Kind::Bool);
        v->b = op_ == 0x88;
        push(v);
        return false;
      }
      // ---- strings
      case 'S': push(quoted_string(line())); return false;
      case 'T': {
        int32_t n = int32_t(uint32_t(le(4)));
        if (n < 0) fail("BINSTRING with a negative length");
        push(make_string(Kind::Bytes, take(size_t(n))));
        return false;
      }
      case 'U': push(make_string(Kind::Bytes, take(size_t(le(1))))); return false;
      case 'V': push(raw_unicode(line())); return false;
      case 'X': push(make_string(Kind::Str, take(size_t(le(4))))); return false;
      case 0x8c: push(make_string(Kind::Str, take(size_t(le(1))))); return false;
      case 0x8d: push(make_string(Kind::Str, take(size_t(le(8))))); return false;
      case 'B': push(make_string(Kind::Bytes, take(size_t(le(4))))); return false;
      case 'C': push(make_string(Kind::Bytes, take(size_t(le(1))))); return false;
      case 0x8e:
      case 0x96: push(make_string(Kind::Bytes, take(size_t(le(8))))); return false;
      case 0x97: fail("out-of-band buffers (NEXT_BUFFER) are not supported");
      case 0x98: top(); return false;  // READONLY_BUFFER: in-band data is already immutable here
      // ---- containers
      case ')': push(make(Kind::Tuple)); return false;
      case 't': {
        std::vector<Value*> items = pop_mark();
        Value* v = make(Kind::Tuple);
        add_items(v, items);
        push(v);
        return false;
      }
      case 0x85:
      case 0x86:
      case 0x87: {
        size_t n = size_t(op_ - 0x84);
        if (stack_.size() < floor() + n) fail("stack underflow");
        std::vector<Value*> items(stack_.end() - std::ptrdiff_t(n), stack_.end());
        stack_.resize(stack_.size() - n);
        Value* v = make(Kind::Tuple);
        add_items(v, items);
        push(v);
        return false;
      }
      case ']': push(make(Kind::List)); return false;
      case 'l': {
        std::vector<Value*> items = pop_mark();
        Value* v = make(Kind::List);
        add_items(v, items);
        push(v);
        return false;
      }
      case 'a': {
        Value* item = pop();
        Value* list = top();
        if (list->kind != Kind::List) fail("APPEND to a " + std::string(kind_name(list->kind)));
        add_items(list, {item});
        return false;
      }
      case 'e': {
        std::vector<Value*> items = pop_mark();
        Value* list = top();
        if (list->kind != Kind::List) fail("APPENDS to a " + std::string(kind_name(list->kind)));
        add_items(list, items);
        return false;
      }
      case '}': push(make(Kind::Dict)); return false;
      case 'd': {
        std::vector<Value*> kv = pop_mark();
        Value* v = make(Kind::Dict);
        set_items(v, kv);
        push(v);
        return false;
      }
      case 's': {
        Value* val = pop();
        Value* key = pop();
        Value* dict = top();
        if (dict->kind != Kind::Dict) fail("SETITEM on a " + std::string(kind_name(dict->kind)));
        set_items(dict, {key, val});
        return false;
      }
      case 'u': {
        std::vector<Value*> kv = pop_mark();
        Value* dict = top();
        if (dict->kind != Kind::Dict) fail("SETITEMS on a " + std::string(kind_name(dict->kind)));
        set_items(dict, kv);
        return false;
      }
      case 0x8f: push(make(Kind::Set)); return false;
      case 0x90: {
        std::vector<Value*> items = pop_mark();
        Value* set = top();
        if (set->kind != Kind::Set) fail("ADDITEMS on a " + std::string(kind_name(set->kind)));
        add_items(set, items);
        return false;
      }
      case 0x91: {
        std::vector<Value*> items = pop_mark();
        Value* v = make(Kind::Set);
        add_items(v, items);
        push(v);
        return false;
      }
      // ---- memo
      case 'p': {
        std::string_view t = line();
        uint64_t idx = 0;
        auto r = std::from_chars(t.data(), t.data() + t.size(), idx);
        if (r.ec != std::errc() || r.ptr != t.data() + t.size()) fail("malformed PUT index");
        memo_put(idx);
        return false;
      }
      case 'q': memo_put(le(1)); return false;
      case 'r': memo_put(le(4)); return false;
      case 0x94: memo_put(memo_.size()); return false;
      case 'g': {
        std::string_view t = line();
        uint64_t idx = 0;
        auto r = std::from_chars(t.data(), t.data() + t.size(), idx);
        if (r.ec != std::errc() || r.ptr != t.data() + t.size()) fail("malformed GET index");
        memo_get(idx);
        return false;
      }
      case 'h': memo_get(le(1)); return false;
      case 'j': memo_get(le(4)); return false;
      // ---- globals, objects
      case 'c': {
        std::string_view module = line();
        std::string_view name = line();
        push(resolve_global(module, name));
        return false;
      }
      case 0x93: {
        Value* name = pop();
        Value* module = pop();
        if (!name->is_string() || !module->is_string()) fail("STACK_GLOBAL needs two strings");
        push(resolve_global(module->s, name->s));
        return false;
      }
      case 'R': {
        Value* args = pop();
        Value* fn = pop();
        push(call(fn, args));
        return false;
      }
      case 'b': {
        Value* state = pop();
        build(top(), state);
        return false;
      }
      case 0x81: {
        Value* args = pop();
        Value* cls = pop();
        push(new_object(cls, args));
        return false;
      }
      case 0x92: {
        Value* kwargs = pop();
        Value* args = pop();
        Value* cls = pop();
        if (kwargs->kind != Kind::Dict) fail("NEWOBJ_EX keyword arguments are not a dict");
        push(new_object(cls, args));
        return false;
      }
      case 'o': {
        std::vector<Value*> items = pop_mark();
        if (items.empty()) fail("OBJ without a class");
        Value* args = make(Kind::Tuple);
        add_items(args, std::vector<Value*>(items.begin() + 1, items.end()));
        push(call(items[0], args));
        return false;
      }
      case 'i': {
        std::string_view module = line();
        std::string_view name = line();
        Value* cls = resolve_global(module, name);
        std::vector<Value*> items = pop_mark();
        Value* args = make(Kind::Tuple);
        add_items(args, items);
        push(call(cls, args));
        return false;
      }
      case 'P': fail("persistent ids are not supported");
      case 'Q': {
        Value* pid = pop();
        push(persistent_storage(pid));
        return false;
      }
      case 0x82:
      case 0x83:
      case 0x84: fail("extension registry codes are not supported");
      default: fail("unknown opcode");
    }
  }

  std::span<const uint8_t> d_;
  const ParseOptions& opt_;
  Document& doc_;
  size_t pos_ = 0, op_pos_ = 0;
  uint8_t op_ = 0;
  size_t budget_ = 0;
  std::vector<Value*> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, Value*> memo_;
  bool storage_mode_ = false;       // inside torch.storage._load_from_bytes: BINPERSID names a storage
  std::vector<Value*> storages_;    // the storages of that stream
};

namespace {
// Files people pass for a pickle that are something else, named by their first bytes, with the
// conversion that makes them one.
void refuse_other_formats(std::span<const uint8_t> d, const std::string& source) {
  auto starts = [&](std::string_view magic) {
    return d.size() >= magic.size() && std::equal(magic.begin(), magic.end(), d.begin(),
                                                  [](char a, uint8_t b) { return uint8_t(a) == b; });
  };
  const std::string head = "pickle '" + source + "': ";
  if (d.empty()) throw IOError(head + "the file is empty.");
  if (starts("PK\x03\x04") || starts("PK\x05\x06"))
    throw IOError(head + "this is a zip archive (a PyTorch torch.save file, or an .npz), not a pickle. In Python, "
                  "convert it with pickle.dump({k: v.numpy() for k, v in torch.load(f).items()}, open(out, 'wb')), "
                  "or numpy.load for an .npz.");
  if (starts("\x93NUMPY"))
    throw IOError(head + "this is a NumPy .npy array, not a pickle; pickle.dump(numpy.load(f), ...) makes one.");
  if (starts("\x1f\x8b"))
    throw IOError(head + "this is gzip-compressed; decompress it first (gunzip, or gzip.open in Python).");
  if (starts("\x80\x02\x8a\x0a\x6c\xfc\x9c\x46\xf9\x20\x6a\xa8"))
    throw IOError(head + "this is a PyTorch file in the legacy (pre-1.6) format; load it with torch.load and save "
                  "the tensors as numpy arrays with pickle.dump.");
}
}  // namespace

Document parse(std::span<const uint8_t> data, const std::string& source, const ParseOptions& options) {
  refuse_other_formats(data, source);
  Document doc;
  Parser p(data, source, options, doc);
  p.run();
  return doc;
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  const std::string bytes = read_file(path);
  return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

Document parse_file(const std::string& path, const ParseOptions& options) {
  std::vector<uint8_t> data = read_bytes(path);
  return parse(data, path, options);
}

// ---------------------------------------------------------------- Writer

Writer::Writer(int protocol) : protocol_(protocol) {
  if (protocol < 2 || protocol > 3) throw InvalidInputError("pickle Writer supports protocol 2 or 3, not " + std::to_string(protocol));
  op('\x80');
  op(char(protocol));
}

void Writer::raw_u32(uint32_t v) {
  for (int k = 0; k < 4; ++k) out_.push_back(char((v >> (8 * k)) & 0xFF));
}

void Writer::integer(int64_t v) {
  if (v >= 0 && v < 256) {
    op('K');
    out_.push_back(char(v));
  } else if (v >= 0 && v < 65536) {
    op('M');
    out_.push_back(char(v & 0xFF));
    out_.push_back(char(v >> 8));
  } else if (v >= std::numeric_limits<int32_t>::min() && v <= std::numeric_limits<int32_t>::max()) {
    op('J');
    raw_u32(uint32_t(int32_t(v)));
  } else {
    std::string b;
    uint64_t u = uint64_t(v);
    for (int k = 0; k < 8; ++k) b.push_back(char((u >> (8 * k)) & 0xFF));
    bool neg = v < 0;
    while (b.size() > 1 && uint8_t(b.back()) == (neg ? 0xFF : 0x00) &&
           ((uint8_t(b[b.size() - 2]) & 0x80) != 0) == neg)
      b.pop_back();
    op('\x8a');
    out_.push_back(char(b.size()));
    out_ += b;
  }
}

void Writer::real(double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, 8);
  op('G');
  for (int k = 7; k >= 0; --k) out_.push_back(char((bits >> (8 * k)) & 0xFF));
}

void Writer::py2_str(std::string_view s) {
  if (s.size() < 256) {
    op('U');
    out_.push_back(char(s.size()));
  } else {
    if (s.size() > size_t(std::numeric_limits<int32_t>::max())) throw InvalidInputError("pickle string over 2 GiB");
    op('T');
    raw_u32(uint32_t(s.size()));
  }
  out_ += s;
}

void Writer::unicode(std::string_view s) {
  if (s.size() > std::numeric_limits<uint32_t>::max()) throw InvalidInputError("pickle string over 4 GiB");
  op('X');
  raw_u32(uint32_t(s.size()));
  out_ += s;
}

void Writer::bytes(std::string_view b) {
  if (protocol_ < 3) throw InvalidInputError("pickle bytes need protocol 3");
  if (b.size() < 256) {
    op('C');
    out_.push_back(char(b.size()));
  } else {
    if (b.size() > std::numeric_limits<uint32_t>::max()) throw InvalidInputError("pickle bytes over 4 GiB");
    op('B');
    raw_u32(uint32_t(b.size()));
  }
  out_ += b;
}

void Writer::global(std::string_view module, std::string_view name) {
  std::string key = std::string(module) + "\n" + std::string(name) + "\n";
  for (const auto& [k, idx] : global_memo_)
    if (k == key) return get(idx);
  op('c');
  out_ += key;
  global_memo_.emplace_back(key, put());
}

void Writer::tuple(int n) {
  if (n < 1 || n > 3) throw InvalidInputError("Writer::tuple takes 1 to 3 items");
  op(char(0x84 + n));
}

uint32_t Writer::put() {
  uint32_t idx = next_memo_++;
  if (idx < 256) {
    op('q');
    out_.push_back(char(idx));
  } else {
    op('r');
    raw_u32(idx);
  }
  return idx;
}

void Writer::get(uint32_t idx) {
  if (idx < 256) {
    op('h');
    out_.push_back(char(idx));
  } else {
    op('j');
    raw_u32(idx);
  }
}

void Writer::dtype(std::string_view dt) {
  if (dt.size() < 3) throw InvalidInputError("bad dtype '" + std::string(dt) + "'");
  for (const auto& [k, idx] : dtype_memo_)
    if (k == dt) return get(idx);
  global("numpy", "dtype");
  std::string code(dt.substr(1));
  if (protocol_ >= 3) unicode(code);
  else py2_str(code);
  integer(0);
  integer(1);
  tuple(3);
  put();
  reduce();
  uint32_t idx = put();
  mark();
  integer(3);
  std::string endian(1, dt[0]);
  if (protocol_ >= 3) unicode(endian);
  else py2_str(endian);
  none();
  none();
  none();
  integer(-1);
  integer(-1);
  integer(0);
  tuple_from_mark();
  put();
  build();
  dtype_memo_.emplace_back(std::string(dt), idx);
}

void Writer::ndarray(const std::vector<int64_t>& shape, std::string_view dt, std::string_view raw, bool fortran) {
  global("numpy.core.multiarray", "_reconstruct");
  global("numpy", "ndarray");
  integer(0);
  tuple(1);
  put();
  if (protocol_ >= 3) bytes("b");
  else py2_str("b");
  put();
  tuple(3);
  put();
  reduce();
  put();
  mark();
  integer(1);
  if (shape.empty()) {
    empty_tuple();
  } else if (shape.size() <= 3) {
    for (int64_t d : shape) integer(d);
    tuple(int(shape.size()));
  } else {
    mark();
    for (int64_t d : shape) integer(d);
    tuple_from_mark();
  }
  put();
  dtype(dt);
  boolean(fortran);
  if (protocol_ >= 3) bytes(raw);
  else py2_str(raw);
  put();
  tuple_from_mark();
  put();
  build();
}

std::string Writer::finish() {
  op('.');
  return std::move(out_);
}

}  // namespace oakink::hand::pickle
