#pragma once
// Durable file replacement: a reader sees the old file or the new one, never
// a mix, even across a power cut (write a temp file, fsync it, rename it over
// the target, fsync the folder).
#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string_view>

namespace rotahrs::storage {

class FileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws FileError naming the path and the failing step. Removes first the
// temporaries that interrupted writes of the same path left behind
// (remove_stale_temporaries).
void write_file_atomically(const std::filesystem::path& path, std::string_view content, unsigned mode = 0644);

// Removes from `dir` the temporary files write_file_atomically makes for the
// file `name` (".<name>.XXXXXX") that no write in progress holds locked:
// those a crash or power cut left. Call it at start for each file a program
// replaces this way. Returns how many it removed; 0 if `dir` does not exist;
// throws FileError if the folder cannot be listed or a file not removed.
std::size_t remove_stale_temporaries(const std::filesystem::path& dir, std::string_view name);

// Whole file as text; throws FileError naming the path.
std::string read_file(const std::filesystem::path& path);

}  // namespace rotahrs::storage
