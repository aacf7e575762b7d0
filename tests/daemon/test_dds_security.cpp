// Issue 18: DDS Security on loopback. The daemon's DDS sink runs on its own
// secure domain instance (outputs.dds_config, a file written by `security
// init`); each client is a further domain instance of this process on the
// same wire domain (ExternalDomainId: the domain claimed for the test
// process, tests/support/isolation.hpp), with its own identity, so every
// exchange below passes the authentication handshake and both sides' access
// control exactly as between processes. Each test makes its own CAs, and no
// other test, run or live daemon shares the wire domain (a plain daemon on a
// shared one would be taken for a security hole). The clients' ids 61-64 are
// local domain instances of this process only (distinct from the daemon's,
// which is the wire id itself): ExternalDomainId puts them all on the wire id.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "daemon/command_queue.hpp"
#include "daemon/dds_sink.hpp"
#include "ipc/dds.hpp"
#include "ipc/security.hpp"
#include "tests/support/isolation.hpp"
#include "tests/support/scratch_dir.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace sec = ipc::security;

namespace {

// The wire domain: claimed once per test process (ctest runs one test a
// process), held until it exits.
int wire_domain() {
  static const rotahrs::test::DdsDomain claim;
  return claim.id();
}
constexpr double kTruePitchDeg = 1.25;  // what the sink is fed, so what a reader must see

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

fs::path make_dir(const char* tag) { return rotahrs::testing::scratch_dir(std::string("sec-") + tag); }

fs::path init_dir(const char* tag) {
  const fs::path dir = make_dir(tag);
  sec::InitOptions o;
  o.dir = dir / "sec";
  sec::init(o);
  return o.dir;
}

std::string plain_loopback_config() { return sec::loopback_config(wire_domain()); }

ipc::DdsSettings client_settings(const fs::path& dir, const std::string& name, int domain) {
  ipc::DdsSettings s;
  s.domain_id = static_cast<dds_domainid_t>(domain);
  s.config_xml = sec::cyclone_config(dir, name, wire_domain());
  return s;
}

// The daemon's DDS side as rotahrsd runs it: records at 50 Hz into the sink,
// its housekeeping tick, the command queue drained; bounded by `run_for`.
class SecureDaemon {
 public:
  SecureDaemon(const fs::path& dir, std::chrono::seconds run_for) {
    const fs::path config = dir / "daemon-test.xml";
    write(config, sec::cyclone_config(dir, "daemon", wire_domain()));
    OutputSettings o;
    o.dds_domain = wire_domain();
    o.dds_config = config.string();
    o.attitude_rate_hz = 50.0;
    sink_ = std::make_unique<DdsSink>(o, queue_, 1);
    thread_ = std::thread([this, run_for] {
      DaemonStatus st;
      st.state = DaemonState::kNavigating;
      NavOutput out;
      out.state = NavState::kNavigating;
      out.pitch_deg = kTruePitchDeg;
      const auto end = std::chrono::steady_clock::now() + run_for;
      while (!stop_ && std::chrono::steady_clock::now() < end) {
        out.t_ns += 20'000'000;
        sink_->on_output(out, st);
        sink_->on_tick(st);
        commands_taken_ += static_cast<int>(queue_.take(st).size());
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  ~SecureDaemon() {
    stop_ = true;
    thread_.join();
  }
  int commands_taken() const { return commands_taken_; }

 private:
  CommandQueue queue_;
  std::unique_ptr<DdsSink> sink_;
  std::atomic<bool> stop_{false};
  std::atomic<int> commands_taken_{0};
  std::thread thread_;
};

// Attitude samples a node receives within `window` (at most `enough`).
std::vector<rotahrs_dds_Attitude> attitudes(ipc::DdsNode& node, std::chrono::milliseconds window, std::size_t enough) {
  ipc::DdsSubscriber sub(node, ipc::Topic::kAttitude);
  std::vector<rotahrs_dds_Attitude> got;
  const auto end = std::chrono::steady_clock::now() + window;
  while (got.size() < enough && std::chrono::steady_clock::now() < end) {
    sub.wait(DDS_MSECS(100));
    for (const auto& a : sub.take<rotahrs_dds_Attitude>()) got.push_back(a);
  }
  return got;
}

}  // namespace

TEST(DdsSecurity, ReaderRoleReceivesAttitudeButCannotCommand) {
  const fs::path dir = init_dir("reader");
  SecureDaemon daemon(dir, 25s);
  ipc::DdsNode reader(client_settings(dir, "reader", 61));
  const auto got = attitudes(reader, 15s, 5);
  ASSERT_GE(got.size(), 5U) << "a reader-role client receives the attitude";
  EXPECT_NEAR(got.back().pitch_rad * 180.0 / M_PI, kTruePitchDeg, 1e-9);
  // Its permissions grant no publication on rotahrs/command: Cyclone refuses
  // the writer, so no command of it can leave the process.
  try {
    ipc::DdsCommandClient client(reader, "reader");
    client.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(3));
    ADD_FAILURE() << "a reader-role client could send a command";
  } catch (const ipc::DdsError& e) {
    std::printf("reader-role command refused: %s\n", e.what());
  }
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(daemon.commands_taken(), 0) << "the daemon never saw a command";
}

TEST(DdsSecurity, CommanderRoleCommandIsAnswered) {
  const fs::path dir = init_dir("commander");
  SecureDaemon daemon(dir, 25s);
  ipc::DdsNode commander(client_settings(dir, "commander", 64));
  ipc::DdsCommandClient client(commander, "commander");
  const std::uint64_t id = client.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(15));
  const auto reply = client.wait_reply(id, DDS_SECS(5));
  ASSERT_TRUE(reply.has_value()) << "a commander-role command is answered";
  EXPECT_TRUE(reply->accepted) << reply->reason;
  EXPECT_EQ(reply->state_after, static_cast<std::uint64_t>(ROTAHRS_STATE_PARKED));
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (daemon.commands_taken() == 0 && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(20ms);
  EXPECT_EQ(daemon.commands_taken(), 1);
}

TEST(DdsSecurity, UnauthenticatedParticipantGetsNothingAndCannotCommand) {
  const fs::path dir = init_dir("plain");
  SecureDaemon daemon(dir, 25s);
  ipc::DdsSettings plain;
  plain.domain_id = 62;
  plain.config_xml = plain_loopback_config();
  ipc::DdsNode node(plain);
  std::atomic<bool> command_matched{true};
  std::thread commander([&] {
    ipc::DdsNode cmd_node([] {
      ipc::DdsSettings s;
      s.domain_id = 63;
      s.config_xml = plain_loopback_config();
      return s;
    }());
    ipc::DdsCommandClient client(cmd_node, "intruder");
    try {
      client.send(ipc::CommandKind::kPark, 0.0, DDS_SECS(10));
    } catch (const ipc::DdsError&) {
      command_matched = false;
    }
  });
  EXPECT_EQ(attitudes(node, 10s, 1).size(), 0U) << "0 samples in 10 s without an identity";
  commander.join();
  EXPECT_FALSE(command_matched) << "the unauthenticated writer never matched the daemon's command reader";
  EXPECT_EQ(daemon.commands_taken(), 0);
}

TEST(DdsSecurity, CertificateFromAnotherCaIsRefused) {
  const fs::path dir = init_dir("ca");
  const fs::path other = init_dir("otherca");
  SecureDaemon daemon(dir, 20s);
  // Valid in itself (its own CA, signed permissions): passes its own checks,
  // and the daemon's handshake refuses it.
  EXPECT_TRUE(sec::check_dir(other, std::time(nullptr)).empty());
  ipc::DdsNode intruder(client_settings(other, "reader", 61));
  EXPECT_EQ(attitudes(intruder, 8s, 1).size(), 0U);
}

TEST(DdsSecurity, TamperedGovernanceOrPermissionsRefuseToStartNamingTheFile) {
  const fs::path dir = init_dir("tamper");
  const auto expect_refused = [&](const fs::path& file, const char* what) {
    OutputSettings o;
    o.dds_domain = wire_domain();
    o.dds_config = (dir / "daemon-test.xml").string();
    write(o.dds_config, sec::cyclone_config(dir, "daemon", wire_domain()));
    CommandQueue queue;
    try {
      DdsSink sink(o, queue, 1);
      ADD_FAILURE() << what << ": the daemon's DDS started";
    } catch (const ipc::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << what << ": " << e.what();
      std::printf("%s: %s\n", what, e.what());
    }
  };
  const std::string governance = read(dir / "governance.p7s");
  std::string modified = governance;
  modified.replace(modified.find("<data_protection_kind>ENCRYPT"), 29, "<data_protection_kind>NONE___");
  write(dir / "governance.p7s", modified);
  expect_refused(dir / "governance.p7s", "modified governance");
  write(dir / "governance.p7s", read(dir / "governance.xml"));
  expect_refused(dir / "governance.p7s", "unsigned governance");
  write(dir / "governance.p7s", governance);

  std::string perms = read(dir / "daemon_permissions.p7s");
  perms.replace(perms.find("<default>DENY"), 13, "<default>ALLO");
  write(dir / "daemon_permissions.p7s", perms);
  expect_refused(dir / "daemon_permissions.p7s", "modified permissions");
}

TEST(DdsSecurity, ExpiredCertificateIsRefusedWithItsDate) {
  const fs::path dir = init_dir("expired");
  const std::time_t now = std::time(nullptr);
  const std::time_t not_after = now - 30 * 86400;
  sec::reissue_identity(dir, "reader", now - 400 * 86400, not_after);
  std::tm tm{};
  gmtime_r(&not_after, &tm);
  char date[16];
  std::strftime(date, sizeof date, "%Y-%m-%d", &tm);
  try {
    ipc::DdsNode reader(client_settings(dir, "reader", 61));
    ADD_FAILURE() << "a participant with an expired certificate was created";
  } catch (const ipc::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find(std::string("expired on ").append(date)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("reader_cert.pem"), std::string::npos) << e.what();
  }
}

TEST(SecurityCheck, AcceptsWhatInitMadeAndNamesEachProblem) {
  const fs::path dir = init_dir("check");
  EXPECT_TRUE(sec::check_dir(dir, std::time(nullptr)).empty());
  const auto has = [](const std::vector<std::string>& problems, const std::string& text) {
    for (const auto& p : problems)
      if (p.find(text) != std::string::npos) return true;
    return false;
  };
  ASSERT_EQ(::chmod((dir / "reader_key.pem").c_str(), 0644), 0);
  auto problems = sec::check_dir(dir, std::time(nullptr));
  EXPECT_TRUE(has(problems, "reader_key.pem: private key has mode 0644, must be 0600")) << problems.size();
  ASSERT_EQ(::chmod((dir / "reader_key.pem").c_str(), 0600), 0);

  // A certificate and key of another CA dropped in: the chain fails.
  const fs::path other = init_dir("check-other");
  fs::copy_file(other / "reader_cert.pem", dir / "reader_cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(other / "reader_key.pem", dir / "reader_key.pem", fs::copy_options::overwrite_existing);
  problems = sec::check_dir(dir, std::time(nullptr));
  EXPECT_TRUE(has(problems, "reader_cert.pem: not issued by")) << (problems.empty() ? "" : problems.front());
  // The daemon's key against the commander's certificate: not a pair.
  fs::copy_file(dir / "daemon_key.pem", dir / "commander_key.pem", fs::copy_options::overwrite_existing);
  problems = sec::check_dir(dir, std::time(nullptr));
  EXPECT_TRUE(has(problems, "commander_key.pem: does not belong to"));
  // Far in the future, every certificate has expired.
  problems = sec::check_dir(dir, std::time(nullptr) + 20L * 365 * 86400);
  EXPECT_TRUE(has(problems, "identity_ca.pem: certificate expired on"));
  // ... and so has each grant, whose own validity Cyclone enforces too;
  // two hours back none has begun (init allows one hour of clock skew).
  EXPECT_TRUE(has(problems, "reader_permissions.p7s: grant expired on"));
  problems = sec::check_dir(dir, std::time(nullptr) - 2 * 3600);
  EXPECT_TRUE(has(problems, "reader_permissions.p7s: grant not valid before"));
}

// A Security section applies to its own <Domain id> only: a participant on
// another domain would run with no security at all, unannounced (review
// finding). It is refused naming both ids, and the daemon with no domain of
// its own takes the one the section is for.
TEST(DdsSecurity, ASecurityForAnotherDomainIsRefusedAndTheDaemonTakesItsDomain) {
  const fs::path dir = init_dir("domain");
  std::string xml = sec::cyclone_config(dir, "daemon", wire_domain());
  const std::size_t any = xml.find("<Domain id=\"any\">");
  ASSERT_NE(any, std::string::npos) << xml;
  xml.replace(any, 17, "<Domain id=\"49\">");
  EXPECT_EQ(sec::parse_cyclone_config(xml).domain_id, "49");
  OutputSettings o;
  o.dds_config = (dir / "daemon-49.xml").string();
  write(o.dds_config, xml);
  o.dds_domain = -1;
  EXPECT_EQ(dds_settings(o).domain_id, 49u) << "the domain the Security section is for";
  o.dds_domain = wire_domain();
  CommandQueue queue;
  try {
    DdsSink sink(o, queue, 1);
    ADD_FAILURE() << "a secure configuration for domain 49 started an insecure participant on " << wire_domain();
  } catch (const ipc::DdsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("<Domain id=\"49\">"), std::string::npos) << what;
    EXPECT_NE(what.find(std::string("domain ").append(std::to_string(wire_domain()))), std::string::npos) << what;
  }
}

// A client named like a CA, the governance or the daemon would overwrite its
// files; two clients of one name would overwrite each other.
TEST(SecurityInit, NamesThatWouldOverwriteAnotherFileAreRefused) {
  const fs::path dir = make_dir("names");
  for (const char* name : {"identity_ca", "permissions_ca", "governance", "daemon"}) {
    sec::InitOptions o;
    o.dir = dir / name;
    o.clients = {{name, sec::Role::kReader}};
    EXPECT_THROW(sec::init(o), sec::SecurityError) << name;
    EXPECT_FALSE(fs::exists(o.dir / "identity_ca.pem")) << name << ": refused before anything was written";
  }
  sec::InitOptions twice;
  twice.dir = dir / "twice";
  twice.clients = {{"ops", sec::Role::kReader}, {"ops", sec::Role::kCommander}};
  EXPECT_THROW(sec::init(twice), sec::SecurityError);
}
