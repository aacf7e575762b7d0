// Record log: round trips, the independent seed corpus, corruption with byte
// offsets and resynchronisation, rotation, and a 10-minute simulated run
// whose replay reproduces every estimate bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "estimator/ahrs.hpp"
#include "motor/scheme.hpp"
#include "record/log_format.hpp"
#include "record/log_reader.hpp"
#include "record/log_writer.hpp"
#include "sensors/error_model.hpp"
#include "sensors/sim_rig.hpp"
#include "tests/hardware/temp_tree.hpp"

using namespace rotahrs;
using namespace rotahrs::record;
using rotahrs::testing::TempTree;

namespace {

std::vector<std::uint8_t> file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<std::uint8_t> b;
  char c;
  while (in.get(c)) b.push_back(static_cast<std::uint8_t>(c));
  return b;
}

std::vector<Record> read_all(LogReader& r) {
  std::vector<Record> out;
  for (int i = 0; i < 10'000'000; ++i) {
    auto rec = r.next();
    if (!rec) break;
    out.push_back(std::move(*rec));
  }
  return out;
}

ImuSample imu(std::int64_t t_ns, double k) {
  ImuSample s;
  s.t_ns = t_ns;
  s.gyro_rad_s = Vec3(k, -2 * k, 3 * k);
  s.accel_m_s2 = Vec3(0.1 * k, 0.2, 9.8);
  s.temperature_degC = 20 + k;
  return s;
}

std::vector<std::uint8_t> log_of(const std::vector<Record>& recs, std::vector<std::size_t>* offsets = nullptr) {
  std::vector<std::uint8_t> b(kFileHeaderBytes);
  encode_file_header({}, std::span<std::uint8_t, kFileHeaderBytes>(b.data(), kFileHeaderBytes));
  for (const Record& r : recs) {
    if (offsets) offsets->push_back(b.size());
    std::vector<std::uint8_t> e(encoded_size(r));
    EXPECT_EQ(encode_record(r, e), e.size());
    b.insert(b.end(), e.begin(), e.end());
  }
  return b;
}

}  // namespace

TEST(RecordFormat, EveryRecordTypeRoundTripsBitExactly) {
  EstimateRecord est;
  est.t_ns = 42;
  est.q_b_n = Quat(0.5, -0.5, 0.5, -0.5);
  est.table = {kPi, -kPi / 2};
  est.vehicle = {0.1, -0.2, 359.9};
  ImuSample no_temp = imu(7, 0.5);
  no_temp.temperature_degC = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Record> recs = {imu(-5, 1e-300),
                                    no_temp,
                                    EncoderSample{9, {1.0, -2.0}},
                                    CommandRecord{10, 3, "set heading 90"},
                                    StateChangeRecord{11, 1, 2, "aligned"},
                                    CommandRecord{12, 4, ""},
                                    est};
  LogReader r(log_of(recs));
  const std::vector<Record> back = read_all(r);
  ASSERT_EQ(back.size(), recs.size());
  for (std::size_t i = 0; i < recs.size(); ++i) EXPECT_TRUE(bitwise_equal(back[i], recs[i])) << i;
  EXPECT_TRUE(std::isnan(std::get<ImuSample>(back[1]).temperature_degC));
  EXPECT_EQ(r.issue_count(), 0u);
  EXPECT_FALSE(bitwise_equal(recs[0], imu(-5, 2e-300)));
  // Text longer than the limit is cut, not refused.
  const CommandRecord big{1, 1, std::string(2000, 'x')};
  LogReader rb(log_of({big}));
  EXPECT_EQ(std::get<CommandRecord>(*rb.next()).argument.size(), kMaxTextBytes);
}

TEST(RecordFormat, ReadsTheIndependentlyWrittenSeed) {
  // fuzz/make_log_corpus.py writes this from the format description alone.
  LogReader r(std::vector<std::filesystem::path>{std::string(ROTAHRS_LOG_CORPUS) + "/valid.rlog"});
  const std::vector<Record> recs = read_all(r);
  ASSERT_EQ(recs.size(), 5u);
  EXPECT_EQ(r.issue_count(), 0u);
  const auto& s = std::get<ImuSample>(recs[0]);
  EXPECT_EQ(s.t_ns, 1'000'000'000);
  EXPECT_EQ(s.gyro_rad_s, Vec3(0.01, -0.02, 0.03));
  EXPECT_EQ(s.accel_m_s2, Vec3(0.1, 0.2, 9.81));
  EXPECT_EQ(s.temperature_degC, 25.5);
  const auto& e = std::get<EncoderSample>(recs[1]);
  EXPECT_EQ(e.angles.outer_z_rad, 3.141592653589793);
  EXPECT_EQ(e.angles.inner_y_rad, -1.5707963267948966);
  EXPECT_EQ(std::get<CommandRecord>(recs[2]), (CommandRecord{1'001'000'000, 7, "start"}));
  EXPECT_EQ(std::get<StateChangeRecord>(recs[3]), (StateChangeRecord{1'002'000'000, 1, 2, "aligned"}));
  const auto& est = std::get<EstimateRecord>(recs[4]);
  EXPECT_EQ(est.q_b_n.w(), 1.0);
  EXPECT_EQ(est.table.outer_z_rad, 0.5);
  EXPECT_EQ(est.vehicle.heading_deg, 359.5);
  // And the C++ encoder writes the same bytes.
  const std::vector<std::uint8_t> seed = file_bytes(std::string(ROTAHRS_LOG_CORPUS) + "/valid.rlog");
  std::vector<std::uint8_t> mine = log_of(recs);
  ASSERT_EQ(mine.size(), seed.size());
  EXPECT_TRUE(std::equal(mine.begin() + kFileHeaderBytes, mine.end(), seed.begin() + kFileHeaderBytes));
}

TEST(RecordReader, CorruptRecordIsReportedAtItsOffsetAndSkipped) {
  std::vector<Record> recs;
  for (int i = 0; i < 10; ++i) recs.push_back(imu(i, i));
  std::vector<std::size_t> at;
  std::vector<std::uint8_t> b = log_of(recs, &at);
  b[at[3] + 30] ^= 0x01;  // one bit of record 3's payload
  LogReader r(b, "run.rlog");
  const std::vector<Record> back = read_all(r);
  ASSERT_EQ(back.size(), 9u);
  EXPECT_EQ(record_time_ns(back[3]), 4);  // resumed at record 4
  ASSERT_EQ(r.issues().size(), 1u);
  EXPECT_EQ(r.issues()[0].offset, at[3]);
  EXPECT_NE(r.issues()[0].message.find("CRC mismatch"), std::string::npos);
  EXPECT_NE(r.issues()[0].message.find("next valid record at offset " + std::to_string(at[4])), std::string::npos)
      << r.issues()[0].describe();
  EXPECT_EQ(r.issues()[0].describe().rfind("run.rlog: offset " + std::to_string(at[3]) + ": ", 0), 0u);
}

TEST(RecordReader, TruncatedAndGarbledTails) {
  std::vector<Record> recs;
  for (int i = 0; i < 4; ++i) recs.push_back(imu(i, i));
  std::vector<std::size_t> at;
  std::vector<std::uint8_t> b = log_of(recs, &at);
  b.resize(b.size() - 10);  // the last record cut short, as by a power cut
  LogReader r(b);
  EXPECT_EQ(read_all(r).size(), 3u);
  ASSERT_EQ(r.issues().size(), 1u);
  EXPECT_EQ(r.issues()[0].offset, at[3]);
  EXPECT_NE(r.issues()[0].message.find("truncated record"), std::string::npos) << r.issues()[0].describe();

  // Garbage (including false sync words) between records 1 and 2.
  std::vector<std::uint8_t> g = log_of(recs, &at);
  const std::vector<std::uint8_t> junk = {'R', 'E', 'C', '1', 0x01, 0x00, 0x38, 0x00, 'R', 'E', 'C', 0x00, 0xFF};
  g.insert(g.begin() + static_cast<std::ptrdiff_t>(at[2]), junk.begin(), junk.end());
  LogReader rg(g);
  EXPECT_EQ(read_all(rg).size(), 4u);
  ASSERT_EQ(rg.issues().size(), 1u);
  EXPECT_EQ(rg.issues()[0].offset, at[2]);
  EXPECT_NE(rg.issues()[0].message.find("skipped 13 bytes"), std::string::npos) << rg.issues()[0].describe();
}

TEST(RecordReader, RandomBytesNeverCrashAndTerminate) {
  std::mt19937_64 rng(1234);
  const std::vector<std::uint8_t> good = log_of({imu(1, 1), EncoderSample{2, {}}, CommandRecord{3, 1, "x"}});
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> b = good;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int i = 0; i < flips; ++i) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
    if (trial % 3 == 0) b.resize(rng() % (b.size() + 1));
    LogReader r(b);
    EXPECT_LE(read_all(r).size(), 3u);
  }
}

TEST(RecordWriter, RotatesBySizeAndReadsBackInOrder) {
  TempTree t;
  LogWriterSettings s;
  s.path_prefix = t.root() / "run";
  s.max_file_bytes = 4096;
  s.buffer_bytes = 1000;
  {
    LogWriter w(s);
    for (int i = 0; i < 1000; ++i) w.write(imu(i, i));
    EXPECT_EQ(w.records_written(), 1000u);
    w.close();
    EXPECT_THROW(w.write(imu(0, 0)), LogError);
  }
  const auto files = log_files(s.path_prefix);
  ASSERT_GT(files.size(), 10u);
  for (const auto& f : files) EXPECT_LE(std::filesystem::file_size(f), 4096u) << f;
  LogReader r(files);
  const std::vector<Record> back = read_all(r);
  ASSERT_EQ(back.size(), 1000u);
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(bitwise_equal(back[static_cast<std::size_t>(i)], imu(i, i))) << i;
  EXPECT_EQ(r.issue_count(), 0u);

  // A set with a file missing says so.
  LogReader gap(std::vector<std::filesystem::path>{files[0], files[2]});
  read_all(gap);
  ASSERT_GE(gap.issues().size(), 1u);
  EXPECT_NE(gap.issues()[0].message.find("file index 2 where 1 was expected"), std::string::npos);
  // Never overwrites a previous run.
  try {
    LogWriter again(s);
    FAIL() << "overwrote " << files[0];
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find(files[0].string()), std::string::npos) << e.what();
  }
}

TEST(RecordReader, NewerFormatIsRefusedNotMisread) {
  LogReader r(std::vector<std::filesystem::path>{std::string(ROTAHRS_LOG_CORPUS) + "/newer_version.rlog",
                                                 "/nonexistent/run.000001.rlog"});
  EXPECT_FALSE(r.next().has_value());
  ASSERT_EQ(r.issues().size(), 2u);
  EXPECT_NE(r.issues()[0].message.find("format version 13 (32-byte header); this reader reads version 12"),
            std::string::npos)
      << r.issues()[0].message;
  EXPECT_NE(r.issues()[1].describe().find("/nonexistent/run.000001.rlog: offset 0: cannot open"), std::string::npos);
  // A version-1 log (before the field lists) is refused too, as older.
  LogReader old(std::vector<std::filesystem::path>{std::string(ROTAHRS_LOG_CORPUS) + "/older_version.rlog"});
  EXPECT_FALSE(old.next().has_value());
  ASSERT_EQ(old.issues().size(), 1u);
  EXPECT_NE(old.issues()[0].message.find("format version 1 (32-byte header); this reader reads version 12 (the log "
                                         "comes from an older rotahrsd)"),
            std::string::npos)
      << old.issues()[0].message;
}

namespace {

// The estimator as the daemon runs it: IMU samples into the AHRS, the latest
// encoder angles for the vehicle attitude, an estimate per IMU sample.
struct LoggedEstimator {
  Ahrs ahrs{AhrsSettings{}};
  TableAngles table;
  std::int64_t last_t_ns = -1;
  EstimateRecord on_imu(const ImuSample& s) {
    if (last_t_ns >= 0) ahrs.update(s.gyro_rad_s, static_cast<double>(s.t_ns - last_t_ns) * 1e-9);
    last_t_ns = s.t_ns;
    return {s.t_ns, ahrs.q_b_n(), table, ahrs.vehicle_attitude(table)};
  }
};

}  // namespace

TEST(RecordReplay, TenMinuteSimulatedRunReplaysBitIdentically) {
  TempTree t;
  const motor::Sequencer seq(motor::RotaryScheme::paper16());
  const sensors::SimRig rig(sensors::RigSettings{}, sensors::VehicleMotion(sensors::VehicleMotionSettings{}),
                            sensors::table_following(seq));
  sensors::TriadErrorSettings gyro_err;
  gyro_err.bias = Vec3(1e-5, -2e-5, 3e-5);
  gyro_err.noise_density = 1e-5;
  sensors::TriadErrorModel gyro_model(gyro_err, 7);
  LogWriterSettings ws;
  ws.path_prefix = t.root() / "sim";
  ws.max_file_bytes = 1 << 20;  // several files: replay crosses rotations
  constexpr double kDt = 0.01;
  constexpr int kSamples = 60'000;  // 10 minutes at 100 Hz
  std::size_t estimates_live = 0;
  {
    LogWriter w(ws);
    LoggedEstimator live;
    w.write(StateChangeRecord{0, 0, 1, "start"});
    const Vec3 f0 = rig.at(0.0).f_b_m_s2;
    live.ahrs.align(f0, 0.0, {});
    w.write(CommandRecord{0, 1, "align heading 0"});
    for (int k = 1; k <= kSamples; ++k) {
      const double t1 = k * kDt;
      const sensors::IdealImu ideal = rig.ideal_imu(t1 - kDt, t1);
      ImuSample s;
      s.t_ns = std::llround(t1 * 1e9);
      s.gyro_rad_s = gyro_model.apply(ideal.gyro_rad_s, kDt);
      s.accel_m_s2 = ideal.accel_m_s2;
      const EncoderSample enc{s.t_ns, rig.at(t1).table.angles};
      w.write(enc);
      live.table = enc.angles;
      w.write(s);
      w.write(live.on_imu(s));
      ++estimates_live;
    }
  }
  const auto files = log_files(ws.path_prefix);
  ASSERT_GT(files.size(), 5u);

  LogReader r(files);
  LoggedEstimator replay;
  std::optional<EstimateRecord> expected_next;
  std::size_t compared = 0, mismatches = 0;
  for (int i = 0; i < 10 * kSamples; ++i) {
    const std::optional<Record> rec = r.next();
    if (!rec) break;
    if (const auto* c = std::get_if<CommandRecord>(&*rec); c && c->argument == "align heading 0") {
      replay.ahrs.align(rig.at(0.0).f_b_m_s2, 0.0, {});
    } else if (const auto* e = std::get_if<EncoderSample>(&*rec)) {
      replay.table = e->angles;
    } else if (const auto* s = std::get_if<ImuSample>(&*rec)) {
      expected_next = replay.on_imu(*s);
    } else if (const auto* live = std::get_if<EstimateRecord>(&*rec)) {
      ASSERT_TRUE(expected_next.has_value());
      ++compared;
      if (!bitwise_equal(*live, *expected_next)) ++mismatches;
      expected_next.reset();
    }
  }
  EXPECT_EQ(r.issue_count(), 0u);
  EXPECT_EQ(compared, estimates_live);
  EXPECT_EQ(mismatches, 0u);
}
