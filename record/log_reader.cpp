#include "record/log_reader.hpp"

#include <algorithm>
#include <fstream>

namespace rotahrs::record {
namespace {

std::uint64_t le(const std::uint8_t* p, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t{p[i]} << (8 * i);
  return v;
}

}  // namespace

LogReader::LogReader(std::vector<std::filesystem::path> files) : files_(std::move(files)) {}

LogReader::LogReader(std::span<const std::uint8_t> bytes, std::string name)
    : name_(std::move(name)), data_(bytes.begin(), bytes.end()) {
  have_data_ = begin_data(std::nullopt);
}

bool LogReader::begin_data(std::optional<std::uint32_t> expected_index) {
  std::string why;
  const std::optional<FileHeader> h = decode_file_header(data_, why);
  if (!h) {
    report(0, why);
    // Refuse other format versions outright (their records would be
    // misread); after a damaged header, look for records.
    if (why.find("format version") != std::string::npos) return false;
    pos_ = valid_record_at(0, nullptr) > 0 ? 0 : resync(0);
    return true;
  }
  pos_ = kFileHeaderBytes;
  if (expected_index && h->file_index != *expected_index) {
    report(0, "file index " + std::to_string(h->file_index) + " where " + std::to_string(*expected_index) +
                  " was expected (a file of the set is missing or out of order)");
  }
  return true;
}

void LogReader::report(std::uint64_t offset, std::string message) {
  ++issue_count_;
  if (issues_.size() < kMaxIssues) issues_.push_back({name_, offset, std::move(message)});
}

bool LogReader::load_next_file() {
  while (next_file_ < files_.size()) {
    const std::filesystem::path& p = files_[next_file_++];
    name_ = p.string();
    data_.clear();
    pos_ = 0;
    std::ifstream in(p, std::ios::binary);
    if (!in) {
      report(0, "cannot open");
      continue;
    }
    char chunk[1 << 16];
    while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
      data_.insert(data_.end(), chunk, chunk + in.gcount());
    }
    if (in.bad()) {
      report(0, "read error");
      continue;
    }
    if (!begin_data(static_cast<std::uint32_t>(next_file_ - 1))) continue;
    have_data_ = true;
    return true;
  }
  return false;
}

std::size_t LogReader::valid_record_at(std::size_t pos, std::string* why) const {
  const auto fail = [&](std::string w) -> std::size_t {
    if (why) *why = std::move(w);
    return 0;
  };
  const std::size_t left = data_.size() - pos;
  if (left < kRecordHeaderBytes + kRecordCrcBytes) {
    return fail("truncated record (" + std::to_string(left) + " bytes left, a record needs at least " +
                std::to_string(kRecordHeaderBytes + kRecordCrcBytes) + ")");
  }
  const std::uint8_t* p = data_.data() + pos;
  if (!std::equal(kRecordSync.begin(), kRecordSync.end(), p)) return fail("no record sync word");
  const std::size_t payload = static_cast<std::size_t>(le(p + 6, 2));
  if (payload > kMaxPayloadBytes) return fail("record length " + std::to_string(payload) + " exceeds the maximum");
  const std::size_t total = kRecordHeaderBytes + payload + kRecordCrcBytes;
  if (left < total) {
    return fail("truncated record (" + std::to_string(left) + " of " + std::to_string(total) + " bytes present)");
  }
  const auto covered =
      std::span<const std::uint8_t>(p + kRecordSync.size(), kRecordHeaderBytes - kRecordSync.size() + payload);
  if (static_cast<std::uint32_t>(le(p + kRecordHeaderBytes + payload, 4)) != crc32(covered))
    return fail("CRC mismatch");
  return total;
}

std::size_t LogReader::resync(std::size_t from) const {
  for (std::size_t p = from + 1; p + kRecordSync.size() <= data_.size(); ++p) {
    const auto it = std::search(data_.begin() + static_cast<std::ptrdiff_t>(p), data_.end(), kRecordSync.begin(),
                                kRecordSync.end());
    if (it == data_.end()) break;
    p = static_cast<std::size_t>(it - data_.begin());
    if (valid_record_at(p, nullptr) > 0) return p;
  }
  return data_.size();
}

std::optional<Record> LogReader::next() {
  for (;;) {
    if (!have_data_ || pos_ >= data_.size()) {
      have_data_ = false;
      if (!load_next_file()) return std::nullopt;
      continue;
    }
    std::string why;
    const std::size_t n = valid_record_at(pos_, &why);
    if (n == 0) {
      const std::size_t to = resync(pos_);
      report(pos_, why + (to < data_.size() ? "; skipped " + std::to_string(to - pos_) +
                                                  " bytes to the next valid record at offset " + std::to_string(to)
                                            : "; no valid record follows (" + std::to_string(data_.size() - pos_) +
                                                  " bytes skipped)"));
      pos_ = to;
      continue;
    }
    const std::uint8_t* p = data_.data() + pos_;
    const auto type = static_cast<std::uint16_t>(le(p + 4, 2));
    const auto t_ns = static_cast<std::int64_t>(le(p + 8, 8));
    std::optional<Record> r = decode_payload(
        type, t_ns, std::span<const std::uint8_t>(p + kRecordHeaderBytes, n - kRecordHeaderBytes - kRecordCrcBytes),
        why);
    const std::size_t at = pos_;
    pos_ += n;
    if (!r) {
      // The CRC holds, so the writer meant it: a newer type, or a bug. Skip it.
      report(at, why + "; record skipped");
      continue;
    }
    ++records_;
    return r;
  }
}

}  // namespace rotahrs::record
