#include "storage/atomic_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

namespace rotahrs::storage {
namespace {

[[noreturn]] void fail(const std::filesystem::path& p, const char* step) {
  throw FileError(p.string() + ": " + step + ": " + std::strerror(errno));
}

// Closes on every exit path.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// write_file_atomically's temporaries for `name`: ".<name>.XXXXXX", where
// mkstemp fills XXXXXX with letters and digits.
bool is_temporary_of(std::string_view entry, std::string_view name) {
  const std::size_t n = name.size();
  if (entry.size() != n + 8 || entry[0] != '.' || entry.substr(1, n) != name || entry[n + 1] != '.') return false;
  const std::string_view random = entry.substr(n + 2);
  return std::all_of(random.begin(), random.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); });
}

// One attempt: false if the temporary vanished before the rename (another
// process took it for stale in the instant between mkstemp and flock).
bool write_and_rename(const std::filesystem::path& dir, const std::filesystem::path& path, std::string_view content,
                      unsigned mode) {
  // Built by appends: gcc 12 warns falsely (-Wrestrict) on "." + string.
  std::string tmpl = dir.string();
  tmpl.append("/.").append(path.filename().string()).append(".XXXXXX");
  Fd tmp{::mkstemp(tmpl.data())};
  if (tmp.fd < 0) fail(tmpl, "create temporary file");
  const std::filesystem::path tmp_path(tmpl);
  try {
    // Held until close: a temporary whose lock is free is one an interrupted write left.
    if (::flock(tmp.fd, LOCK_EX) != 0) fail(tmp_path, "lock");
    if (::fchmod(tmp.fd, static_cast<mode_t>(mode)) != 0) fail(tmp_path, "chmod");
    std::size_t done = 0;
    while (done < content.size()) {
      const ssize_t n = ::write(tmp.fd, content.data() + done, content.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(tmp_path, "write");
      done += static_cast<std::size_t>(n);
    }
    if (::fsync(tmp.fd) != 0) fail(tmp_path, "fsync");
    if (::rename(tmp_path.c_str(), path.c_str()) != 0) {
      struct stat st {};
      if (errno == ENOENT && ::fstat(tmp.fd, &st) == 0 && st.st_nlink == 0) return false;
      fail(path, "rename into place");
    }
  } catch (...) {
    ::unlink(tmp_path.c_str());
    throw;
  }
  return true;
}

}  // namespace

std::size_t remove_stale_temporaries(const std::filesystem::path& dir, std::string_view name) {
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec == std::errc::no_such_file_or_directory) return 0;
  if (ec) throw FileError(dir.string() + ": list the folder: " + ec.message());
  std::size_t removed = 0;
  for (; !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) {
    const std::filesystem::directory_entry& entry = *it;
    if (!is_temporary_of(entry.path().filename().string(), name)) continue;
    const Fd fd{::open(entry.path().c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC)};
    struct stat st {};
    if (fd.fd < 0 || ::fstat(fd.fd, &st) != 0 || !S_ISREG(st.st_mode)) continue;  // gone, or not one of ours
    if (::flock(fd.fd, LOCK_EX | LOCK_NB) != 0) continue;                         // a write in progress
    if (::unlink(entry.path().c_str()) == 0)
      ++removed;
    else if (errno != ENOENT)
      fail(entry.path(), "remove stale temporary file");
  }
  return removed;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view content, unsigned mode) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  try {
    remove_stale_temporaries(dir, path.filename().string());
  } catch (const FileError&) {
    // Tidying is not the job: a folder the write cannot use fails below, by name.
  }
  if (!write_and_rename(dir, path, content, mode) && !write_and_rename(dir, path, content, mode))
    throw FileError(path.string() + ": the temporary file was removed twice before the rename");
  // The rename is durable only once the folder entry is on disk.
  Fd d{::open(dir.c_str(), O_RDONLY | O_DIRECTORY)};
  if (d.fd < 0 || ::fsync(d.fd) != 0) fail(dir, "fsync folder");
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    errno = errno ? errno : ENOENT;
    fail(path, "open");
  }
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) fail(path, "read");
  return s.str();
}

}  // namespace rotahrs::storage
