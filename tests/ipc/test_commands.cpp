// validate_command: every rule, with the reason checked to name the problem.
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <limits>

#include "ipc/commands.hpp"
#include "ipc/dds.hpp"

namespace rotahrs::ipc {
namespace {

Command cmd(CommandKind kind, double heading_deg = 0.0) { return {"client", 1, kind, heading_deg}; }
DaemonStateView in(rotahrs_state state, rotahrs_mode mode = ROTAHRS_MODE_ROTATING) { return {state, mode}; }

void expect_rejected(const CommandVerdict& v, const std::string& mentions) {
  EXPECT_FALSE(v.accepted);
  EXPECT_NE(v.reason.find(mentions), std::string::npos) << "reason: " << v.reason;
}

TEST(ValidateCommand, AcceptsTheNormalCases) {
  for (const double h : {0.0, 90.0, 359.999}) {
    EXPECT_TRUE(validate_command(cmd(CommandKind::kSetHeading, h), in(ROTAHRS_STATE_RUNNING)).accepted) << h;
  }
  EXPECT_TRUE(validate_command(cmd(CommandKind::kSetHeading, 10), in(ROTAHRS_STATE_ALIGNING)).accepted);
  EXPECT_TRUE(validate_command(cmd(CommandKind::kStartCalibration), in(ROTAHRS_STATE_RUNNING)).accepted);
  EXPECT_TRUE(validate_command(cmd(CommandKind::kPark), in(ROTAHRS_STATE_RUNNING)).accepted);
  EXPECT_TRUE(validate_command(cmd(CommandKind::kPark), in(ROTAHRS_STATE_FAULT)).accepted)
      << "parking is the safe action";
  EXPECT_TRUE(validate_command(cmd(CommandKind::kResume), in(ROTAHRS_STATE_PARKED)).accepted);
  EXPECT_TRUE(validate_command(cmd(CommandKind::kResume), in(ROTAHRS_STATE_PARKED)).reason.empty());
}

TEST(ValidateCommand, RejectsOutOfRangeHeadings) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double h : {-0.001, 360.0, 400.0, nan, inf, -inf}) {
    expect_rejected(validate_command(cmd(CommandKind::kSetHeading, h), in(ROTAHRS_STATE_RUNNING)), "heading_deg");
  }
}

TEST(ValidateCommand, RejectsCommandsInTheWrongState) {
  expect_rejected(validate_command(cmd(CommandKind::kResume), in(ROTAHRS_STATE_RUNNING)), "daemon is running");
  expect_rejected(validate_command(cmd(CommandKind::kPark), in(ROTAHRS_STATE_PARKED)), "already parked");
  expect_rejected(validate_command(cmd(CommandKind::kPark), in(ROTAHRS_STATE_STARTING)), "starting");
  expect_rejected(validate_command(cmd(CommandKind::kSetHeading, 5), in(ROTAHRS_STATE_CALIBRATING)), "calibrating");
  expect_rejected(validate_command(cmd(CommandKind::kSetHeading, 5), in(ROTAHRS_STATE_FAULT)), "fault");
  expect_rejected(validate_command(cmd(CommandKind::kStartCalibration), in(ROTAHRS_STATE_CALIBRATING)), "calibrating");
  // Issue 12: parked (parking or parked after a park command) means parked until resume.
  expect_rejected(validate_command(cmd(CommandKind::kStartCalibration), in(ROTAHRS_STATE_PARKED)),
                  "parked until resume; send resume first");
  expect_rejected(validate_command(cmd(CommandKind::kStartCalibration), in(ROTAHRS_STATE_RUNNING, ROTAHRS_MODE_FIXED)),
                  "rotating");
  expect_rejected(validate_command(cmd(CommandKind::kResume), in(static_cast<rotahrs_state>(7))), "unknown");
}

// Gyrocompassing needs the table rotating and the vehicle at rest; a
// configuration that cannot do it is named.
TEST(ValidateCommand, GyrocompassOnlyAtRestWithTheTableRotating) {
  const auto at = [](rotahrs_state s, double rate_deg_s, rotahrs_mode mode = ROTAHRS_MODE_ROTATING,
                     const char* unavailable = nullptr) {
    return DaemonStateView{s, mode, rate_deg_s, unavailable};
  };
  const Command g = cmd(CommandKind::kGyrocompass);
  EXPECT_TRUE(validate_command(g, at(ROTAHRS_STATE_RUNNING, 0.09)).accepted);
  EXPECT_TRUE(validate_command(g, at(ROTAHRS_STATE_ALIGNING, 0.0)).accepted);
  EXPECT_TRUE(validate_command(g, at(ROTAHRS_STATE_RUNNING, kGyrocompassMaxRateDegS)).accepted);
  // A moored vehicle swinging +-15 deg at 0.1 Hz peaks at 9.4 deg/s.
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_RUNNING, 9.42)),
                  "gyrocompass: the vehicle turns at 9.42 deg/s; it must be at rest (<= 0.5 deg/s)");
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_RUNNING, 0.51)), "must be at rest");
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_RUNNING, std::numeric_limits<double>::quiet_NaN())),
                  "must be at rest");  // no record yet: nothing says it is still
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_PARKED, 0.0)), "parked until resume");
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_CALIBRATING, 0.0)), "needs state aligning or running");
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_RUNNING, 0.0, ROTAHRS_MODE_FIXED)), "rotating table mode");
  expect_rejected(validate_command(g, at(ROTAHRS_STATE_RUNNING, 0.0, ROTAHRS_MODE_ROTATING, "no cycles")),
                  "gyrocompass: no cycles");
  EXPECT_STREQ(to_string(CommandKind::kGyrocompass), "gyrocompass");
}

TEST(ValidateCommand, RejectsMalformedRequestsBeforeAnythingElse) {
  Command c = cmd(CommandKind::kSetHeading, 999);  // also out of range: malformed wins
  c.request_id = 0;
  expect_rejected(validate_command(c, in(ROTAHRS_STATE_RUNNING)), "malformed: request_id");
  c = cmd(CommandKind::kPark);
  c.client_id.clear();
  expect_rejected(validate_command(c, in(ROTAHRS_STATE_RUNNING)), "malformed: client_id");
  c.client_id = std::string(kMaxClientIdLength + 1, 'x');
  expect_rejected(validate_command(c, in(ROTAHRS_STATE_RUNNING)), "malformed: client_id");
  expect_rejected(validate_command(cmd(static_cast<CommandKind>(5)), in(ROTAHRS_STATE_RUNNING)),
                  "malformed: unknown command kind 5");
}

// Found by fuzz_command: a kind off the wire outside the IDL enum was read
// through the C enum type (undefined behaviour, UBSan). It must reach the
// validator as the number it is, and be refused as malformed; and a client_id
// filling its whole array unterminated is cut at the array.
TEST(FromDdsCommand, KeepsAKindOutsideTheEnumAndAnUnterminatedId) {
  rotahrs_dds_Command sample{};
  std::memset(sample.client_id, 'x', sizeof sample.client_id);
  sample.request_id = 7;
  const std::uint32_t kind = 99;
  std::memcpy(&sample.kind, &kind, sizeof kind);
  const Command c = from_dds_command(sample);
  EXPECT_EQ(static_cast<std::uint32_t>(c.kind), 99U);
  EXPECT_EQ(c.client_id.size(), sizeof sample.client_id);
  expect_rejected(validate_command(c, in(ROTAHRS_STATE_RUNNING)), "malformed: client_id");
  // Built anew, not assigned: gcc 12's -Wrestrict misfires on assigning a
  // short literal over this long string (GCC bug 105329).
  const Command ok_id{std::string(1, 'x'), c.request_id, c.kind, c.heading_deg};
  expect_rejected(validate_command(ok_id, in(ROTAHRS_STATE_RUNNING)), "malformed: unknown command kind 99");
}

}  // namespace
}  // namespace rotahrs::ipc
