// Issue 12, defect 6: a flood of commands must not deny service to the other
// clients. The per-client token bucket and the queue's bound (pure, with the
// time given), then the daemon's DDS sink on loopback DDS with a flooding
// client and an operator whose every command must still be answered.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "daemon/command_queue.hpp"
#include "daemon/dds_sink.hpp"
#include "ipc/dds.hpp"
#include "tests/support/isolation.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;
using namespace std::chrono_literals;

namespace {
constexpr std::int64_t kSecond = 1'000'000'000;
}

TEST(CommandRateLimiter, EachClientHasItsBurstThenItsRate) {
  CommandLimits limits;
  limits.rate_per_s = 2.0;
  limits.burst = 10.0;
  CommandRateLimiter limiter(limits);
  int flood = 0;
  for (int i = 0; i < 1000; ++i) flood += limiter.admit("flood", 0);  // all at once
  EXPECT_EQ(flood, 10) << "the burst, then nothing";
  EXPECT_TRUE(limiter.admit("operator", 0)) << "another client is not charged for the flood";
  // One second later: two more for the flooder, whatever it tries.
  flood = 0;
  for (int i = 0; i < 1000; ++i) flood += limiter.admit("flood", kSecond);
  EXPECT_EQ(flood, 2);
  // A clock going back refills nothing and drains nothing.
  EXPECT_FALSE(limiter.admit("flood", 0));
  EXPECT_TRUE(limiter.admit("operator", 0));
}

TEST(CommandRateLimiter, RemembersABoundedNumberOfClients) {
  CommandLimits limits;
  limits.max_clients = 4;
  limits.burst = 1.0;
  limits.rate_per_s = 0.001;
  CommandRateLimiter limiter(limits);
  // std::to_string appended, not "c" + ...: gcc 12's -Wrestrict misfires on
  // that operator+ (GCC bug 105329).
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(limiter.admit(std::string(1, 'c').append(std::to_string(i)), i)) << i;
  EXPECT_EQ(limiter.clients(), 4U);
  EXPECT_FALSE(limiter.admit("c99", 100)) << "the latest is remembered, its bucket empty";
  EXPECT_TRUE(limiter.admit("c0", 101)) << "the longest quiet one was forgotten: back with a full bucket";
}

TEST(CommandQueue, IsBoundedAndCountsDrops) {
  CommandLimits limits;
  limits.queue_capacity = 3;
  limits.burst = 2.0;
  CommandQueue queue(limits);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(queue.post({}));
  EXPECT_FALSE(queue.post({})) << "full: the source answers it as rejected";
  EXPECT_TRUE(queue.admit("a", 0));
  EXPECT_TRUE(queue.admit("a", 0));
  EXPECT_FALSE(queue.admit("a", 0));
  DaemonStatus st;
  EXPECT_EQ(queue.take(st).size(), 3U);
  EXPECT_EQ(st.counters.commands_dropped, 1U);
  EXPECT_TRUE(queue.post({})) << "room again once housekeeping took them";
}

// The daemon's command path as it runs: DdsSink::on_tick every housekeeping
// period on its own participant, a flooding client sending as fast as it can,
// and an operator sending set-heading commands one after another, each
// waiting for its reply, on a DDS domain claimed for this test (tests/support/isolation.hpp).
TEST(CommandFlood, AFloodingClientDeniesNoOtherClientItsReplies) {
  const rotahrs::test::DdsDomain domain;
  OutputSettings o;
  o.dds_domain = domain.id();
  o.ros_imu_topic = "/rotahrs_flood_" + std::to_string(::getpid()) + "/imu";
  const ipc::DdsSettings dds = dds_settings(o);
  CommandQueue queue;
  DdsSink sink(o, queue, 1);

  std::atomic<bool> stop{false};  // the operator is done
  std::atomic<bool> stop_housekeeping{false};
  std::atomic<int> headings_applied{0};
  DaemonStatus final_status;
  std::thread housekeeping([&] {
    DaemonStatus st;
    st.state = DaemonState::kNavigating;
    while (!stop_housekeeping) {
      sink.on_tick(st);
      for (const DaemonCommand& c : queue.take(st))
        if (c.kind == DaemonCommand::Kind::kSetHeading) ++headings_applied;
      std::this_thread::sleep_for(50ms);
    }
    final_status = st;
  });

  constexpr int kFloodMin = 2000;
  std::atomic<int> flood_sent{0};
  std::thread flooder([&] {
    try {
      ipc::DdsNode node(dds);
      ipc::DdsCommandClient client(node, "flooder");
      client.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(10));
      // Up to about 5000 a second (15 times what the sink takes), until the
      // operator is done and at least kFloodMin were sent: a count, not a
      // rate, so a slow (sanitized, loaded) machine floods for longer rather
      // than less. Bounded in count and time whatever happens.
      const auto start = std::chrono::steady_clock::now();
      for (int i = 1;
           i < 150'000 && (!stop || flood_sent < kFloodMin) && std::chrono::steady_clock::now() - start < 30s; ++i) {
        client.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(1));
        ++flood_sent;
        if (i % 5 == 0) std::this_thread::sleep_for(1ms);
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << "flooder: " << e.what();
    }
  });

  const auto t0 = std::chrono::steady_clock::now();
  int answered = 0, accepted = 0;
  constexpr int kOperatorCommands = 10;
  try {
    ipc::DdsNode node(dds);
    ipc::DdsCommandClient op(node, "operator");
    while (flood_sent < 100 && std::chrono::steady_clock::now() - t0 < 20s) std::this_thread::sleep_for(5ms);
    for (int i = 0; i < kOperatorCommands; ++i) {
      const std::uint64_t id = op.send(ipc::CommandKind::kSetHeading, 10.0 * i, DDS_SECS(10));
      const auto reply = op.wait_reply(id, DDS_SECS(5));
      answered += reply.has_value();
      accepted += reply && reply->accepted;
      if (reply && !reply->accepted) ADD_FAILURE() << "operator command " << i << " rejected: " << reply->reason;
    }
  } catch (const std::exception& e) {
    ADD_FAILURE() << "operator: " << e.what();
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int flood_during_operator = flood_sent.load();
  stop = true;
  flooder.join();
  const auto flood_end = std::chrono::steady_clock::now();
  // The housekeeping drains what the flood left queued, then stops.
  std::this_thread::sleep_for(150ms);
  stop_housekeeping = true;
  housekeeping.join();

  const double flood_s = std::chrono::duration<double>(flood_end - t0).count();
  std::printf(
      "flood: %d commands sent (%d while the operator worked), %llu dropped; operator: %d/%d answered in "
      "%.2f s\n",
      flood_sent.load(), flood_during_operator, static_cast<unsigned long long>(final_status.counters.commands_dropped),
      answered, kOperatorCommands, elapsed_s);
  EXPECT_EQ(answered, kOperatorCommands) << "every operator command answered under the flood";
  EXPECT_EQ(accepted, kOperatorCommands);
  EXPECT_EQ(headings_applied.load(), kOperatorCommands);
  EXPECT_GE(flood_sent.load(), kFloodMin) << "a flood, not a trickle (the loop's 30 s bound ended it)";
  EXPECT_GE(flood_during_operator, 100) << "the operator started only once the flood was on (not its 20 s bound)";
  EXPECT_GT(final_status.counters.commands_dropped, 0U) << "the flood was cut, and counted";
  // The flooder got at most its burst and its rate; the rest were dropped.
  const CommandLimits limits;
  const double flood_accepted_max = limits.burst + limits.rate_per_s * (flood_s + 1.0);
  EXPECT_LE(static_cast<double>(final_status.counters.commands_accepted), kOperatorCommands + flood_accepted_max);
}

TEST(CommandAllowList, ParsesTheConfiguredList) {
  EXPECT_TRUE(parse_command_clients("").empty());
  EXPECT_EQ(parse_command_clients("ops"), std::vector<std::string>{"ops"});
  EXPECT_EQ(parse_command_clients(" ops , console,,  "), (std::vector<std::string>{"ops", "console"}));
}

// Issue 18, with security off: outputs.command_clients lets only the listed
// client_ids command; the others are answered "refused" and change nothing.
// On a claimed domain (plain loopback).
TEST(CommandAllowList, OnlyListedClientsCommand) {
  const rotahrs::test::DdsDomain domain;
  OutputSettings o;
  o.dds_domain = domain.id();
  o.ros_imu_topic = "/rotahrs_allow_" + std::to_string(::getpid()) + "/imu";
  o.command_clients = "ops, console";
  const ipc::DdsSettings dds = dds_settings(o);
  CommandQueue queue;
  DdsSink sink(o, queue, 1);
  std::atomic<bool> stop{false};
  std::atomic<int> parks{0};
  DaemonStatus final_status;
  std::thread housekeeping([&] {
    DaemonStatus st;
    st.state = DaemonState::kNavigating;
    const auto end = std::chrono::steady_clock::now() + 25s;
    while (!stop && std::chrono::steady_clock::now() < end) {
      sink.on_tick(st);
      for (const DaemonCommand& c : queue.take(st)) parks += c.kind == DaemonCommand::Kind::kPark;
      std::this_thread::sleep_for(20ms);
    }
    final_status = st;
  });
  ipc::DdsNode node(dds);
  ipc::DdsCommandClient intruder(node, "intruder");
  for (int i = 0; i < 3; ++i) {
    const auto reply = intruder.wait_reply(intruder.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(10)), DDS_SECS(5));
    ASSERT_TRUE(reply.has_value());
    EXPECT_FALSE(reply->accepted);
    EXPECT_EQ(reply->reason, "refused: client 'intruder' is not in outputs.command_clients");
  }
  ipc::DdsCommandClient ops(node, "ops");
  const auto reply = ops.wait_reply(ops.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(10)), DDS_SECS(5));
  ASSERT_TRUE(reply.has_value());
  EXPECT_TRUE(reply->accepted) << reply->reason;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (parks == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  stop = true;
  housekeeping.join();
  EXPECT_EQ(parks.load(), 1) << "only the listed client's park reached the daemon";
  EXPECT_EQ(final_status.counters.commands_rejected, 3U);
}
