#include "oakink/gen/state_dict.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <unordered_map>

#include "oakink/core/errors.hpp"
#include "oakink/core/zip.hpp"

namespace oakink::gen {
namespace {

// A Python value as far as state dicts need them. Values are shared (the memo and the stack
// may hold the same dict), as in Python.
struct Value;
using Ref = std::shared_ptr<Value>;
enum class Kind { None, Bool, Int, Float, Str, Bytes, Tuple, List, Dict, Global, Storage, Tensor, Mark };
struct Value {
  Kind kind = Kind::None;
  std::int64_t i = 0;
  double f = 0;
  std::string s;                            // Str, Bytes, Global ("module.name"), Storage key
  std::string dtype;                        // Storage
  std::vector<Ref> items;                   // Tuple, List
  std::vector<std::pair<Ref, Ref>> entries; // Dict (insertion order)
  std::shared_ptr<StateTensor> tensor;      // Tensor
};

Ref make(Kind k) {
  auto v = std::make_shared<Value>();
  v->kind = k;
  return v;
}

// Storage classes of torch.save and the element types they hold.
struct StorageType {
  const char* name;
  const char* dtype;
  int itemsize;
};
constexpr StorageType kStorages[] = {
    {"FloatStorage", "float32", 4}, {"DoubleStorage", "float64", 8}, {"HalfStorage", "float16", 2},
    {"BFloat16Storage", "bfloat16", 2}, {"LongStorage", "int64", 8}, {"IntStorage", "int32", 4},
    {"ShortStorage", "int16", 2}, {"CharStorage", "int8", 1}, {"ByteStorage", "uint8", 1},
    {"BoolStorage", "bool", 1}};

const StorageType* storage_type(const std::string& global) {
  for (const StorageType& t : kStorages)
    if (global == std::string("torch.") + t.name) return &t;
  return nullptr;
}

double half_to_double(std::uint16_t h) {
  const int e = (h >> 10) & 0x1f, m = h & 0x3ff;
  const double sign = (h & 0x8000) ? -1.0 : 1.0;
  if (e == 0) return sign * std::ldexp(double(m), -24);
  if (e == 31) return m ? std::numeric_limits<double>::quiet_NaN() : sign * std::numeric_limits<double>::infinity();
  return sign * std::ldexp(double(m | 0x400), e - 25);
}

class Unpickler {
 public:
  Unpickler(const std::vector<std::uint8_t>& pickle, const ZipArchive& zip, std::string prefix, const std::string& source)
      : p_(pickle), zip_(zip), prefix_(std::move(prefix)), source_(source) {}

  Ref run() {
    while (true) {
      const std::uint8_t op = byte();
      switch (op) {
        case 0x80: byte(); break;                       // PROTO
        case 0x95: bytes(8); break;                     // FRAME (a hint only)
        case '.': {                                     // STOP
          Ref top = pop();
          if (!stack_.empty()) fail("values left on the stack at STOP");
          return top;
        }
        case '(': push(make(Kind::Mark)); break;        // MARK
        case 'N': push(make(Kind::None)); break;
        case 0x88: case 0x89: {                         // NEWTRUE, NEWFALSE
          Ref v = make(Kind::Bool);
          v->i = op == 0x88;
          push(v);
          break;
        }
        case 'J': push_int(std::int32_t(le(4))); break;  // BININT
        case 'K': push_int(std::int64_t(le(1))); break;  // BININT1
        case 'M': push_int(std::int64_t(le(2))); break;  // BININT2
        case 0x8a: {                                    // LONG1
          const int n = int(le(1));
          if (n > 8) fail("integer wider than 64 bits");
          std::uint64_t u = n ? le(n) : 0;
          if (n && n < 8 && (u >> (8 * n - 1))) u |= ~std::uint64_t(0) << (8 * n);  // sign-extend
          push_int(std::int64_t(u));
          break;
        }
        case 'G': {                                     // BINFLOAT (big-endian)
          std::uint64_t u = 0;
          for (int k = 0; k < 8; ++k) u = u << 8 | byte();
          Ref v = make(Kind::Float);
          std::memcpy(&v->f, &u, 8);
          push(v);
          break;
        }
        case 'X': push_str(Kind::Str, le(4)); break;    // BINUNICODE
        case 0x8c: push_str(Kind::Str, le(1)); break;   // SHORT_BINUNICODE
        case 0x8d: push_str(Kind::Str, le(8)); break;   // BINUNICODE8
        case 'C': push_str(Kind::Bytes, le(1)); break;  // SHORT_BINBYTES
        case 'B': push_str(Kind::Bytes, le(4)); break;  // BINBYTES
        case ')': push(make(Kind::Tuple)); break;       // EMPTY_TUPLE
        case ']': push(make(Kind::List)); break;        // EMPTY_LIST
        case '}': push(make(Kind::Dict)); break;        // EMPTY_DICT
        case 't': {                                     // TUPLE
          Ref t = make(Kind::Tuple);
          t->items = pop_to_mark();
          push(t);
          break;
        }
        case 0x85: case 0x86: case 0x87: {              // TUPLE1..3
          Ref t = make(Kind::Tuple);
          t->items.resize(std::size_t(op - 0x84));
          for (auto it = t->items.rbegin(); it != t->items.rend(); ++it) *it = pop();
          push(t);
          break;
        }
        case 'a': {                                     // APPEND
          Ref v = pop();
          top(Kind::List, "APPEND")->items.push_back(v);
          break;
        }
        case 'e': {                                     // APPENDS
          std::vector<Ref> vs = pop_to_mark();
          Ref l = top(Kind::List, "APPENDS");
          l->items.insert(l->items.end(), vs.begin(), vs.end());
          break;
        }
        case 's': {                                     // SETITEM
          Ref v = pop(), k = pop();
          top(Kind::Dict, "SETITEM")->entries.emplace_back(k, v);
          break;
        }
        case 'u': {                                     // SETITEMS
          std::vector<Ref> kv = pop_to_mark();
          if (kv.size() % 2) fail("SETITEMS with an odd number of values");
          Ref d = top(Kind::Dict, "SETITEMS");
          for (std::size_t k = 0; k < kv.size(); k += 2) d->entries.emplace_back(kv[k], kv[k + 1]);
          break;
        }
        case 'q': memo_[std::uint32_t(le(1))] = peek(); break;  // BINPUT
        case 'r': memo_[std::uint32_t(le(4))] = peek(); break;  // LONG_BINPUT
        case 0x94: memo_[std::uint32_t(memo_.size())] = peek(); break;  // MEMOIZE
        case 'h': push(memo(le(1))); break;             // BINGET
        case 'j': push(memo(le(4))); break;             // LONG_BINGET
        case 'c': {                                     // GLOBAL "module\nname\n"
          const std::string module = line(), name = line();
          push(global(module + "." + name));
          break;
        }
        case 0x93: {                                    // STACK_GLOBAL
          Ref name = pop(), module = pop();
          if (name->kind != Kind::Str || module->kind != Kind::Str) fail("STACK_GLOBAL of non-strings");
          push(global(module->s + "." + name->s));
          break;
        }
        case 'Q': push(persistent(pop())); break;       // BINPERSID
        case 'R': {                                     // REDUCE
          Ref args = pop(), callable = pop();
          push(reduce(callable, args));
          break;
        }
        case 'b': {                                     // BUILD
          pop();  // the state: OrderedDict's _metadata (module versions), not needed
          if (peek()->kind != Kind::Dict) fail("BUILD on something other than a dict");
          break;
        }
        default: {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02x", op);
          fail(std::string("pickle opcode ") + hex + " is not used by torch.save state dicts");
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw IOError(source_ + ": " + prefix_ + "/data.pkl, byte " + std::to_string(pos_) + ": " + what);
  }
  std::uint8_t byte() {
    if (pos_ >= p_.size()) fail("truncated pickle");
    return p_[pos_++];
  }
  std::string bytes(std::uint64_t n) {
    if (n > p_.size() - pos_) fail("truncated pickle");
    std::string s(reinterpret_cast<const char*>(p_.data() + pos_), std::size_t(n));
    pos_ += std::size_t(n);
    return s;
  }
  std::uint64_t le(int n) {
    std::uint64_t v = 0;
    for (int k = 0; k < n; ++k) v |= std::uint64_t(byte()) << (8 * k);
    return v;
  }
  std::string line() {
    std::string s;
    for (char ch; (ch = char(byte())) != '\n';) s += ch;
    return s;
  }
  void push(Ref v) {
    if (stack_.size() > (std::size_t(1) << 20)) fail("pickle stack too deep");
    stack_.push_back(std::move(v));
  }
  void push_int(std::int64_t i) {
    Ref v = make(Kind::Int);
    v->i = i;
    push(v);
  }
  void push_str(Kind k, std::uint64_t n) {
    Ref v = make(k);
    v->s = bytes(n);
    push(v);
  }
  Ref pop() {
    if (stack_.empty() || stack_.back()->kind == Kind::Mark) fail("pickle stack underflow");
    Ref v = stack_.back();
    stack_.pop_back();
    return v;
  }
  const Ref& peek() const {
    if (stack_.empty()) fail("pickle stack underflow");
    return stack_.back();
  }
  Ref top(Kind k, const char* op) const {
    if (peek()->kind != k) fail(std::string(op) + " on the wrong kind of value");
    return peek();
  }
  std::vector<Ref> pop_to_mark() {
    std::size_t m = stack_.size();
    while (m > 0 && stack_[m - 1]->kind != Kind::Mark) --m;
    if (m == 0) fail("no MARK on the pickle stack");
    std::vector<Ref> items(stack_.begin() + std::ptrdiff_t(m), stack_.end());
    stack_.resize(m - 1);
    return items;
  }
  Ref memo(std::uint64_t i) const {
    const auto it = memo_.find(std::uint32_t(i));
    if (it == memo_.end()) fail("memo entry " + std::to_string(i) + " missing");
    return it->second;
  }
  Ref global(const std::string& name) const {
    if (name != "collections.OrderedDict" && name != "torch._utils._rebuild_tensor_v2" &&
        name != "torch._utils._rebuild_parameter" && !storage_type(name))
      throw SecurityError(source_ + ": the pickle references '" + name +
                          "', which a state dict of tensors never needs; refused (nothing was executed)");
    Ref g = make(Kind::Global);
    g->s = name;
    return g;
  }
  std::int64_t integer(const Ref& v, const char* what) const {
    if (v->kind != Kind::Int) fail(std::string(what) + " is not an integer");
    return v->i;
  }
  // ('storage', torch.FloatStorage, key, location, numel)
  Ref persistent(const Ref& pid) const {
    if (pid->kind != Kind::Tuple || pid->items.size() < 5 || pid->items[0]->kind != Kind::Str ||
        pid->items[0]->s != "storage" || pid->items[1]->kind != Kind::Global || pid->items[2]->kind != Kind::Str)
      fail("a persistent id that is not a tensor storage");
    const StorageType* t = storage_type(pid->items[1]->s);
    if (!t) fail("storage of unknown type " + pid->items[1]->s);
    Ref s = make(Kind::Storage);
    s->s = pid->items[2]->s;
    s->dtype = t->name;
    s->i = integer(pid->items[4], "the storage size");
    return s;
  }
  Ref reduce(const Ref& callable, const Ref& args) {
    if (callable->kind != Kind::Global || args->kind != Kind::Tuple) fail("REDUCE of something that is not a global");
    if (callable->s == "collections.OrderedDict") {
      if (!args->items.empty()) fail("OrderedDict built from arguments");
      return make(Kind::Dict);
    }
    if (callable->s == "torch._utils._rebuild_parameter") {
      if (args->items.empty() || args->items[0]->kind != Kind::Tensor) fail("_rebuild_parameter of a non-tensor");
      return args->items[0];
    }
    if (callable->s == "torch._utils._rebuild_tensor_v2") return rebuild_tensor(*args);
    fail("REDUCE of " + callable->s);
  }
  // _rebuild_tensor_v2(storage, storage_offset, size, stride, requires_grad, backward_hooks[, metadata])
  Ref rebuild_tensor(const Value& args) {
    if (args.items.size() < 4 || args.items[0]->kind != Kind::Storage || args.items[2]->kind != Kind::Tuple ||
        args.items[3]->kind != Kind::Tuple || args.items[2]->items.size() != args.items[3]->items.size())
      fail("malformed _rebuild_tensor_v2 arguments");
    const Value& storage = *args.items[0];
    const StorageType* t = storage_type("torch." + storage.dtype);
    const std::vector<std::uint8_t>& raw = storage_bytes(storage, *t);
    auto tensor = std::make_shared<StateTensor>();
    tensor->dtype = t->dtype;
    const std::int64_t offset = integer(args.items[1], "the storage offset");
    std::vector<std::int64_t> stride;
    std::int64_t count = 1, last = offset;
    for (std::size_t d = 0; d < args.items[2]->items.size(); ++d) {
      const std::int64_t n = integer(args.items[2]->items[d], "a tensor size");
      const std::int64_t s = integer(args.items[3]->items[d], "a tensor stride");
      if (n < 0 || s < 0 || (n > 0 && count > (std::int64_t(1) << 40) / n)) fail("bad tensor size or stride");
      tensor->shape.push_back(n);
      stride.push_back(s);
      count *= n;
      if (n > 0) last += (n - 1) * s;
    }
    if (offset < 0 || (count > 0 && last >= storage.i)) fail("tensor view outside its storage '" + storage.s + "'");
    tensor->values.resize(std::size_t(count));
    std::vector<std::int64_t> index(tensor->shape.size(), 0);
    for (std::int64_t k = 0; k < count; ++k) {
      std::int64_t e = offset;
      for (std::size_t d = 0; d < index.size(); ++d) e += index[d] * stride[d];
      tensor->values[std::size_t(k)] = element(raw.data() + e * t->itemsize, *t);
      for (std::size_t d = index.size(); d-- > 0;) {
        if (++index[d] < tensor->shape[d]) break;
        index[d] = 0;
      }
    }
    Ref v = make(Kind::Tensor);
    v->tensor = tensor;
    return v;
  }
  const std::vector<std::uint8_t>& storage_bytes(const Value& storage, const StorageType& t) {
    auto it = storages_.find(storage.s);
    if (it != storages_.end()) return it->second;
    const std::string name = prefix_ + "/data/" + storage.s;
    const ZipEntry* e = zip_.find(name);
    if (!e) fail("storage member '" + name + "' missing from the archive");
    std::vector<std::uint8_t> raw = zip_.read(*e);
    if (storage.i < 0 || raw.size() != std::uint64_t(storage.i) * std::uint64_t(t.itemsize))
      fail("storage '" + storage.s + "' has " + std::to_string(raw.size()) + " bytes, expected " +
           std::to_string(storage.i) + " elements of " + std::to_string(t.itemsize));
    return storages_.emplace(storage.s, std::move(raw)).first->second;
  }
  static double element(const std::uint8_t* p, const StorageType& t) {
    const std::string_view d = t.dtype;
    if (d == "float32") { float v; std::memcpy(&v, p, 4); return v; }
    if (d == "float64") { double v; std::memcpy(&v, p, 8); return v; }
    if (d == "float16") return half_to_double(std::uint16_t(p[0] | p[1] << 8));
    if (d == "bfloat16") { const std::uint32_t u = std::uint32_t(p[0] | p[1] << 8) << 16; float v; std::memcpy(&v, &u, 4); return v; }
    if (d == "int64") { std::int64_t v; std::memcpy(&v, p, 8); return double(v); }
    if (d == "int32") { std::int32_t v; std::memcpy(&v, p, 4); return v; }
    if (d == "int16") { std::int16_t v; std::memcpy(&v, p, 2); return v; }
    if (d == "int8") return double(std::int8_t(p[0]));
    return double(p[0]);  // uint8, bool
  }

  const std::vector<std::uint8_t>& p_;
  const ZipArchive& zip_;
  std::string prefix_;
  const std::string& source_;
  std::size_t pos_ = 0;
  std::vector<Ref> stack_;
  std::unordered_map<std::uint32_t, Ref> memo_;
  std::unordered_map<std::string, std::vector<std::uint8_t>> storages_;
};

// The pickle of write_state_dict (protocol 2, the opcodes the reader above knows).
class Pickler {
 public:
  void op(char c) { out_.push_back(c); }
  void str(const std::string& s) {
    op('X');
    le(s.size(), 4);
    out_ += s;
  }
  void integer(std::int64_t v) {
    if (v >= std::numeric_limits<std::int32_t>::min() && v <= std::numeric_limits<std::int32_t>::max()) {
      op('J');
      le(std::uint64_t(std::int32_t(v)) & 0xFFFFFFFFu, 4);
    } else {
      op(char(0x8a));
      out_.push_back(char(8));
      le(std::uint64_t(v), 8);
    }
  }
  void global(const std::string& module, const std::string& name) {
    op('c');
    out_ += module + "\n" + name + "\n";
  }
  void ordered_dict() {
    global("collections", "OrderedDict");
    op(')');
    op('R');
  }
  std::string take() { return std::move(out_); }

 private:
  void le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out_.push_back(char(v >> (8 * i)));
  }
  std::string out_;
};

template <typename T>
void append_le(std::vector<std::uint8_t>& b, T v) {
  std::uint8_t raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  b.insert(b.end(), raw, raw + sizeof(T));  // little-endian hosts only (x86-64, aarch64)
}

}  // namespace

std::int64_t StateTensor::numel() const {
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string StateTensor::shape_str() const {
  std::ostringstream s;
  s << "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s << (i ? ", " : "") << shape[i];
  s << "]";
  return s.str();
}

void write_state_dict(const StateDict& dict, const std::string& path, const std::vector<std::string>& order) {
  std::vector<std::string> keys;
  for (const std::string& k : order)
    if (dict.count(k) && std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  for (const auto& [k, v] : dict)
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);

  const std::string prefix = "archive";
  ZipWriter zip;
  std::vector<std::vector<std::uint8_t>> blobs;  // written after data.pkl, as torch.save orders them
  Pickler p;
  p.op(char(0x80));
  p.op(char(2));
  p.ordered_dict();
  p.op('(');
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const StateTensor& t = dict.at(keys[i]);
    const std::string where = path + ": tensor '" + keys[i] + "'";
    if (std::int64_t(t.values.size()) != t.numel())
      throw IOError(where + " has " + std::to_string(t.values.size()) + " values for shape " + t.shape_str());
    std::vector<std::uint8_t> data;
    const char* storage = nullptr;
    if (t.dtype == "float32") {
      storage = "FloatStorage";
      for (double v : t.values) append_le(data, float(v));
    } else if (t.dtype == "float64") {
      storage = "DoubleStorage";
      for (double v : t.values) append_le(data, v);
    } else if (t.dtype == "int64") {
      storage = "LongStorage";
      for (double v : t.values) {
        if (!(std::abs(v) < 9.2e18) || v != std::floor(v)) throw IOError(where + ": value " + std::to_string(v) + " is not an int64");
        append_le(data, std::int64_t(v));
      }
    } else {
      throw IOError(where + ": dtype '" + t.dtype + "' is not written (float32, float64, int64 are)");
    }
    const std::string key = std::to_string(i);
    blobs.push_back(std::move(data));

    p.str(keys[i]);
    p.global("torch._utils", "_rebuild_tensor_v2");
    p.op('(');
    p.op('(');  // the persistent id: ('storage', type, key, location, numel)
    p.str("storage");
    p.global("torch", storage);
    p.str(key);
    p.str("cpu");
    p.integer(t.numel());
    p.op('t');
    p.op('Q');
    p.integer(0);  // storage offset
    p.op('(');
    for (std::int64_t d : t.shape) p.integer(d);
    p.op('t');
    p.op('(');  // C-order strides
    std::vector<std::int64_t> stride(t.shape.size(), 1);
    for (std::size_t d = t.shape.size(); d-- > 1;) stride[d - 1] = stride[d] * t.shape[d];
    for (std::int64_t s : stride) p.integer(s);
    p.op('t');
    p.op(char(0x89));  // requires_grad False
    p.ordered_dict();  // backward hooks
    p.op('t');
    p.op('R');
  }
  p.op('u');
  p.op('.');
  zip.add(prefix + "/data.pkl", p.take());
  for (std::size_t i = 0; i < blobs.size(); ++i) {
    zip.add(prefix + "/data/" + std::to_string(i), blobs[i].data(), blobs[i].size());
    std::vector<std::uint8_t>().swap(blobs[i]);
  }
  zip.add(prefix + "/version", "3\n");
  zip.add(prefix + "/byteorder", "little");
  zip.write(path);
}

StateDict read_state_dict(const std::string& path) {
  std::vector<std::uint8_t> bytes = read_file_bytes(path);
  if (!looks_like_zip(bytes)) {
    if (bytes.size() >= 2 && bytes[0] == 0x80)
      throw IOError(path + ": a legacy torch.save file (PyTorch < 1.6), which is not read; convert it in Python with "
                           "torch.save(torch.load(path), path)");
    throw IOError(path + ": not a torch.save file (neither a ZIP archive nor a pickle)");
  }
  const ZipArchive zip(std::move(bytes), path);
  std::string prefix;
  for (const ZipEntry& e : zip.entries()) {
    const std::size_t slash = e.name.find('/');
    if (slash != std::string::npos && e.name.substr(slash) == "/data.pkl") {
      prefix = e.name.substr(0, slash);
      break;
    }
  }
  if (prefix.empty()) throw IOError(path + ": no <name>/data.pkl member: not a torch.save archive");
  if (const ZipEntry* order = zip.find(prefix + "/byteorder")) {
    const std::vector<std::uint8_t> b = zip.read(*order);
    if (std::string(b.begin(), b.end()) != "little")
      throw IOError(path + ": tensors saved in byte order '" + std::string(b.begin(), b.end()) + "'; only little-endian is read");
  }
  const std::vector<std::uint8_t> pickle = zip.read(*zip.find(prefix + "/data.pkl"));
  Unpickler u(pickle, zip, prefix, path);
  const Ref root = u.run();
  if (root->kind != Kind::Dict) throw IOError(path + ": the saved object is not a dict of tensors (a whole model?); save model.state_dict()");
  StateDict out;
  for (const auto& [k, v] : root->entries) {
    if (k->kind != Kind::Str) throw IOError(path + ": a state dict key is not a string");
    if (v->kind != Kind::Tensor) throw IOError(path + ": entry '" + k->s + "' is not a tensor");
    if (!out.emplace(k->s, *v->tensor).second) throw IOError(path + ": duplicate key '" + k->s + "'");
  }
  return out;
}

}  // namespace oakink::gen
