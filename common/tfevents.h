// TensorBoard's event files, written and read without TensorFlow: TFRecord framing (a record is
// its length as 8 little-endian bytes, the masked CRC-32C of those 8 bytes, the data, the masked
// CRC-32C of the data) around serialized tb::Event messages (proto/tensorboard.proto). A file
// starts with an Event holding file_version "brain.Event:2"; each scalar is an Event with one
// Summary value. Files are named events.out.tfevents.<unix seconds>.<host>, as TensorFlow names
// them, so TensorBoard finds them in a directory.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace skysep::tfevents {

// CRC-32C (Castagnoli), as TFRecord uses it: Crc32c("123456789") = 0xE3069283.
uint32_t Crc32c(std::string_view data);
// TFRecord's mask over a CRC: rotate right by 15 bits, add 0xa282ead8.
uint32_t MaskCrc(uint32_t crc);

// One record's framing around `data`.
std::string FrameRecord(std::string_view data);

struct Scalar {
  std::string tag;
  int64_t step = 0;
  float value = 0;
  double wall_time = 0;  // seconds since the Unix epoch
};

// Appends scalars to one event file. Not thread-safe.
class EventWriter {
 public:
  // Creates `path` (refusing one that exists: an event file is written once) and writes its
  // file_version record. Throws Error(kIo) naming the path.
  EventWriter(const std::string& path, double wall_time);
  // Throws Error(kIo) once a write fails (a full disk, say), naming the path.
  void Write(const Scalar& s);
  // Hands what is written to the OS, so a reader sees whole records.
  void Flush();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream out_;
  void WriteRecord(const std::string& data);
};

// "events.out.tfevents.<seconds>.<host>" for this host at `wall_time`.
std::string EventFileName(double wall_time);

// What a file holds: its scalars in file order (file_version and other events skipped).
struct EventFile {
  std::string file_version;
  double file_wall_time = 0;  // the file_version record's
  std::vector<Scalar> scalars;
};

// Reads and checks a whole file: every length and data CRC, every Event's parse. Throws
// Error(kNotFound) for a missing file, Error(kCorrupt) naming the path, the record's byte
// offset and what is wrong. With `allow_cut_tail`, a last record cut short (a process killed
// mid-write) ends the file instead.
EventFile ReadEventFile(const std::string& path, bool allow_cut_tail = false);

// The event files in `dir`, oldest first by name (their names start with the time).
std::vector<std::string> ListEventFiles(const std::string& dir);

}  // namespace skysep::tfevents
