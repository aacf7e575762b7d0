// The NMEA 0183 output (docs/nmea.md): the pure formatter byte for byte
// against sentences whose checksums were computed by hand (the XOR of the
// characters between '$' and '*', worked outside this code) and against
// published examples; then the sink's two transports on this machine only: a
// UDP socket on loopback and a pseudo-terminal pair (posix_openpt).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/frames.hpp"
#include "daemon/config.hpp"
#include "daemon/nmea.hpp"
#include "daemon/nmea_sink.hpp"
#include "tests/daemon/loopback_port.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

// 12:34:56.789 UTC on 2026-12-16, ns since 1970.
constexpr std::int64_t kUtcNs = 1797424496789000000;

// A navigating record of the vehicle at (pitch, roll, heading), at rest.
NavOutput record(double pitch_deg, double roll_deg, double heading_deg) {
  NavOutput o;
  o.state = NavState::kNavigating;
  o.flags.aligned = true;
  o.pitch_deg = pitch_deg;
  o.roll_deg = roll_deg;
  o.heading_deg = heading_deg;
  const Quat q(dcm_from_attitude({pitch_deg, roll_deg, heading_deg}));
  o.q_d_n = {q.w(), q.x(), q.y(), q.z()};
  o.sigma_deg = {0.05, 0.06, 0.2};  // pitch, roll, heading
  return o;
}

}  // namespace

TEST(NmeaFormat, ChecksumOfPublishedExamples) {
  // NovAtel OEM7 PASHR documentation and gpsd's HDT comment, checksums as printed there.
  EXPECT_EQ(nmea_checksum("PASHR,163029.000,158.09,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1"), 0x3B);
  EXPECT_EQ(nmea_checksum("HEHDT,341.8,T"), 0x21);
  EXPECT_EQ(nmea_sentence("HEHDT,341.8,T"), "$HEHDT,341.8,T*21\r\n");
}

TEST(NmeaFormat, NavigatingEpochIsPashrHdtRotByteForByte) {
  const NavOutput o = record(2.0, -1.0, 30.0);
  EXPECT_EQ(format_nmea_epoch(o, kUtcNs, "IN"),
            "$PASHR,123456.789,30.00,T,-1.00,+2.00,+0.00,0.060,0.050,0.200,0,4*09\r\n"
            "$INHDT,30.00,T*26\r\n"
            "$INROT,0.00,A*11\r\n");
}

TEST(NmeaFormat, RateOfTurnIsAboutTheLocalVerticalInDegPerMinuteStarboardPositive) {
  // Level, turning counter-clockwise seen from above at 0.01 rad/s: bow to port, -34.38 deg/min.
  NavOutput level = record(0.0, 0.0, 0.0);
  level.w_nd_d_rad_s = {0.0, 0.0, 0.01};
  EXPECT_NEAR(rate_of_turn_deg_min(level), -0.01 * kRadToDeg * 60.0, 1e-9);
  // Pitched up 60 deg, the same body rate about the vehicle's z: half of it is about the vertical.
  NavOutput pitched = record(60.0, 0.0, 0.0);
  pitched.w_nd_d_rad_s = {0.0, 0.0, 0.01};
  EXPECT_NEAR(rate_of_turn_deg_min(pitched), -0.5 * 0.01 * kRadToDeg * 60.0, 1e-9);
  EXPECT_NE(format_nmea_epoch(pitched, kUtcNs, "IN").find("$INROT,-17.19,A*02\r\n"), std::string::npos);
  // Pitched up 90 deg, a rate about the vehicle's forward axis (now up) is a pure turn.
  NavOutput nose_up = record(90.0, 0.0, 0.0);
  nose_up.w_nd_d_rad_s = {0.0, 0.01, 0.0};
  EXPECT_NEAR(rate_of_turn_deg_min(nose_up), -0.01 * kRadToDeg * 60.0, 1e-9);
}

TEST(NmeaFormat, TalkerRoundingAndSignsOfZero) {
  // 359.996 deg rounds to 0.00, never 360.00; -0.004 deg is +0.00, never -0.00.
  NavOutput o = record(-0.001, -0.004, 359.996);
  o.w_nd_d_rad_s = {0.0, 0.0, -0.01};  // clockwise: bow to starboard, +34.38 deg/min
  EXPECT_EQ(format_nmea_epoch(o, kUtcNs - kUtcNs % 86'400'000'000'000 + 86'399'999'000'000, "HE"),
            "$PASHR,235959.999,0.00,T,+0.00,+0.00,+0.00,0.060,0.050,0.200,0,4*36\r\n"
            "$HEHDT,0.00,T*1F\r\n"
            "$HEROT,34.38,A*27\r\n");
}

TEST(NmeaFormat, UnknownHeadingHasNoHdtAndNullHeadingFields) {
  NavOutput o = record(2.0, -1.0, 30.0);
  o.flags.heading_known = false;
  o.sigma_deg[2] = 180.0;
  EXPECT_FALSE(nmea_validity(o).heading);
  EXPECT_TRUE(nmea_validity(o).attitude);
  EXPECT_EQ(format_nmea_epoch(o, kUtcNs - kUtcNs % 86'400'000'000'000, "IN"),
            "$PASHR,000000.000,,T,-1.00,+2.00,+0.00,0.060,0.050,,0,2*0F\r\n"
            "$INROT,0.00,A*11\r\n");
  // A heading 1-sigma of 180 deg alone (heading_known still set) is no heading either.
  NavOutput wide = record(2.0, -1.0, 30.0);
  wide.sigma_deg[2] = 180.0;
  EXPECT_EQ(format_nmea_epoch(wide, kUtcNs, "IN").find("HDT"), std::string::npos);
}

TEST(NmeaFormat, InvalidAttitudeIsOnlyAnInvalidRot) {
  NavOutput aligning = record(2.0, -1.0, 30.0);
  aligning.state = NavState::kAligning;
  NavOutput table_unknown = record(2.0, -1.0, 30.0);
  table_unknown.flags.table_unknown = true;
  NavOutput sigma = record(2.0, -1.0, 30.0);
  sigma.sigma_deg[0] = 180.0;
  NavOutput waiting = record(2.0, -1.0, 30.0);
  waiting.state = NavState::kWaiting;
  for (const NavOutput& o : {aligning, table_unknown, sigma, waiting}) {
    EXPECT_FALSE(nmea_validity(o).attitude);
    EXPECT_EQ(format_nmea_epoch(o, kUtcNs, "IN"), "$INROT,,V*18\r\n");
  }
}

TEST(NmeaFormat, DegradedQualityFlags) {
  EXPECT_EQ(nmea_quality(record(2.0, -1.0, 30.0)), NmeaQuality::kFull);
  NavOutput fixed = record(2.0, -1.0, 30.0);
  fixed.flags.rotation_active = false;
  EXPECT_EQ(nmea_quality(fixed), NmeaQuality::kDegraded);
  NavOutput gap = record(2.0, -1.0, 30.0);
  gap.flags.imu_gap = true;
  EXPECT_EQ(nmea_quality(gap), NmeaQuality::kDegraded);
  EXPECT_NE(format_nmea_epoch(gap, kUtcNs, "IN").find(",0,2*"), std::string::npos);
}

TEST(NmeaFormat, LongestEpochFitsTheSerialBudget) {
  NavOutput o = record(-89.99, -179.99, 359.99);
  o.sigma_deg = {179.999, 179.999, 179.999};
  o.w_nd_d_rad_s = {0.0, 0.0, 30.0};  // beyond any gyro range
  const std::string epoch = format_nmea_epoch(o, kUtcNs, "IN");
  EXPECT_LE(epoch.size(), static_cast<std::size_t>(kNmeaSerialEpochBytes)) << epoch;
  // NMEA 0183: at most 82 characters per sentence, '$' to '\n'.
  for (std::size_t at = 0, nl; (nl = epoch.find('\n', at)) != std::string::npos; at = nl + 1)
    EXPECT_LE(nl + 1 - at, 82u) << epoch.substr(at, nl + 1 - at);
}

// ---------------------------------------------------------------- transports

namespace {

NmeaSettings settings_at(double rate_hz) {
  NmeaSettings s;
  s.rate_hz = rate_hz;
  return s;
}

// Feeds records at 200 Hz of record time for `seconds` from t0_s; the next t0_s.
double feed(NmeaSink& sink, const NavOutput& base, double seconds, double t0_s = 1.0) {
  DaemonStatus st;
  NavOutput o = base;
  const int n = static_cast<int>(std::lround(seconds * 200.0));
  for (int i = 0; i < n; ++i) {
    o.t_ns = std::llround(t0_s * 1e9) + static_cast<std::int64_t>(i) * 5'000'000;
    sink.on_output(o, st);
  }
  return t0_s + seconds;
}

// Everything readable on fd until nothing came for timeout_ms.
std::string read_all(int fd, int timeout_ms) {
  std::string got;
  char buf[4096];
  for (pollfd p{fd, POLLIN, 0}; ::poll(&p, 1, timeout_ms) > 0;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  return got;
}

}  // namespace

TEST(NmeaSink, UdpDatagramPerEpochAtTheConfiguredRate) {
  // A receiver on a kernel-chosen loopback port.
  const int rx = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(rx, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(rx, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const std::string address = "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));

  NmeaSettings s = settings_at(10.0);
  s.udp_address = address;
  NmeaSink sink(s);
  feed(sink, record(2.0, -1.0, 30.0), 1.0);  // 1 s of records at 10 Hz: 10 epochs
  EXPECT_EQ(sink.counts().sent, 10u);
  EXPECT_EQ(sink.counts().dropped + sink.counts().errors, 0u);
  int datagrams = 0;
  char buf[512];
  for (pollfd p{rx, POLLIN, 0}; ::poll(&p, 1, 200) > 0; ++datagrams) {
    const ssize_t n = ::recv(rx, buf, sizeof buf, 0);
    ASSERT_GT(n, 0);
    const std::string d(buf, static_cast<std::size_t>(n));
    EXPECT_EQ(d.rfind("$PASHR,", 0), 0u) << d;
    EXPECT_NE(d.find("\r\n$INHDT,30.00,T*26\r\n$INROT,0.00,A*11\r\n"), std::string::npos) << d;
  }
  EXPECT_EQ(datagrams, 10);
  ::close(rx);
}

TEST(NmeaSink, UdpWithoutAListenerCountsErrorsAndNeverThrows) {
  // Nobody listens on the port, so ICMP refuses and the next send says so.
  NmeaSettings s = settings_at(50.0);
  s.udp_address = "127.0.0.1:" + std::to_string(free_loopback_port(SOCK_DGRAM));
  NmeaSink sink(s);
  feed(sink, record(2.0, -1.0, 30.0), 1.0);
  EXPECT_EQ(sink.counts().sent + sink.counts().dropped + sink.counts().errors, 50u);
  EXPECT_GT(sink.counts().errors, 0u) << "ECONNREFUSED from the previous datagram";
}

TEST(NmeaSink, SerialOnAPseudoTerminalPairRawAndNonBlocking) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);

  NmeaSettings s = settings_at(5.0);
  s.serial_device = slave;
  s.serial_baud = 4800;
  NmeaSink sink(s);
  NavOutput o = record(2.0, -1.0, 30.0);
  o.flags.heading_known = false;
  o.sigma_deg[2] = 180.0;
  double t_s = feed(sink, o, 1.0);  // 5 epochs of PASHR + ROT
  EXPECT_EQ(sink.counts().sent, 5u);
  const std::string one = format_nmea_epoch(o, 0, "IN");  // every epoch has this length
  const std::string rot = "$INROT,0.00,A*11\r\n";
  std::string got = read_all(master, 300);
  // Raw mode: "\r\n" exactly as written, no output processing.
  ASSERT_EQ(got.size(), 5 * one.size()) << got;
  for (std::size_t at = 0; at < got.size(); at += one.size()) {
    EXPECT_EQ(got.compare(at, 7, "$PASHR,"), 0) << got;
    EXPECT_EQ(got.substr(at + one.size() - rot.size(), rot.size()), rot);
  }

  // Nobody reads the master: the pty buffer fills, epochs are dropped and
  // counted, the sink never blocks and never cuts a sentence.
  t_s = feed(sink, o, 2000.0, t_s);  // 10,000 epochs of about 90 bytes: far beyond a pty buffer
  EXPECT_GT(sink.counts().dropped, 0u);
  EXPECT_EQ(sink.counts().errors, 0u);
  got = read_all(master, 100);
  ASSERT_FALSE(got.empty());
  // The tail of an epoch the full buffer cut off goes out first, then whole epochs.
  feed(sink, o, 1.0, t_s);
  got += read_all(master, 300);
  EXPECT_EQ(got.size() % one.size(), 0u) << "whole epochs only";
  for (std::size_t at = 0; at + one.size() <= got.size(); at += one.size())
    EXPECT_EQ(got.compare(at, 7, "$PASHR,"), 0) << "epoch " << at / one.size();
  ::close(master);
}

TEST(NmeaSink, BadTransportsNameTheirKey) {
  NmeaSettings s = settings_at(10.0);
  s.serial_device = "/nonexistent/ttyNMEA";
  try {
    NmeaSink sink(s);
    FAIL() << "expected a throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nmea.serial_device"), std::string::npos) << e.what();
  }
  s.serial_device = "/dev/null";  // not a tty
  EXPECT_THROW(NmeaSink{s}, std::runtime_error);
}

// The estimator wakes housekeeping only for a record at or after
// next_record_due_ns() (daemon/backends.hpp): exactly the records that
// become epochs, or a subscriber would wait for the housekeeping period.
TEST(NmeaSink, TheDueRecordTimeIsTheNextEpochs) {
  class Counting : public NmeaTransport {
   public:
    explicit Counting(int& sent) : sent_(sent) {}
    Result send(const std::string&) override {
      ++sent_;
      return Result::kSent;
    }
    const std::string& name() const override { return name_; }
    const std::string& last_error() const override { return name_; }

   private:
    int& sent_;
    std::string name_ = "counting";
  };
  int sent = 0;
  std::vector<std::unique_ptr<NmeaTransport>> transports;
  transports.push_back(std::make_unique<Counting>(sent));
  NmeaSink sink(settings_at(10.0), std::move(transports));
  DaemonStatus st;
  NavOutput o = record(2.0, -1.0, 30.0);
  int epochs = 0;
  for (int i = 0; i < 1000; ++i) {  // 1 s at 1 kHz, with a 2 s gap halfway
    o.t_ns = 1'000'000'000 + static_cast<std::int64_t>(i) * 1'000'000 + (i >= 500 ? 2'000'000'000 : 0);
    const bool due = o.t_ns >= sink.next_record_due_ns();
    const int before = sent;
    sink.on_output(o, st);
    EXPECT_EQ(sent - before, due ? 1 : 0) << "record " << i;
    epochs += due ? 1 : 0;
  }
  EXPECT_EQ(epochs, 10);
}
