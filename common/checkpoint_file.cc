#include "common/checkpoint_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>

#include "common/error.h"

namespace skysep {

uint64_t Fnv1a64(const void* data, size_t size, uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

namespace {
template <class T>
void Put(std::string* out, T v) {
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
}  // namespace

std::string PackSections(const std::string& magic, uint32_t version, const Sections& sections) {
  std::string out = magic;
  Put<uint32_t>(&out, version);
  Put<uint32_t>(&out, static_cast<uint32_t>(sections.size()));
  for (const auto& [name, data] : sections) {
    Put<uint32_t>(&out, static_cast<uint32_t>(name.size()));
    out += name;
    Put<uint64_t>(&out, data.size());
    out += data;
  }
  Put<uint64_t>(&out, Fnv1a64(out.data(), out.size()));
  return out;
}

Sections UnpackSections(const std::string& bytes, const std::string& magic, uint32_t version,
                        const std::string& source) {
  Sections sections;
  for (const auto& [name, data] : ViewSections(bytes, magic, version, source)) {
    sections.emplace(name, std::string(data));
  }
  return sections;
}

SectionViews ViewSections(std::string_view bytes, const std::string& magic, uint32_t version,
                          const std::string& source) {
  const auto corrupt = [&](const std::string& why) {
    throw Error(ErrorCode::kCorrupt, "'" + source + "': " + why);
  };
  if (bytes.size() < magic.size() + 16 || bytes.compare(0, magic.size(), magic) != 0) {
    corrupt("not a skysep file of this kind (bad magic)");
  }
  uint64_t stored;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  if (stored != Fnv1a64(bytes.data(), bytes.size() - 8)) {
    corrupt("checksum mismatch: the file is damaged or truncated");
  }
  size_t pos = magic.size();
  const size_t end = bytes.size() - 8;
  const auto get = [&](void* dst, size_t n) {
    if (pos + n > end) corrupt("truncated section table");
    std::memcpy(dst, bytes.data() + pos, n);
    pos += n;
  };
  uint32_t v, count;
  get(&v, 4);
  if (v != version) corrupt(fmt::format("format version {}: this build reads {}", v, version));
  get(&count, 4);
  SectionViews sections;
  for (uint32_t i = 0; i < count; ++i) {
    uint32_t name_len;
    get(&name_len, 4);
    if (pos + name_len > end) corrupt("truncated section name");
    std::string name(bytes.substr(pos, name_len));
    pos += name_len;
    uint64_t data_len;
    get(&data_len, 8);
    if (data_len > end - pos) corrupt("truncated section '" + name + "'");
    sections[name] = bytes.substr(pos, data_len);
    pos += data_len;
  }
  if (pos != end) corrupt("trailing bytes after the last section");
  return sections;
}

std::string ReadBoundedFile(const std::string& path, const std::string& what, size_t max_bytes) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status))
    throw Error(ErrorCode::kNotFound, what + ": no such file");
  if (!std::filesystem::is_regular_file(status)) {
    throw Error(ErrorCode::kInvalidArgument,
                what + ": not a regular file (a device, a FIFO or a directory is not read)");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > max_bytes) {
    throw Error(ErrorCode::kInvalidArgument,
                fmt::format("{}: {} bytes, over the limit of {}", what, ec ? 0 : size, max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, what + ": cannot open");
  std::string bytes(static_cast<size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  bytes.resize(static_cast<size_t>(in.gcount()));
  return bytes;
}

void CreateRegularFile(const std::string& path, bool truncate) {
  const int fd = ::open(
      path.c_str(), O_WRONLY | O_CREAT | O_NOFOLLOW | O_CLOEXEC | (truncate ? O_TRUNC : 0), 0644);
  if (fd < 0 && errno == ELOOP) {
    throw Error(ErrorCode::kUnavailable,
                "'" + path +
                    "' is a symbolic link: refused (a run writes its own files, never "
                    "through a link someone put in its directory); remove it");
  }
  if (fd < 0) {
    throw Error(ErrorCode::kIo, "cannot create '" + path + "': " + std::strerror(errno));
  }
  ::close(fd);
}

namespace {

// "cannot write 'path': <reason>", naming a full disk as such.
[[noreturn]] void WriteFailed(const std::string& what, const std::string& path, int err) {
  std::string reason = std::strerror(err);
  if (err == ENOSPC || err == EDQUOT) reason += " (the disk is full: free space and run again)";
  throw Error(ErrorCode::kIo, "cannot " + what + " '" + path + "': " + reason);
}

// Writes `path`.tmp through `fill` (given a sink for bytes), fsyncs it and renames it to `path`.
// On failure the temporary is removed and `path` is unchanged.
void WriteAtomic(const std::string& path,
                 const std::function<void(const std::function<void(std::string_view)>&)>& fill) {
  const std::string tmp = path + ".tmp";
  // A temporary left by a crash is removed; a new one is created, never opened through a link
  // someone put there (O_EXCL and O_NOFOLLOW: a link, even a dangling one, fails the open).
  if (::unlink(tmp.c_str()) != 0 && errno != ENOENT) WriteFailed("remove", tmp, errno);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) WriteFailed("create", tmp, errno);
  const auto fail = [&](const char* what, int err) {
    ::close(fd);
    ::unlink(tmp.c_str());
    WriteFailed(what, tmp, err);
  };
  const auto sink = [&](std::string_view bytes) {
    for (size_t done = 0; done < bytes.size();) {
      const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) WriteFailed("write", tmp, errno);  // the catch below closes and removes tmp
      done += static_cast<size_t>(n);
    }
  };
  try {
    fill(sink);
  } catch (...) {
    ::close(fd);
    ::unlink(tmp.c_str());
    throw;
  }
  // On disk before the rename: a crash leaves the old file or the new one, never a torn one.
  if (::fsync(fd) != 0) fail("write", errno);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    WriteFailed("write", tmp, err);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw Error(ErrorCode::kIo,
                "cannot rename '" + tmp + "' to '" + path + "': " + std::strerror(err));
  }
}

}  // namespace

void WriteFileAtomic(const std::string& path, const std::string& bytes) {
  WriteAtomic(path, [&](const auto& sink) { sink(bytes); });
}

void WriteSectionsAtomic(const std::string& path, const std::string& magic, uint32_t version,
                         std::vector<SectionPieces> sections) {
  std::sort(sections.begin(), sections.end(),
            [](const SectionPieces& a, const SectionPieces& b) { return a.name < b.name; });
  for (size_t i = 1; i < sections.size(); ++i) {
    if (sections[i].name == sections[i - 1].name) {
      throw Error(ErrorCode::kInvalidArgument,
                  "'" + path + "': section '" + sections[i].name + "' given twice");
    }
  }
  WriteAtomic(path, [&](const auto& sink) {
    uint64_t hash = 0xcbf29ce484222325ULL;
    std::string head;  // small fields, sent before each section's data
    const auto flush_head = [&] {
      hash = Fnv1a64(head.data(), head.size(), hash);
      sink(head);
      head.clear();
    };
    head = magic;
    Put<uint32_t>(&head, version);
    Put<uint32_t>(&head, static_cast<uint32_t>(sections.size()));
    for (const SectionPieces& s : sections) {
      uint64_t size = 0;
      for (const std::string_view p : s.pieces) size += p.size();
      Put<uint32_t>(&head, static_cast<uint32_t>(s.name.size()));
      head += s.name;
      Put<uint64_t>(&head, size);
      flush_head();
      for (const std::string_view p : s.pieces) {
        hash = Fnv1a64(p.data(), p.size(), hash);
        sink(p);
      }
    }
    flush_head();
    Put<uint64_t>(&head, hash);
    sink(head);
  });
}

std::string ReadFile(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    throw Error(ErrorCode::kInvalidArgument,
                "'" + path + "': not a regular file (a device, a FIFO or a directory is not read)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, "'" + path + "': cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(ErrorCode::kIo, "'" + path + "': read failed");
  return ss.str();
}

MappedFile::MappedFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    if (err == ENOENT) throw Error(ErrorCode::kNotFound, "'" + path + "': cannot open");
    throw Error(ErrorCode::kIo, "'" + path + "': cannot open: " + std::strerror(err));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw Error(ErrorCode::kIo, "'" + path + "': cannot stat: " + std::strerror(err));
  }
  size_ = static_cast<size_t>(st.st_size);
  if (size_ > 0) {
    data_ = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (data_ == MAP_FAILED) {
      const int err = errno;
      data_ = nullptr;
      ::close(fd);
      throw Error(ErrorCode::kIo, "'" + path + "': cannot map: " + std::strerror(err));
    }
    ::madvise(data_, size_, MADV_SEQUENTIAL);
  }
  ::close(fd);  // the mapping holds the file
}

MappedFile::~MappedFile() {
  if (data_ != nullptr) ::munmap(data_, size_);
}

}  // namespace skysep
