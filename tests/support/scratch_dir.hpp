#pragma once
// Scratch directories for a test process, removed when the process ends:
// ctest runs each test in a process of its own, so nothing a test writes
// outlives it (issue 17: tests clean up what they create; before, every run
// left some 40 directories in /tmp). A crash skips the removal and leaves
// the directory for the post-mortem.
//
// Each is new (mkdtemp), so two runs of one test never share one, and it is
// readable by others, as the tests that run a child as `nobody` need.
#include <unistd.h>

#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace rotahrs::testing {

class ScratchDirs {
 public:
  static ScratchDirs& instance() {
    static ScratchDirs dirs;
    return dirs;
  }
  std::filesystem::path make(const std::string& tag) {
    std::string templ = (std::filesystem::temp_directory_path() / ("rotahrs-" + tag + "-XXXXXX")).string();
    if (::mkdtemp(templ.data()) == nullptr) throw std::runtime_error("mkdtemp " + templ + " failed");
    using std::filesystem::perms;
    std::filesystem::permissions(
        templ, perms::owner_all | perms::group_read | perms::group_exec | perms::others_read | perms::others_exec);
    const std::lock_guard<std::mutex> lock(mutex_);
    dirs_.emplace_back(templ);
    return templ;
  }
  ~ScratchDirs() {
    // A forked child that exits normally runs this too: only the creator removes.
    if (::getpid() != creator_) return;
    for (const std::filesystem::path& d : dirs_) {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }

 private:
  ScratchDirs() = default;
  pid_t creator_ = ::getpid();
  std::mutex mutex_;
  std::vector<std::filesystem::path> dirs_;
};

// A new directory /tmp/rotahrs-<tag>-XXXXXX, removed at the process's end.
inline std::filesystem::path scratch_dir(const std::string& tag) { return ScratchDirs::instance().make(tag); }

}  // namespace rotahrs::testing
