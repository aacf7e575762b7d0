#pragma once
// Writes a record log for the daemon's (non-real-time) recorder thread: the
// real-time threads hand records over through rings and never wait on this.
// Buffered; rotates to the next numbered file before one would exceed
// max_file_bytes; fsyncs each file when it is finished.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "record/log_format.hpp"

namespace rotahrs::record {

class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LogWriterSettings {
  // Files are <prefix>.000000.rlog, <prefix>.000001.rlog, ...; existing files
  // are never overwritten (the writer refuses to start).
  std::filesystem::path path_prefix = "rotahrs";
  std::uint64_t max_file_bytes = 64ull << 20;  // per file, bytes (>= 4 KiB); the reader loads one file at a time
  std::size_t buffer_bytes = 64u << 10;        // written out with one write(2) when full, bytes
};

// <prefix>.<index>.rlog
std::filesystem::path log_file_path(const std::filesystem::path& prefix, std::uint32_t index);
// The numbered files of a set, in order (stops at the first gap).
std::vector<std::filesystem::path> log_files(const std::filesystem::path& prefix);

class LogWriter {
 public:
  // Creates the first file. Throws LogError naming the file.
  explicit LogWriter(LogWriterSettings settings);
  // close(), swallowing errors (call close() to see them).
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // Throws LogError naming the file on I/O failure (disk full, ...).
  void write(const Record& r);
  // Hands buffered bytes to the kernel (no fsync).
  void flush();
  // Flushes, fsyncs and closes the current file; later writes throw.
  void close();

  const std::filesystem::path& current_file() const { return path_; }
  std::uint32_t file_index() const { return index_; }
  std::uint64_t records_written() const { return records_; }

 private:
  void open_next();
  void finish_file();

  LogWriterSettings settings_;
  std::filesystem::path path_;
  std::uint32_t index_ = 0;
  int fd_ = -1;
  std::uint64_t file_bytes_ = 0;  // in the file, plus buffered
  std::vector<std::uint8_t> buf_;
  std::uint64_t records_ = 0;
  bool opened_once_ = false;
};

}  // namespace rotahrs::record
