#include "learner/legacy_archive.h"

#include <zlib.h>

#include <cstring>
#include <deque>
#include <vector>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep::learner {
namespace {

constexpr size_t kMaxDepth = 64;        // module nesting
constexpr size_t kMaxStack = 1 << 20;   // pickle stack entries
constexpr uint32_t kMaxMemo = 1 << 20;  // pickle memo index

struct Record {
  uint16_t method = 0;
  uint64_t size = 0;  // uncompressed
  std::string_view data;
};

class Archive {
 public:
  Archive(std::string_view zip, const std::string& source) : zip_(zip), source_(source) {}

  [[noreturn]] void Fail(const std::string& why) const {
    throw Error(ErrorCode::kCorrupt,
                fmt::format("'{}': the format-1 networks archive {}", source_, why));
  }

  void ReadDirectory() {
    // The end-of-central-directory record: the last 22 bytes, or before a comment.
    if (zip_.size() < 22) Fail("is too short to be a zip");
    size_t eocd = std::string_view::npos;
    const size_t lowest = zip_.size() > 22 + 65535 ? zip_.size() - 22 - 65535 : 0;
    for (size_t p = zip_.size() - 22 + 1; p-- > lowest;) {
      if (U32(p) == 0x06054b50) {
        eocd = p;
        break;
      }
    }
    if (eocd == std::string_view::npos) Fail("is not a zip (no end of central directory)");
    const uint16_t entries = U16(eocd + 10);
    const uint32_t cd_size = U32(eocd + 12), cd_offset = U32(eocd + 16);
    if (entries == 0xffff || cd_offset == 0xffffffff) Fail("is a zip64 file (not LibTorch's)");
    if (uint64_t{cd_offset} + cd_size > eocd) Fail("has its central directory out of bounds");
    size_t p = cd_offset;
    for (uint16_t i = 0; i < entries; ++i) {
      Need(p, 46);
      if (U32(p) != 0x02014b50) Fail("has a damaged central directory");
      Record r;
      r.method = U16(p + 10);
      const uint32_t csize = U32(p + 20);
      r.size = U32(p + 24);
      const uint16_t name_len = U16(p + 28), extra_len = U16(p + 30), comment_len = U16(p + 32);
      const uint32_t local = U32(p + 42);
      Need(p + 46, name_len);
      const std::string name(zip_.substr(p + 46, name_len));
      p += 46 + size_t{name_len} + extra_len + comment_len;
      Need(local, 30);
      if (U32(local) != 0x04034b50) Fail("has a damaged local header for '" + name + "'");
      const size_t data = local + 30 + size_t{U16(local + 26)} + U16(local + 28);
      Need(data, csize);
      r.data = zip_.substr(data, csize);
      if (r.method == 0 && csize != r.size) Fail("has a stored record of two sizes: " + name);
      if (!records_.emplace(name, r).second) Fail("names '" + name + "' twice");
      const std::string tail = "/data.pkl";
      if (name.size() > tail.size() &&
          name.compare(name.size() - tail.size(), tail.size(), tail) == 0 &&
          name.find('/') == name.size() - tail.size()) {
        prefix_ = name.substr(0, name.size() - tail.size() + 1);
      }
    }
    if (prefix_.empty()) Fail("has no data.pkl");
  }

  // Every code file must be a bare class declaration.
  void CheckCode() const {
    const std::string code = prefix_ + "code/";
    for (const auto& [name, r] : records_) {
      if (name.compare(0, code.size(), code) != 0) continue;
      if (name.size() < 3 || name.compare(name.size() - 3, 3, ".py") != 0) continue;
      CheckDeclaration(name, Contents(name, r));
    }
  }

  const Record& Find(const std::string& name) const {
    const auto it = records_.find(prefix_ + name);
    if (it == records_.end()) Fail("has no record '" + prefix_ + name + "'");
    return it->second;
  }
  std::string_view Stored(const std::string& name) const {
    const Record& r = Find(name);
    if (r.method != 0) Fail("has a compressed record '" + name + "' (LibTorch stores them)");
    return r.data;
  }

 private:
  void Need(size_t pos, size_t n) const {
    if (pos > zip_.size() || n > zip_.size() - pos) Fail("has a record out of bounds");
  }
  uint16_t U16(size_t p) const {
    Need(p, 2);
    uint16_t v;
    std::memcpy(&v, zip_.data() + p, 2);
    return v;
  }
  uint32_t U32(size_t p) const {
    Need(p, 4);
    uint32_t v;
    std::memcpy(&v, zip_.data() + p, 4);
    return v;
  }

  std::string Contents(const std::string& name, const Record& r) const {
    if (r.size > kMaxLegacyCodeBytes)
      Fail(fmt::format("has a code file of {} bytes: {}", r.size, name));
    if (r.method == 0) return std::string(r.data);
    if (r.method != 8) Fail(fmt::format("compresses '{}' with method {}", name, r.method));
    std::string out(r.size, '\0');
    z_stream z{};
    if (inflateInit2(&z, -15) != Z_OK) Fail("cannot be inflated (zlib)");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(r.data.data()));
    z.avail_in = static_cast<uInt>(r.data.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    const int rc = inflate(&z, Z_FINISH);
    const size_t got = out.size() - z.avail_out;
    inflateEnd(&z);
    if (rc != Z_STREAM_END || got != r.size) Fail("has a damaged compressed record: " + name);
    return out;
  }

  static bool IdentChar(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  }
  static bool AllOf(std::string_view s, const char* extra) {
    for (const char c : s) {
      if (!IdentChar(c) && !std::strchr(extra, c)) return false;
    }
    return true;
  }

  // "class Module(Module):", then "  __parameters__ = [...]", "  __buffers__ = [...]" and
  // "  name : Type" lines; anything else (a def, a statement) is code.
  void CheckDeclaration(const std::string& file, const std::string& text) const {
    size_t start = 0, line_no = 0;
    while (start <= text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      std::string_view line(text.data() + start, end - start);
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      bool ok = line.empty();
      if (!ok && line.rfind("class ", 0) == 0) {
        ok = line.size() > 16 && line.substr(line.size() - 9) == "(Module):" &&
             AllOf(line.substr(6, line.size() - 15), "");
      } else if (!ok && line.rfind("  ", 0) == 0) {
        const std::string_view body = line.substr(2);
        if (body.rfind("__parameters__ = [", 0) == 0 || body.rfind("__buffers__ = [", 0) == 0) {
          ok = body.back() == ']' && AllOf(body.substr(body.find('[')), "[]\", /.-");
        } else if (body == "__annotations__ = []") {
          ok = true;
        } else if (body.rfind("__annotations__[\"", 0) == 0) {
          // An attribute whose name is no identifier ("param_groups/0"): a quoted key, a type.
          const size_t close = body.find("\"] = ", 17);
          ok = close != std::string_view::npos && AllOf(body.substr(17, close - 17), "/.-") &&
               AllOf(body.substr(close + 5), ".[], ");
        } else {
          const size_t colon = body.find(" : ");
          ok = colon != std::string_view::npos && colon > 0 && AllOf(body.substr(0, colon), "") &&
               AllOf(body.substr(colon + 3), ".[], ") && body.substr(0, 2) != "__";
        }
      }
      if (!ok) {
        Fail(
            fmt::format("holds code (refused: nothing in a checkpoint may run): {} line {}: "
                        "'{}'",
                        file, line_no, std::string(line.substr(0, 80))));
      }
      start = end + 1;
    }
  }

  std::string_view zip_;
  const std::string& source_;
  std::map<std::string, Record> records_;
  std::string prefix_;
};

// The pickle machine's values, owned by one arena (a crafted pickle may make cycles).
struct Obj {
  enum class T {
    kNone,
    kBool,
    kInt,
    kFloat,
    kStr,
    kTuple,
    kList,
    kDict,
    kGlobal,
    kModule,
    kStorage,
    kTensor
  };
  T t = T::kNone;
  int64_t i = 0;
  double f = 0;
  std::string s;                               // kStr; kGlobal "module name"
  std::vector<Obj*> items;                     // kTuple, kList
  std::vector<std::pair<Obj*, Obj*>> entries;  // kDict; kModule's attributes
  bool built = false;                          // kModule: BUILD applied
  DType dtype = DType::kFloat32;               // kStorage
  std::string_view bytes;                      // kStorage: its record
  TensorEntry tensor;                          // kTensor
};

class Unpickler {
 public:
  Unpickler(std::string_view pkl, const Archive& archive) : p_(pkl), archive_(archive) {}

  Obj* Run() {
    while (true) {
      const uint8_t op = Byte();
      switch (op) {
        case 0x80:
          Byte();
          break;     // PROTO
        case '.': {  // STOP
          if (stack_.size() != 1 || !marks_.empty())
            Refuse("ends with a stack of " + std::to_string(stack_.size()));
          return stack_.back();
        }
        case 'c':
          Push(Global());
          break;
        case 'q':
          Memo(Byte());
          break;
        case 'r':
          Memo(U32());
          break;
        case 'h':
          Push(Recall(Byte()));
          break;
        case 'j':
          Push(Recall(U32()));
          break;
        case '(':
          marks_.push_back(stack_.size());
          break;
        case ')':
          Push(New(Obj::T::kTuple));
          break;
        case '}':
          Push(New(Obj::T::kDict));
          break;
        case ']':
          Push(New(Obj::T::kList));
          break;
        case 't':
          Push(Collect(Obj::T::kTuple));
          break;
        case 0x85:
        case 0x86:
        case 0x87: {  // TUPLE1..3
          const size_t n = op - 0x84u;
          if (stack_.size() < n + Floor()) Refuse("TUPLE on a short stack");
          Obj* t = New(Obj::T::kTuple);
          t->items.assign(stack_.end() - static_cast<long>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          Push(t);
          break;
        }
        case 'X': {
          const uint32_t n = U32();
          Push(Str(n));
          break;
        }
        case 0x8c: {
          const uint8_t n = Byte();
          Push(Str(n));
          break;
        }
        case 'K':
          Push(Int(Byte()));
          break;
        case 'M': {
          uint16_t v;
          Read(&v, 2);
          Push(Int(v));
          break;
        }
        case 'J': {
          int32_t v;
          Read(&v, 4);
          Push(Int(v));
          break;
        }
        case 0x8a:
          Push(Int(Long1()));
          break;
        case 'G': {
          unsigned char b[8];
          Read(b, 8);
          uint64_t u = 0;
          for (const unsigned char c : b) u = (u << 8) | c;
          Obj* o = New(Obj::T::kFloat);
          std::memcpy(&o->f, &u, 8);
          Push(o);
          break;
        }
        case 0x88:
        case 0x89: {
          Obj* o = New(Obj::T::kBool);
          o->i = op == 0x88;
          Push(o);
          break;
        }
        case 'N':
          Push(New(Obj::T::kNone));
          break;
        case 'u':
          SetItems();
          break;
        case 's':
          SetItem();
          break;
        case 'e':
          Appends();
          break;
        case 'a':
          Append();
          break;
        case 0x81:
          NewObj();
          break;
        case 'b':
          Build();
          break;
        case 'Q':
          Push(Storage(Pop()));
          break;
        case 'R':
          Reduce();
          break;
        default:
          Refuse(fmt::format("uses pickle opcode 0x{:02x}, which LibTorch's archives do not", op));
      }
    }
  }

 private:
  [[noreturn]] void Refuse(const std::string& why) const { archive_.Fail("data.pkl " + why); }

  uint8_t Byte() {
    if (pos_ >= p_.size()) Refuse("is truncated");
    return static_cast<uint8_t>(p_[pos_++]);
  }
  void Read(void* dst, size_t n) {
    if (n > p_.size() - pos_) Refuse("is truncated");
    std::memcpy(dst, p_.data() + pos_, n);
    pos_ += n;
  }
  uint32_t U32() {
    uint32_t v;
    Read(&v, 4);
    return v;
  }
  int64_t Long1() {
    const uint8_t n = Byte();
    if (n > 8) Refuse("holds an integer over 64 bits");
    uint64_t u = 0;
    unsigned char b[8] = {};
    Read(b, n);
    for (size_t k = 0; k < n; ++k) u |= uint64_t{b[k]} << (8 * k);
    if (n > 0 && n < 8 && (b[n - 1] & 0x80)) u |= ~uint64_t{0} << (8 * n);  // sign-extend
    int64_t v;
    std::memcpy(&v, &u, 8);
    return v;
  }

  Obj* New(Obj::T t) {
    arena_.emplace_back();
    arena_.back().t = t;
    return &arena_.back();
  }
  Obj* Int(int64_t v) {
    Obj* o = New(Obj::T::kInt);
    o->i = v;
    return o;
  }
  Obj* Str(uint32_t n) {
    if (n > p_.size() - pos_) Refuse("is truncated in a string");
    Obj* o = New(Obj::T::kStr);
    o->s.assign(p_.data() + pos_, n);
    pos_ += n;
    return o;
  }
  std::string Line() {
    const size_t nl = p_.find('\n', pos_);
    if (nl == std::string_view::npos || nl - pos_ > 256) Refuse("has a damaged GLOBAL");
    std::string s(p_.substr(pos_, nl - pos_));
    pos_ = nl + 1;
    return s;
  }
  Obj* Global() {
    const std::string module = Line(), name = Line();
    const std::string full = module + " " + name;
    bool ok = full == "torch._utils _rebuild_tensor_v2" || full == "torch FloatStorage" ||
              full == "torch DoubleStorage" || full == "torch LongStorage" ||
              full == "collections OrderedDict";
    const std::string mangle = "__torch__.___torch_mangle_";
    if (name == "Module" &&
        (module == "__torch__" ||
         (module.rfind(mangle, 0) == 0 && module.size() > mangle.size() &&
          module.find_first_not_of("0123456789", mangle.size()) == std::string::npos))) {
      ok = true;
    }
    if (!ok) Refuse("refers to '" + full + "', which is not data (refused)");
    Obj* o = New(Obj::T::kGlobal);
    o->s = full;
    return o;
  }

  size_t Floor() const { return marks_.empty() ? 0 : marks_.back(); }
  void Push(Obj* o) {
    if (stack_.size() >= kMaxStack) Refuse("overflows its stack");
    stack_.push_back(o);
  }
  Obj* Pop() {
    if (stack_.size() <= Floor()) Refuse("pops an empty stack");
    Obj* o = stack_.back();
    stack_.pop_back();
    return o;
  }
  Obj* Top() {
    if (stack_.size() <= Floor()) Refuse("reads an empty stack");
    return stack_.back();
  }
  void Memo(uint32_t idx) {
    if (idx >= kMaxMemo) Refuse("has a memo index over the limit");
    memo_[idx] = Top();
  }
  Obj* Recall(uint32_t idx) {
    const auto it = memo_.find(idx);
    if (it == memo_.end()) Refuse("reads memo " + std::to_string(idx) + ", never written");
    return it->second;
  }
  // The items above the last MARK, which is removed.
  std::vector<Obj*> PopMark() {
    if (marks_.empty()) Refuse("has no MARK");
    const size_t m = marks_.back();
    marks_.pop_back();
    std::vector<Obj*> items(stack_.begin() + static_cast<long>(m), stack_.end());
    stack_.resize(m);
    return items;
  }
  Obj* Collect(Obj::T t) {
    Obj* o = New(t);
    o->items = PopMark();
    return o;
  }
  void SetItems() {
    const std::vector<Obj*> kv = PopMark();
    Obj* d = Top();
    if (d->t != Obj::T::kDict || kv.size() % 2) Refuse("SETITEMS on something else than a dict");
    for (size_t k = 0; k < kv.size(); k += 2) d->entries.emplace_back(kv[k], kv[k + 1]);
  }
  void SetItem() {
    Obj* v = Pop();
    Obj* k = Pop();
    Obj* d = Top();
    if (d->t != Obj::T::kDict) Refuse("SETITEM on something else than a dict");
    d->entries.emplace_back(k, v);
  }
  void Appends() {
    const std::vector<Obj*> items = PopMark();
    Obj* l = Top();
    if (l->t != Obj::T::kList) Refuse("APPENDS on something else than a list");
    l->items.insert(l->items.end(), items.begin(), items.end());
  }
  void Append() {
    Obj* v = Pop();
    Obj* l = Top();
    if (l->t != Obj::T::kList) Refuse("APPEND on something else than a list");
    l->items.push_back(v);
  }
  void NewObj() {
    Obj* args = Pop();
    Obj* cls = Pop();
    if (cls->t != Obj::T::kGlobal || cls->s.rfind("__torch__", 0) != 0 ||
        args->t != Obj::T::kTuple || !args->items.empty()) {
      Refuse("makes an object of something else than a module class");
    }
    Obj* m = New(Obj::T::kModule);
    m->s = cls->s;
    Push(m);
  }
  void Build() {
    Obj* state = Pop();
    Obj* m = Top();
    if (m->t != Obj::T::kModule || m->built || state->t != Obj::T::kDict) {
      Refuse("sets the state of something else than a new module");
    }
    m->entries = state->entries;
    m->built = true;
  }
  Obj* Storage(Obj* pid) {
    const auto& it = pid->items;
    if (pid->t != Obj::T::kTuple || it.size() != 5 || it[0]->t != Obj::T::kStr ||
        it[0]->s != "storage" || it[1]->t != Obj::T::kGlobal || it[2]->t != Obj::T::kStr ||
        it[4]->t != Obj::T::kInt) {
      Refuse("has a persistent id that is not a storage");
    }
    Obj* s = New(Obj::T::kStorage);
    const std::string& cls = it[1]->s;
    if (cls == "torch FloatStorage") {
      s->dtype = DType::kFloat32;
    } else if (cls == "torch DoubleStorage") {
      s->dtype = DType::kFloat64;
    } else if (cls == "torch LongStorage") {
      s->dtype = DType::kInt64;
    } else {
      Refuse("has a storage of type '" + cls + "'");
    }
    s->bytes = archive_.Stored("data/" + it[2]->s);
    const int64_t numel = it[4]->i;
    if (numel < 0 || static_cast<uint64_t>(numel) * DTypeSize(s->dtype) != s->bytes.size()) {
      Refuse(fmt::format("declares storage '{}' of {} elements, its record holds {} bytes",
                         it[2]->s, numel, s->bytes.size()));
    }
    return s;
  }
  std::vector<int64_t> Ints(const Obj* t) const {
    if (t->t != Obj::T::kTuple || t->items.size() > kMaxTensorRank)
      Refuse("has a bad tensor shape");
    std::vector<int64_t> v;
    for (const Obj* o : t->items) {
      if (o->t != Obj::T::kInt) Refuse("has a non-integer in a tensor shape");
      v.push_back(o->i);
    }
    return v;
  }
  void Reduce() {
    Obj* args = Pop();
    Obj* fn = Pop();
    if (fn->t != Obj::T::kGlobal || args->t != Obj::T::kTuple)
      Refuse("calls something else than a global");
    if (fn->s == "collections OrderedDict" && args->items.empty()) {
      Push(New(Obj::T::kDict));
      return;
    }
    if (fn->s != "torch._utils _rebuild_tensor_v2" || args->items.size() != 6) {
      Refuse("calls '" + fn->s + "' (refused)");
    }
    const auto& a = args->items;
    if (a[0]->t != Obj::T::kStorage || a[1]->t != Obj::T::kInt)
      Refuse("rebuilds a tensor from no storage");
    const Obj* storage = a[0];
    const std::vector<int64_t> size = Ints(a[2]), stride = Ints(a[3]);
    if (size.size() != stride.size()) Refuse("has a tensor whose size and stride differ in rank");
    int64_t numel = 0;
    try {
      numel = Numel(size);
    } catch (const Error&) {
      Refuse("has a tensor of a negative or overflowing size");
    }
    int64_t expect = 1;
    for (size_t k = size.size(); k-- > 0;) {
      if (size[k] > 1 && stride[k] != expect) Refuse("has a tensor that is not contiguous");
      expect *= std::max<int64_t>(size[k], 1);
    }
    const int64_t elem = static_cast<int64_t>(DTypeSize(storage->dtype));
    const int64_t have = static_cast<int64_t>(storage->bytes.size()) / elem;
    const int64_t offset = a[1]->i;
    if (offset < 0 || offset > have || numel > have - offset)
      Refuse("has a tensor outside its storage");
    Obj* t = New(Obj::T::kTensor);
    t->tensor.spec.dtype = storage->dtype;
    t->tensor.spec.shape = size;
    t->tensor.bytes = storage->bytes.substr(static_cast<size_t>(offset * elem),
                                            static_cast<size_t>(numel * elem));
    Push(t);
  }

  std::string_view p_;
  size_t pos_ = 0;
  const Archive& archive_;
  std::deque<Obj> arena_;
  std::vector<Obj*> stack_;
  std::vector<size_t> marks_;
  std::map<uint32_t, Obj*> memo_;
};

// `budget`: attributes left to visit (a module shared under many names is visited under each).
void Flatten(const Obj* m, const std::string& prefix, size_t depth, const Archive& archive,
             size_t* budget, std::map<std::string, LegacyValue>* out) {
  if (depth > kMaxDepth) archive.Fail("nests modules deeper than 64 (or in a cycle)");
  for (const auto& [k, v] : m->entries) {
    if ((*budget)-- == 0) archive.Fail("has more module attributes than a network has");
    if (k->t != Obj::T::kStr || k->s.empty() || k->s.size() > kMaxTensorNameBytes) {
      archive.Fail("has a module attribute that is not a name");
    }
    const std::string key = prefix.empty() ? k->s : prefix + "." + k->s;
    LegacyValue lv;
    switch (v->t) {
      case Obj::T::kModule:
        Flatten(v, key, depth + 1, archive, budget, out);
        continue;
      case Obj::T::kTensor:
        lv.kind = LegacyValue::Kind::kTensor;
        lv.tensor = v->tensor;
        lv.tensor.spec.name = key;
        break;
      case Obj::T::kInt:
        lv.kind = LegacyValue::Kind::kInt;
        lv.i = v->i;
        break;
      case Obj::T::kBool:
        lv.kind = LegacyValue::Kind::kBool;
        lv.i = v->i;
        break;
      case Obj::T::kFloat:
        lv.kind = LegacyValue::Kind::kFloat;
        lv.f = v->f;
        break;
      case Obj::T::kStr:
        lv.kind = LegacyValue::Kind::kString;
        lv.s = v->s;
        break;
      default:
        continue;  // tuples, lists, dicts: optimiser options nothing reads
    }
    if (!out->emplace(key, lv).second) archive.Fail("names '" + key + "' twice");
  }
}

}  // namespace

std::map<std::string, LegacyValue> ReadLegacyArchive(std::string_view zip,
                                                     const std::string& source) {
  Archive archive(zip, source);
  archive.ReadDirectory();
  archive.CheckCode();
  Unpickler u(archive.Stored("data.pkl"), archive);
  const Obj* root = u.Run();
  if (root->t != Obj::T::kModule) archive.Fail("data.pkl does not hold a module");
  std::map<std::string, LegacyValue> out;
  size_t budget = kMaxTensors;
  Flatten(root, "", 0, archive, &budget, &out);
  return out;
}

}  // namespace skysep::learner
