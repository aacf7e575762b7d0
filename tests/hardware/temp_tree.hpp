#pragma once
// A scratch directory tree for fake sysfs/dev trees and log files, removed
// at the end of the test.
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

namespace rotahrs::testing {

class TempTree {
 public:
  TempTree() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "rotahrs-hw-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    root_ = tmpl;
    // Readable by the unprivileged child of run_unprivileged().
    std::filesystem::permissions(root_, std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                                            std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                                            std::filesystem::perms::others_exec);
  }
  ~TempTree() {
    std::error_code ec;
    std::filesystem::remove_all(root_, ec);
  }
  TempTree(const TempTree&) = delete;
  TempTree& operator=(const TempTree&) = delete;

  const std::filesystem::path& root() const { return root_; }
  // Writes a file (creating directories), like a sysfs attribute.
  std::filesystem::path write(const std::filesystem::path& rel, const std::string& contents) const {
    const std::filesystem::path p = root_ / rel;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::trunc) << contents;
    return p;
  }
  std::string read(const std::filesystem::path& rel) const {
    std::ifstream in(root_ / rel);
    std::string s;
    char chunk[4096];
    while (in.read(chunk, sizeof chunk) || in.gcount() > 0) s.append(chunk, static_cast<std::size_t>(in.gcount()));
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
  }

 private:
  std::filesystem::path root_;
};

// Runs fn in a child process without root's permission override (as
// nobody when the tests run as root) and returns what fn returned, or
// "child failed" if it crashed.
inline std::string run_unprivileged(const std::function<std::string()>& fn) {
  int pipefd[2];
  if (::pipe(pipefd) != 0) return "pipe failed";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(pipefd[0]);
    std::string out;
    if (::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) {
      out = "cannot drop privileges";
    } else {
      try {
        out = fn();
      } catch (const std::exception& e) {
        out = std::string("exception: ") + e.what();
      }
    }
    [[maybe_unused]] const ssize_t n = ::write(pipefd[1], out.data(), out.size());
    ::close(pipefd[1]);
    ::_exit(0);
  }
  ::close(pipefd[1]);
  std::string out;
  char buf[512];
  for (;;) {
    const ssize_t n = ::read(pipefd[0], buf, sizeof buf);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  ::close(pipefd[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return "child failed";
  return out;
}

}  // namespace rotahrs::testing
