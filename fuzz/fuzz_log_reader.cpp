// libFuzzer target: any bytes through the record-log reader. Checks that the
// reader terminates, never reads out of bounds (sanitizers), and that every
// record it accepts re-encodes to a record that reads back the same.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "record/log_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rotahrs::record::LogReader reader(std::span<const std::uint8_t>(data, size), "fuzz");
  // Each record takes at least 20 bytes, so this bounds a correct reader.
  for (std::size_t i = 0; i <= size / 20 + 1; ++i) {
    const auto r = reader.next();
    if (!r) return 0;
    std::array<std::uint8_t, rotahrs::record::kMaxRecordBytes> buf{};
    const std::size_t n = rotahrs::record::encode_record(*r, buf);
    if (n == 0) std::abort();
    std::vector<std::uint8_t> file(rotahrs::record::kFileHeaderBytes);
    rotahrs::record::encode_file_header(
        {}, std::span<std::uint8_t, rotahrs::record::kFileHeaderBytes>(file.data(), file.size()));
    file.insert(file.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    rotahrs::record::LogReader again(file, "re-encoded");
    const auto back = again.next();
    if (!back || !rotahrs::record::bitwise_equal(*back, *r) || again.issue_count() != 0) std::abort();
  }
  std::abort();  // more records than the input can hold
}
