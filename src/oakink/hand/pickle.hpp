#pragma once
// A safe, restricted Python pickle reader and a small pickle writer, in pure C++.
//
// Reads protocols 0-5 as written by Python 2 cPickle and Python 3 pickle for numpy data
// (MANO_RIGHT.pkl / MANO_LEFT.pkl, OakInk hand_param.pkl). Nothing in the file is ever
// executed: a GLOBAL must be one of a fixed list of data classes (numpy arrays, dtypes and
// scalars, set / frozenset, chumpy Ch / Select, scipy csc_matrix, plus the helpers that
// Python uses to spell bytes: _codecs.encode, copy_reg._reconstructor of an allowed class),
// anything else (os.system, builtins.eval, torch.load, ...) throws oakink::SecurityError
// naming it. The allowed callables are emulated, never looked up.
//
// PyTorch CPU tensors pickled with pickle.dump (as OakInk-Image's general_info files hold
// them) are read as arrays: torch._utils._rebuild_tensor_v2 of a storage that
// torch.storage._load_from_bytes spells as a legacy torch.save stream (magic number,
// protocol 1001, system info, the storage's persistent id, its key, then the raw elements),
// with collections.OrderedDict for the (empty) backward hooks. Float64 / float32 / float16 /
// int64 / int32 / int16 / int8 / uint8 / bool storages; the tensor's offset and strides are
// applied (the array is C order). A tensor with hooks, a non-CPU location, or a torch.save
// file (a ZIP, refused with its conversion) is not read.
//
// Errors: malformed input (truncated, unknown opcode, stack underflow, missing memo entry,
// a length field longer than the rest of the file, too deep nesting, an ndarray whose byte
// count does not match its shape) throws oakink::IOError naming the source and the byte
// offset. Memory use is bounded by a budget proportional to the input size, so a hostile
// file cannot make the reader allocate gigabytes.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace oakink::hand::pickle {

enum class Kind {
  None, Bool, Int, BigInt, Float,
  Bytes,   // Python 2 str / Python 3 bytes: raw bytes (latin-1 semantics)
  Str,     // Python 3 str / Python 2 unicode: UTF-8
  Tuple, List, Dict, Set,
  Array,   // numpy ndarray or numpy scalar (0-d array)
  DType,   // numpy dtype
  Object,  // an instance of an allowed class (chumpy Ch / Select, scipy csc_matrix)
  Global   // a reference to an allowed class or function
};

// The allowed globals (the only names a pickle may reference).
enum class GlobalId {
  Reconstruct,    // numpy.core.multiarray._reconstruct (numpy._core in numpy 2)
  NdArrayClass,   // numpy.ndarray
  DTypeClass,     // numpy.dtype
  Scalar,         // numpy.core.multiarray.scalar
  FromBuffer,     // numpy.core.numeric._frombuffer (protocol 5)
  SetClass,       // __builtin__.set / builtins.set
  FrozenSetClass, // frozenset
  BytesClass,     // __builtin__.bytes (Python 3 protocol 2 spells b'' as bytes())
  CodecsEncode,   // _codecs.encode (Python 3 protocol 0-2 spells bytes as encode(str, 'latin1'))
  Reconstructor,  // copy_reg._reconstructor / copyreg._reconstructor (allowed classes only)
  ObjectClass,    // __builtin__.object (the base argument of _reconstructor)
  ChClass,        // chumpy.ch.Ch
  SelectClass,    // chumpy.reordering.Select
  CscClass,       // scipy.sparse.csc.csc_matrix (also scipy.sparse._csc)
  RebuildTensor,  // torch._utils._rebuild_tensor_v2 (emulated: a view of a storage)
  LoadFromBytes,  // torch.storage._load_from_bytes (emulated: a legacy torch.save stream of one storage)
  OrderedDictClass,  // collections.OrderedDict (a tensor's empty backward hooks)
  TorchStorage    // torch.FloatStorage, DoubleStorage, ... (inside _load_from_bytes only)
};

// Element type of a numpy array.
struct DType {
  char kind = 'f';       // 'b' bool, 'i' signed int, 'u' unsigned int, 'f' float; others unsupported
  int itemsize = 8;      // bytes per element
  char byteorder = '<';  // '<' little, '>' big, '|' not applicable
  bool structured = false;  // has named fields (unsupported)
  std::string name;         // the spelling in the file, e.g. "f8", "U3"
  bool supported() const;   // a numeric kind this reader converts (b1, i1-i8, u1-u8, f2, f4, f8)
  std::string str() const;  // numpy spelling, e.g. "<f8", "|u1"
};

struct Value;

// A numpy ndarray; the element bytes are kept as stored (byte order, C or Fortran order)
// and converted on access.
struct NdArray {
  DType dtype;
  std::vector<int64_t> shape;
  bool fortran = false;    // column-major raw bytes
  bool built = false;      // false until the BUILD that gives it data
  bool object_data = false;  // dtype object array (data is a Python list; unsupported)
  const std::string* raw = nullptr;  // element bytes (owned by the Document), size == size()*itemsize

  int64_t size() const;    // number of elements (1 for a 0-d array)
  std::string shape_str() const;  // e.g. "778x3x135", "scalar" for 0-d
  // All elements as double in C (row-major) order; throws IOError for an unsupported dtype.
  std::vector<double> to_double() const;
  // All elements as int64 in C order; floats must hold whole numbers; uint64 values wrap.
  std::vector<int64_t> to_int64() const;
};

// One Python object. Values live in (and are owned by) a Document; links are pointers.
struct Value {
  Kind kind = Kind::None;
  bool b = false;         // Bool
  int64_t i = 0;          // Int
  double f = 0.0;         // Float
  // Bytes / Str payload; BigInt: decimal text or little-endian two's complement bytes;
  // Object / Global: "module.name" as written in the file.
  std::string s;
  std::vector<Value*> items;                       // Tuple, List, Set
  std::vector<std::pair<Value*, Value*>> entries;  // Dict items; Object attributes (BUILD state)
  NdArray array;                                   // Array
  DType dtype;                                     // DType
  GlobalId global = GlobalId::ObjectClass;         // Global; Object: its class

  bool is_string() const { return kind == Kind::Bytes || kind == Kind::Str; }
  // The value of a string key in a Dict (or an attribute of an Object); last one wins.
  const Value* get(std::string_view key) const;
  // Short description for messages and `hand info`, e.g. "ndarray <f8 778x3", "dict (13 keys)".
  std::string describe() const;
};

// The result of parsing: owns every Value.
class Document {
 public:
  const Value& root() const { return *root_; }
  int protocol() const { return protocol_; }          // from PROTO; 0 when absent (protocol 0/1)
  const std::vector<std::string>& globals() const { return globals_; }  // distinct names referenced
  size_t value_count() const { return values_.size(); }
  const std::string& source() const { return source_; }

 private:
  friend class Parser;
  std::vector<std::unique_ptr<Value>> values_;
  std::vector<std::string> globals_;
  Value* root_ = nullptr;
  int protocol_ = 0;
  std::string source_;
};

struct ParseOptions {
  size_t max_stack = size_t(1) << 20;  // values on the stack
  size_t max_marks = 1000;             // nesting depth of MARK (tuples/lists/dicts being built)
  // Memory budget: budget_factor * input size + budget_base bytes for everything parsed.
  size_t budget_factor = 4;
  size_t budget_base = size_t(64) << 20;
};

// Parses a pickle held in memory; `source` names it in messages (usually the file path).
Document parse(std::span<const uint8_t> data, const std::string& source, const ParseOptions& options = {});
// Reads and parses a pickle file; throws IOError when it cannot be read.
Document parse_file(const std::string& path, const ParseOptions& options = {});

// Reads a whole file into memory; throws IOError naming the path.
std::vector<uint8_t> read_bytes(const std::string& path);

// Emits pickle opcodes (protocol 2 or 3) for writers of MANO-compatible files. Memo indices
// are assigned automatically by put(). Strings: py2_str = Python 2 str (SHORT_BINSTRING /
// BINSTRING, read back as raw bytes), unicode = BINUNICODE, bytes = (SHORT_)BINBYTES (protocol 3).
class Writer {
 public:
  explicit Writer(int protocol);      // writes PROTO
  void mark() { op('('); }
  void none() { op('N'); }
  void boolean(bool v) { op(v ? '\x88' : '\x89'); }
  void integer(int64_t v);
  void real(double v);                // BINFLOAT
  void py2_str(std::string_view s);
  void unicode(std::string_view utf8);
  void bytes(std::string_view b);     // protocol >= 3 only
  // GLOBAL module\nname\n, memoized: a second use of the same name emits BINGET.
  void global(std::string_view module, std::string_view name);
  void empty_tuple() { op(')'); }
  void tuple_from_mark() { op('t'); }
  void tuple(int n);                  // TUPLE1..3 of the last n values (1 <= n <= 3)
  void empty_list() { op(']'); }
  void appends() { op('e'); }
  void empty_dict() { op('}'); }
  void setitems() { op('u'); }
  void reduce() { op('R'); }
  void build() { op('b'); }
  void newobj() { op('\x81'); }
  uint32_t put();                      // BINPUT / LONG_BINPUT of the top value; returns its index
  void get(uint32_t index);            // BINGET / LONG_BINGET
  // A numpy ndarray in numpy's own pickle form (_reconstruct + BUILD); dtype like "<f8", "<i8";
  // `raw` = element bytes in C order (fortran=false) or column-major (fortran=true).
  void ndarray(const std::vector<int64_t>& shape, std::string_view dtype, std::string_view raw,
               bool fortran = false);
  std::string finish();                // appends STOP and returns the pickle

 private:
  void op(char c) { out_.push_back(c); }
  void raw_u32(uint32_t v);
  void dtype(std::string_view dtype);
  int protocol_;
  uint32_t next_memo_ = 0;
  std::string out_;
  std::vector<std::pair<std::string, uint32_t>> global_memo_;
  std::vector<std::pair<std::string, uint32_t>> dtype_memo_;
};

}  // namespace oakink::hand::pickle
