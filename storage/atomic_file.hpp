#pragma once
// Durable file replacement: a reader sees the old file or the new one, never
// a mix, even across a power cut (write a temp file, fsync it, rename it over
// the target, fsync the folder).
#include <filesystem>
#include <stdexcept>
#include <string_view>

namespace rotahrs::storage {

class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws FileError naming the path and the failing step.
void write_file_atomically(const std::filesystem::path& path, std::string_view content, unsigned mode = 0644);

// Whole file as text; throws FileError naming the path.
std::string read_file(const std::filesystem::path& path);

}  // namespace rotahrs::storage
