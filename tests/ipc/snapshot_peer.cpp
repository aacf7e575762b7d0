// The other process in the snapshot tests (a separate executable, so no test
// forks a multi-threaded process). Every mode is capped in time.
//   snapshot_peer write NAME MAX_S            writer flat out with the test pattern
//   snapshot_peer stuck NAME MAX_S            writer that dies "mid-write": seq left odd
//   snapshot_peer read NAME READS MAX_S       reader verifying every copy
//   snapshot_peer read-once NAME              one read with the C++ and the C reader
//   snapshot_peer create NAME                 one writer start, and what it said
// Prints "ready" once set up; "read" prints "reads=N torn=N busy=N other=N retries=N";
// "read-once" prints "result R", "reason WHY", "c_result R", "c_reason WHY"; "create" prints "created"
// or "error MESSAGE". The last two exist to run as another user.
#include <sys/mman.h>

#include <atomic>
#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "ipc/snapshot.hpp"
#include "tests/ipc/pattern.hpp"

namespace ipc = rotahrs::ipc;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  // 1. Arguments.
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: snapshot_peer write|stuck NAME MAX_S | read NAME READS MAX_S | read-once|create NAME\n");
    return 2;
  }
  const std::string mode = argv[1];
  const std::string name = argv[2];
  if (mode == "read-once") {
    ipc::SnapshotReader reader({.name = name});
    ipc::Snapshot s{};
    std::printf("result %s\n", ipc::to_string(reader.read(s)));
    std::printf("reason %s\n", reader.reason().c_str());
    rotahrs_reader* c = rotahrs_reader_create(name.c_str(), 0, 0);
    std::printf("c_result %s\n", rotahrs_read_result_name(rotahrs_reader_read(c, &s, nullptr)));
    std::printf("c_reason %s\n", rotahrs_reader_reason(c));
    rotahrs_reader_destroy(c);
    return 0;
  }
  if (mode == "create") {
    try {
      ipc::SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
      std::printf("created\n");
    } catch (const std::exception& e) {
      std::printf("error %s\n", e.what());
    }
    return 0;
  }
  if (argc < 4) {
    std::fprintf(stderr, "snapshot_peer %s: missing MAX_S\n", mode.c_str());
    return 2;
  }
  const auto seconds = [](const char* s) { return std::chrono::seconds(std::strtol(s, nullptr, 10)); };

  // 2. Writer modes: announce, then publish until killed or the cap.
  if (mode == "write" || mode == "stuck") {
    ipc::SnapshotWriter writer({.name = name, .mode = 0600, .group = {}});
    std::uint64_t i = 1;
    writer.publish(ipc::test::make_pattern(i++));
    if (mode == "stuck") {
      // A second, raw mapping plays the writer's half-done store of seq.
      namespace bip = boost::interprocess;
      bip::shared_memory_object shm(bip::open_only, name.c_str(), bip::read_write);
      bip::mapped_region region(shm, bip::read_write);
      auto* seq = static_cast<std::uint64_t*>(region.get_address()) + ROTAHRS_SHM_OFF_SEQ / 8;
      std::atomic_ref<std::uint64_t>(*seq).fetch_add(1);
      std::printf("ready\n");
      std::fflush(stdout);
      const auto end = Clock::now() + seconds(argv[3]);
      while (Clock::now() < end) {
        writer.heartbeat();  // alive, but never finishing the write
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      return 0;
    }
    std::printf("ready\n");
    std::fflush(stdout);
    const auto end = Clock::now() + seconds(argv[3]);
    while (Clock::now() < end) {
      for (int k = 0; k < 4096; ++k) writer.publish(ipc::test::make_pattern(i++));
    }
    return 0;
  }

  // 3. Reader mode: verify every copy, bounded in count and time.
  if (mode == "read" && argc >= 5) {
    const auto target = std::strtoull(argv[3], nullptr, 10);
    const auto end = Clock::now() + seconds(argv[4]);
    ipc::SnapshotReader reader({.name = name});
    std::printf("ready\n");
    std::fflush(stdout);
    std::uint64_t reads = 0, torn = 0, busy = 0, other = 0;
    ipc::Snapshot s{};
    while (reads < target && Clock::now() < end) {
      for (int k = 0; k < 1024 && reads < target; ++k) {
        const auto r = reader.read(s);
        if (r == ipc::ReadResult::kOk) {
          ++reads;
          if (!ipc::test::check_pattern(s)) ++torn;
        } else if (r == ipc::ReadResult::kBusy) {
          ++busy;
        } else {
          ++other;
        }
      }
    }
    std::printf("reads=%llu torn=%llu busy=%llu other=%llu retries=%llu\n", static_cast<unsigned long long>(reads),
                static_cast<unsigned long long>(torn), static_cast<unsigned long long>(busy),
                static_cast<unsigned long long>(other), static_cast<unsigned long long>(reader.retries()));
    return 0;
  }
  std::fprintf(stderr, "snapshot_peer: unknown mode '%s'\n", mode.c_str());
  return 2;
}
