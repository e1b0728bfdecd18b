#include "core/torch_zip.hpp"

#include <cstdio>
#include <algorithm>
#include <cstring>
#include <functional>
#include <map>
#include <optional>
#include <variant>

#include "core/error.hpp"
#include "core/fs.hpp"

namespace motionlab {

namespace {

[[noreturn]] void fail(const std::string& name, const std::string& what) {
  throw InputError(name + ": not a readable PyTorch checkpoint: " + what);
}

std::uint32_t u32(const std::string& b, std::size_t o) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + o, 4);
  return v;
}
std::uint16_t u16(const std::string& b, std::size_t o) {
  std::uint16_t v;
  std::memcpy(&v, b.data() + o, 2);
  return v;
}
std::uint64_t u64(const std::string& b, std::size_t o) {
  std::uint64_t v;
  std::memcpy(&v, b.data() + o, 8);
  return v;
}

struct ZipEntry {
  std::uint64_t offset = 0, size = 0;
};

// off + len <= size without overflow: a zip64 field of 2^64 - 10 (a "negative" offset) once wrapped past
// the bounds checks and read outside the file (signal 11).
bool fits(std::uint64_t off, std::uint64_t len, std::size_t size) { return off <= size && len <= size - off; }

// Central-directory listing of a stored (uncompressed) zip, as torch.save writes it; zip64 aware.
std::map<std::string, ZipEntry> read_zip(const std::string& b, const std::string& name) {
  if (b.size() < 22) fail(name, "too small for a zip archive");
  std::size_t eocd = std::string::npos;
  const std::size_t lo = b.size() > 22 + 65535 ? b.size() - 22 - 65535 : 0;
  for (std::size_t i = b.size() - 22 + 1; i-- > lo;)
    if (u32(b, i) == 0x06054b50) {
      eocd = i;
      break;
    }
  if (eocd == std::string::npos) fail(name, "no zip end-of-directory record (truncated, or not a zip file)");
  std::uint64_t count = u16(b, eocd + 10), cd_size = u32(b, eocd + 12), cd_off = u32(b, eocd + 16);
  if (cd_off == 0xFFFFFFFFu || count == 0xFFFF) {
    if (eocd < 20 || u32(b, eocd - 20) != 0x07064b50) fail(name, "zip64 locator missing");
    const std::uint64_t z64 = u64(b, eocd - 20 + 8);
    if (!fits(z64, 56, b.size()) || u32(b, std::size_t(z64)) != 0x06064b50) fail(name, "zip64 directory record missing");
    count = u64(b, std::size_t(z64) + 32);
    cd_size = u64(b, std::size_t(z64) + 40);
    cd_off = u64(b, std::size_t(z64) + 48);
  }
  if (!fits(cd_off, cd_size, b.size())) fail(name, "zip directory lies outside the file (truncated?)");
  std::map<std::string, ZipEntry> out;
  std::size_t p = std::size_t(cd_off);
  for (std::uint64_t k = 0; k < count; ++k) {
    if (p + 46 > b.size() || u32(b, p) != 0x02014b50) fail(name, "corrupt zip directory entry");
    const std::uint16_t method = u16(b, p + 10);
    std::uint64_t csize = u32(b, p + 20), usize = u32(b, p + 24);
    const std::uint16_t nlen = u16(b, p + 28), xlen = u16(b, p + 30), clen = u16(b, p + 32);
    std::uint64_t local = u32(b, p + 42);
    if (p + 46 + nlen + xlen + clen > b.size()) fail(name, "corrupt zip directory entry");
    const std::string fname = b.substr(p + 46, nlen);
    // zip64 extra field: the sizes and offset that are 0xFFFFFFFF in the fixed part, in this order.
    std::size_t x = p + 46 + nlen, xend = x + xlen;
    while (x + 4 <= xend) {
      const std::uint16_t id = u16(b, x), len = u16(b, x + 2);
      // A field's own length may claim more than the extra block holds: read only within the block.
      const std::size_t fend = std::min(x + 4 + std::size_t(len), xend);
      if (id == 0x0001) {
        std::size_t q = x + 4;
        if (usize == 0xFFFFFFFFu && q + 8 <= fend) usize = u64(b, q), q += 8;
        if (csize == 0xFFFFFFFFu && q + 8 <= fend) csize = u64(b, q), q += 8;
        if (local == 0xFFFFFFFFu && q + 8 <= fend) local = u64(b, q), q += 8;
      }
      x += 4 + std::size_t(len);
    }
    if (method != 0) fail(name, "entry '" + fname + "' is compressed (method " + std::to_string(method) + ")");
    if (!fits(local, 30, b.size()) || u32(b, std::size_t(local)) != 0x04034b50)
      fail(name, "entry '" + fname + "' has no local header (truncated?)");
    const std::uint64_t data = local + 30 + u16(b, std::size_t(local) + 26) + u16(b, std::size_t(local) + 28);
    if (!fits(data, usize, b.size())) fail(name, "entry '" + fname + "' is truncated");
    out[fname] = {data, usize};
    p += 46 + nlen + xlen + clen;
  }
  return out;
}

// ---- the restricted pickle machine ----

struct Value;
using Ptr = std::shared_ptr<Value>;

struct Global {
  std::string module, name;
};
struct Storage {
  DType dtype;
  std::string key;
  std::int64_t numel;
};
struct Mark {};
struct Dict {
  std::vector<std::pair<Ptr, Ptr>> items;
};
struct Seq {
  std::vector<Ptr> items;
  bool tuple = false;
};

struct Value {
  std::variant<std::monostate, bool, std::int64_t, double, std::string, Seq, Dict, Global, Storage, StoredTensor, Mark>
      v;
};

Ptr make(decltype(Value::v) v) {
  auto p = std::make_shared<Value>();
  p->v = std::move(v);
  return p;
}

const std::map<std::string, DType>& storage_types() {
  static const std::map<std::string, DType> m = {
      {"FloatStorage", DType::kFloat32}, {"DoubleStorage", DType::kFloat64}, {"LongStorage", DType::kInt64},
      {"IntStorage", DType::kInt32},     {"ByteStorage", DType::kUInt8},     {"BoolStorage", DType::kBool}};
  return m;
}

bool allowed_global(const Global& g) {
  if (g.module == "collections" && g.name == "OrderedDict") return true;
  if (g.module == "torch._utils" && (g.name == "_rebuild_tensor_v2" || g.name == "_rebuild_parameter")) return true;
  if (g.module == "torch" && storage_types().count(g.name)) return true;
  return false;
}

class Unpickler {
 public:
  Unpickler(const std::string& data, const std::string& name,
            std::function<std::shared_ptr<const std::string>(const std::string&)> load)
      : d_(data), name_(name), load_(std::move(load)) {}

  Ptr run() {
    while (true) {
      if (p_ >= d_.size()) fail(name_, "pickle ends without STOP");
      const unsigned char op = static_cast<unsigned char>(d_[p_++]);
      switch (op) {
        case 0x80: take(1); break;                                 // PROTO
        case 0x95: take(8); break;                                 // FRAME
        case '.': return pop();                                    // STOP
        case '(': push(make(Mark{})); break;                       // MARK
        case '}': push(make(Dict{})); break;                       // EMPTY_DICT
        case ']': push(make(Seq{{}, false})); break;               // EMPTY_LIST
        case ')': push(make(Seq{{}, true})); break;                // EMPTY_TUPLE
        case 'N': push(make(std::monostate{})); break;             // NONE
        case 0x88: push(make(true)); break;                        // NEWTRUE
        case 0x89: push(make(false)); break;                       // NEWFALSE
        case 'K': push(make(std::int64_t(uint(1)))); break;        // BININT1
        case 'M': push(make(std::int64_t(uint(2)))); break;        // BININT2
        case 'J': push(make(std::int64_t(std::int32_t(uint(4))))); break;  // BININT
        case 0x8a: {                                               // LONG1
          const std::size_t n = uint(1);
          if (n > 8) fail(name_, "integer too large");
          std::int64_t v = 0;
          const std::string s = take(n);
          for (std::size_t i = 0; i < n; ++i) v |= std::int64_t(static_cast<unsigned char>(s[i])) << (8 * i);
          if (n > 0 && n < 8 && (static_cast<unsigned char>(s[n - 1]) & 0x80)) v -= std::int64_t(1) << (8 * n);
          push(make(v));
          break;
        }
        case 'G': {  // BINFLOAT, big-endian double
          const std::string s = take(8);
          std::uint64_t u = 0;
          for (int i = 0; i < 8; ++i) u = (u << 8) | static_cast<unsigned char>(s[std::size_t(i)]);
          double v;
          std::memcpy(&v, &u, 8);
          push(make(v));
          break;
        }
        case 'X': push(make(take(uint(4)))); break;          // BINUNICODE
        case 0x8c: push(make(take(uint(1)))); break;         // SHORT_BINUNICODE
        case 'U': push(make(take(uint(1)))); break;          // SHORT_BINSTRING
        case 'T': push(make(take(uint(4)))); break;          // BINSTRING
        case 'q': memo_[uint(1)] = top(); break;             // BINPUT
        case 'r': memo_[uint(4)] = top(); break;             // LONG_BINPUT
        case 0x94: memo_[memo_.size()] = top(); break;       // MEMOIZE
        case 'h': push(get(uint(1))); break;                 // BINGET
        case 'j': push(get(uint(4))); break;                 // LONG_BINGET
        case 0x85: tuple_of(1); break;                       // TUPLE1
        case 0x86: tuple_of(2); break;                       // TUPLE2
        case 0x87: tuple_of(3); break;                       // TUPLE3
        case 't': push(make(Seq{pop_to_mark(), true})); break;  // TUPLE
        case 'l': push(make(Seq{pop_to_mark(), false})); break;  // LIST
        case 'a': {                                          // APPEND
          Ptr v = pop();
          as_seq(top()).items.push_back(v);
          break;
        }
        case 'e': {                                          // APPENDS
          auto items = pop_to_mark();
          auto& s = as_seq(top());
          s.items.insert(s.items.end(), items.begin(), items.end());
          break;
        }
        case 's': {                                          // SETITEM
          Ptr v = pop(), k = pop();
          as_dict(top()).items.emplace_back(k, v);
          break;
        }
        case 'u': {                                          // SETITEMS
          auto items = pop_to_mark();
          if (items.size() % 2) fail(name_, "odd SETITEMS");
          auto& dct = as_dict(top());
          for (std::size_t i = 0; i < items.size(); i += 2) dct.items.emplace_back(items[i], items[i + 1]);
          break;
        }
        case 'd': {                                          // DICT
          auto items = pop_to_mark();
          Dict dct;
          for (std::size_t i = 0; i + 1 < items.size(); i += 2) dct.items.emplace_back(items[i], items[i + 1]);
          push(make(dct));
          break;
        }
        case 'c': {                                          // GLOBAL
          Global g{line(), line()};
          check_global(g);
          push(make(g));
          break;
        }
        case 0x93: {                                         // STACK_GLOBAL
          Ptr n = pop(), m = pop();
          Global g{str(m), str(n)};
          check_global(g);
          push(make(g));
          break;
        }
        case 'Q': push(persistent(pop())); break;            // BINPERSID
        case 'R': {                                          // REDUCE
          Ptr args = pop(), fn = pop();
          push(reduce(fn, args));
          break;
        }
        case 'b': {                                          // BUILD: the state of an OrderedDict (_metadata)
          pop();
          if (!std::holds_alternative<Dict>(top()->v)) fail(name_, "BUILD on something other than a dict");
          break;
        }
        default: {
          char buf[8];
          std::snprintf(buf, sizeof buf, "0x%02x", op);
          fail(name_, std::string("unsupported pickle opcode ") + buf + " (only tensors and plain containers)");
        }
      }
    }
  }

 private:
  std::string take(std::size_t n) {
    if (p_ + n > d_.size()) fail(name_, "pickle is truncated");
    std::string s = d_.substr(p_, n);
    p_ += n;
    return s;
  }
  std::size_t uint(std::size_t n) {
    const std::string s = take(n);
    std::size_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= std::size_t(static_cast<unsigned char>(s[i])) << (8 * i);
    return v;
  }
  std::string line() {
    const std::size_t e = d_.find('\n', p_);
    if (e == std::string::npos) fail(name_, "pickle is truncated");
    std::string s = d_.substr(p_, e - p_);
    p_ = e + 1;
    return s;
  }
  void push(Ptr v) { stack_.push_back(std::move(v)); }
  Ptr pop() {
    if (stack_.empty()) fail(name_, "pickle stack underflow");
    Ptr v = stack_.back();
    stack_.pop_back();
    return v;
  }
  Ptr top() {
    if (stack_.empty()) fail(name_, "pickle stack underflow");
    return stack_.back();
  }
  Ptr get(std::size_t k) {
    auto it = memo_.find(k);
    if (it == memo_.end()) fail(name_, "pickle memo reference to an unknown slot");
    return it->second;
  }
  std::vector<Ptr> pop_to_mark() {
    std::vector<Ptr> items;
    while (true) {
      Ptr v = pop();
      if (std::holds_alternative<Mark>(v->v)) break;
      items.push_back(v);
    }
    return {items.rbegin(), items.rend()};
  }
  void tuple_of(std::size_t n) {
    std::vector<Ptr> items(n);
    for (std::size_t i = n; i-- > 0;) items[i] = pop();
    push(make(Seq{items, true}));
  }
  Seq& as_seq(const Ptr& p) {
    if (!std::holds_alternative<Seq>(p->v)) fail(name_, "APPEND to something other than a list");
    return std::get<Seq>(p->v);
  }
  Dict& as_dict(const Ptr& p) {
    if (!std::holds_alternative<Dict>(p->v)) fail(name_, "SETITEM on something other than a dict");
    return std::get<Dict>(p->v);
  }
  std::string str(const Ptr& p) {
    if (!std::holds_alternative<std::string>(p->v)) fail(name_, "expected a string in the pickle");
    return std::get<std::string>(p->v);
  }
  std::int64_t integer(const Ptr& p) {
    if (!std::holds_alternative<std::int64_t>(p->v)) fail(name_, "expected an integer in the pickle");
    return std::get<std::int64_t>(p->v);
  }
  std::vector<std::int64_t> ints(const Ptr& p) {
    if (!std::holds_alternative<Seq>(p->v)) fail(name_, "expected a tuple of integers in the pickle");
    std::vector<std::int64_t> out;
    for (const auto& x : std::get<Seq>(p->v).items) out.push_back(integer(x));
    return out;
  }
  void check_global(const Global& g) {
    if (!allowed_global(g))
      fail(name_, "it references the foreign class " + g.module + "." + g.name +
                      " (only tensors and plain containers are read)");
  }
  Ptr persistent(const Ptr& pid) {
    if (!std::holds_alternative<Seq>(pid->v)) fail(name_, "unexpected persistent id");
    const auto& t = std::get<Seq>(pid->v).items;
    if (t.size() < 5 || str(t[0]) != "storage" || !std::holds_alternative<Global>(t[1]->v))
      fail(name_, "unexpected persistent id");
    const Global& g = std::get<Global>(t[1]->v);
    auto it = storage_types().find(g.name);
    if (g.module != "torch" || it == storage_types().end())
      fail(name_, "unsupported storage type " + g.module + "." + g.name);
    return make(Storage{it->second, str(t[2]), integer(t[4])});
  }
  Ptr reduce(const Ptr& fn, const Ptr& args) {
    if (!std::holds_alternative<Global>(fn->v)) fail(name_, "REDUCE of something that is not a known callable");
    const Global& g = std::get<Global>(fn->v);
    if (!std::holds_alternative<Seq>(args->v)) fail(name_, "REDUCE arguments are not a tuple");
    const auto& a = std::get<Seq>(args->v).items;
    if (g.name == "OrderedDict") return make(Dict{});
    if (g.name == "_rebuild_parameter") {
      if (a.empty() || !std::holds_alternative<StoredTensor>(a[0]->v)) fail(name_, "malformed parameter");
      return a[0];
    }
    if (g.name == "_rebuild_tensor_v2") {
      if (a.size() < 4 || !std::holds_alternative<Storage>(a[0]->v)) fail(name_, "malformed tensor record");
      const Storage& st = std::get<Storage>(a[0]->v);
      StoredTensor t;
      t.dtype = st.dtype;
      t.offset = integer(a[1]);
      t.shape = ints(a[2]);
      t.stride = ints(a[3]);
      if (t.shape.size() != t.stride.size()) fail(name_, "tensor shape and stride differ in length");
      auto& cached = storages_[st.key];
      if (!cached) cached = load_(st.key);
      t.storage = cached;
      if (std::int64_t(t.storage->size()) < st.numel * std::int64_t(dtype_size(st.dtype)))
        fail(name_, "storage " + st.key + " holds fewer bytes than its element count");
      // Bounds: the largest element index the tensor touches must lie inside the storage.
      // A negative storage offset once read before the storage (signal 11); products that overflow could
      // wrap a reach back inside it.
      if (t.offset < 0) fail(name_, "negative storage offset " + std::to_string(t.offset) + " of a tensor in " + st.key);
      std::int64_t last = t.offset;
      for (std::size_t i = 0; i < t.shape.size(); ++i) {
        if (t.shape[i] < 0 || t.stride[i] < 0) fail(name_, "negative tensor shape or stride");
        if (t.shape[i] == 0) last = -1;
        std::int64_t reach = 0;
        if (last >= 0 && (__builtin_mul_overflow(t.shape[i] - 1, t.stride[i], &reach) || __builtin_add_overflow(last, reach, &last)))
          fail(name_, "tensor shape and stride overflow in " + st.key);
      }
      if (last >= st.numel) fail(name_, "tensor reaches beyond its storage " + st.key);
      return make(t);
    }
    fail(name_, "cannot call " + g.module + "." + g.name);
  }

  const std::string& d_;
  const std::string& name_;
  std::function<std::shared_ptr<const std::string>(const std::string&)> load_;
  std::size_t p_ = 0;
  std::vector<Ptr> stack_;
  std::map<std::size_t, Ptr> memo_;
  std::map<std::string, std::shared_ptr<const std::string>> storages_;
};

bool is_state_dict(const Ptr& p) {
  if (!std::holds_alternative<Dict>(p->v)) return false;
  const auto& items = std::get<Dict>(p->v).items;
  if (items.empty()) return false;
  for (const auto& [k, v] : items)
    if (!std::holds_alternative<std::string>(k->v) || !std::holds_alternative<StoredTensor>(v->v)) return false;
  return true;
}

}  // namespace

NpyArray StoredTensor::contiguous() const {
  NpyArray a = NpyArray::zeros(dtype, shape);
  const std::size_t es = dtype_size(dtype);
  const std::int64_t n = a.numel();
  std::vector<std::int64_t> idx(shape.size(), 0);
  for (std::int64_t k = 0; k < n; ++k) {
    std::int64_t off = offset;
    for (std::size_t i = 0; i < shape.size(); ++i) off += idx[i] * stride[i];
    std::memcpy(a.data.data() + std::size_t(k) * es, storage->data() + std::size_t(off) * es, es);
    for (std::size_t i = shape.size(); i-- > 0;) {
      if (++idx[i] < shape[i]) break;
      idx[i] = 0;
    }
  }
  return a;
}

TorchCheckpoint parse_torch_checkpoint(const std::string& bytes, const std::string& name) {
  const auto entries = read_zip(bytes, name);
  std::string prefix;
  for (const auto& [fname, e] : entries) {
    const auto pos = fname.rfind("data.pkl");
    if (pos != std::string::npos && pos + 8 == fname.size() && fname.find('/') == pos - 1) {
      prefix = fname.substr(0, pos);
      break;
    }
  }
  auto pkl = entries.find(prefix + "data.pkl");
  if (pkl == entries.end()) fail(name, "no data.pkl in the archive (legacy non-zip torch.save is not supported)");
  const std::string pickle = bytes.substr(std::size_t(pkl->second.offset), std::size_t(pkl->second.size));
  Unpickler u(pickle, name, [&](const std::string& key) {
    auto it = entries.find(prefix + "data/" + key);
    if (it == entries.end()) fail(name, "storage '" + key + "' is missing from the archive");
    return std::make_shared<const std::string>(bytes.substr(std::size_t(it->second.offset), std::size_t(it->second.size)));
  });
  const Ptr root = u.run();

  TorchCheckpoint ck;
  Ptr sd;
  if (is_state_dict(root)) {
    sd = root;
    ck.found_at = "<top level>";
  } else if (std::holds_alternative<Dict>(root->v)) {
    for (const auto& [k, v] : std::get<Dict>(root->v).items) {
      const std::string key = std::holds_alternative<std::string>(k->v) ? std::get<std::string>(k->v) : "?";
      if (!sd && is_state_dict(v) && (key == "model_state_dict" || key == "state_dict" || key == "model")) {
        sd = v;
        ck.found_at = key;
      } else {
        ck.other_keys.push_back(key);
      }
    }
  }
  if (!sd)
    fail(name, "no state dict of tensors found (looked at the top level and under model_state_dict, "
               "state_dict, model)");
  for (const auto& [k, v] : std::get<Dict>(sd->v).items)
    ck.state_dict.emplace_back(std::get<std::string>(k->v), std::get<StoredTensor>(v->v));
  return ck;
}

TorchCheckpoint read_torch_checkpoint(const std::filesystem::path& path) {
  return parse_torch_checkpoint(read_file(path, std::uint64_t(4) << 30), path.string());
}

}  // namespace motionlab
