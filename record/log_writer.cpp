#include "record/log_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>

namespace rotahrs::record {

std::filesystem::path log_file_path(const std::filesystem::path& prefix, std::uint32_t index) {
  char num[16];
  std::snprintf(num, sizeof num, ".%06u.rlog", index);
  return prefix.string() + num;
}

std::vector<std::filesystem::path> log_files(const std::filesystem::path& prefix) {
  std::vector<std::filesystem::path> files;
  for (std::uint32_t i = 0; i < 1'000'000; ++i) {
    std::filesystem::path p = log_file_path(prefix, i);
    std::error_code ec;
    if (!std::filesystem::exists(p, ec)) break;
    files.push_back(std::move(p));
  }
  return files;
}

LogWriter::LogWriter(LogWriterSettings settings) : settings_(std::move(settings)) {
  if (settings_.max_file_bytes < 4096) throw LogError("log writer: max_file_bytes must be at least 4096");
  buf_.reserve(std::max<std::size_t>(settings_.buffer_bytes, kMaxRecordBytes));
  open_next();
}

LogWriter::~LogWriter() {
  try {
    close();
  } catch (const LogError&) {
    // Nobody to tell from a destructor; close() reports to callers that ask.
  }
}

void LogWriter::open_next() {
  if (opened_once_) ++index_;
  opened_once_ = true;
  path_ = log_file_path(settings_.path_prefix, index_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) throw LogError(path_.string() + ": cannot create log file: " + std::strerror(errno));
  FileHeader h;
  h.file_index = index_;
  h.created_unix_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::array<std::uint8_t, kFileHeaderBytes> hb{};
  encode_file_header(h, hb);
  buf_.insert(buf_.end(), hb.begin(), hb.end());
  file_bytes_ = hb.size();
}

void LogWriter::flush() {
  std::size_t done = 0;
  while (done < buf_.size()) {
    const ssize_t n = ::write(fd_, buf_.data() + done, buf_.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw LogError(path_.string() + ": write failed: " + std::strerror(n < 0 ? errno : EIO));
    done += static_cast<std::size_t>(n);
  }
  buf_.clear();
}

void LogWriter::finish_file() {
  flush();
  // A finished file must survive a power cut: rotation and shutdown are the
  // moments worth paying for fsync.
  if (::fsync(fd_) != 0) throw LogError(path_.string() + ": fsync failed: " + std::strerror(errno));
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw LogError(path_.string() + ": close failed: " + std::strerror(errno));
}

void LogWriter::write(const Record& r) {
  if (fd_ < 0) throw LogError(path_.string() + ": log writer is closed");
  const std::size_t n = encoded_size(r);
  if (file_bytes_ + n > settings_.max_file_bytes) {
    finish_file();
    open_next();
  }
  if (buf_.size() + n > settings_.buffer_bytes) flush();
  const std::size_t at = buf_.size();
  buf_.resize(at + n);
  encode_record(r, std::span<std::uint8_t>(buf_).subspan(at));
  file_bytes_ += n;
  ++records_;
}

void LogWriter::close() {
  if (fd_ >= 0) finish_file();
}

}  // namespace rotahrs::record
