#include "storage/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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

}  // namespace

void write_file_atomically(const std::filesystem::path& path, std::string_view content, unsigned mode) {
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // Built by appends: gcc 12 warns falsely (-Wrestrict) on "." + string.
  std::string tmpl = dir.string();
  tmpl.append("/.").append(path.filename().string()).append(".XXXXXX");
  Fd tmp{::mkstemp(tmpl.data())};
  if (tmp.fd < 0) fail(tmpl, "create temporary file");
  const std::filesystem::path tmp_path(tmpl);
  try {
    if (::fchmod(tmp.fd, static_cast<mode_t>(mode)) != 0) fail(tmp_path, "chmod");
    std::size_t done = 0;
    while (done < content.size()) {
      const ssize_t n = ::write(tmp.fd, content.data() + done, content.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(tmp_path, "write");
      done += static_cast<std::size_t>(n);
    }
    if (::fsync(tmp.fd) != 0) fail(tmp_path, "fsync");
    if (::rename(tmp_path.c_str(), path.c_str()) != 0) fail(path, "rename into place");
  } catch (...) {
    ::unlink(tmp_path.c_str());
    throw;
  }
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
