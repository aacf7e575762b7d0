#pragma once
// Reads record logs; never trusts the bytes. Corruption is reported with the
// file and byte offset, and reading resumes at the next record whose sync
// word and CRC check out. No input makes it crash or loop: every step moves
// forward by at least a byte.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "record/log_format.hpp"

namespace rotahrs::record {

struct LogIssue {
  std::string file;
  std::uint64_t offset = 0;  // byte offset in that file
  std::string message;
  std::string describe() const { return file + ": offset " + std::to_string(offset) + ": " + message; }
};

class LogReader {
 public:
  // Reads the files in order (e.g. log_files(prefix)); each is loaded whole
  // when reached, so memory is bounded by the writer's max_file_bytes.
  explicit LogReader(std::vector<std::filesystem::path> files);
  // Reads a log held in memory (tests, the fuzzer).
  explicit LogReader(std::span<const std::uint8_t> bytes, std::string name = "<memory>");

  // The next valid record; nullopt at the end of the last file.
  std::optional<Record> next();

  // Problems met so far (the first kMaxIssues; issue_count() counts all).
  const std::vector<LogIssue>& issues() const { return issues_; }
  std::uint64_t issue_count() const { return issue_count_; }
  std::uint64_t records_read() const { return records_; }
  static constexpr std::size_t kMaxIssues = 1000;

 private:
  bool load_next_file();
  // Checks the file header of data_ and sets pos_; false if the file must
  // be skipped (another format version).
  bool begin_data(std::optional<std::uint32_t> expected_index);
  void report(std::uint64_t offset, std::string message);
  // Length of a valid record at pos (sync, length, bounds, CRC), else 0 and
  // why.
  std::size_t valid_record_at(std::size_t pos, std::string* why) const;
  // Next pos > from with a valid record, or the end of the data.
  std::size_t resync(std::size_t from) const;

  std::vector<std::filesystem::path> files_;
  std::size_t next_file_ = 0;
  std::string name_;
  std::vector<std::uint8_t> data_;
  std::size_t pos_ = 0;
  bool have_data_ = false;
  std::vector<LogIssue> issues_;
  std::uint64_t issue_count_ = 0;
  std::uint64_t records_ = 0;
};

}  // namespace rotahrs::record
