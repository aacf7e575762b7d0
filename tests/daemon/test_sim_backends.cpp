// The simulated rig's IMU as the daemon takes it (make_backends): its own
// clock (sim.imu_clock_ppm) sets the spacing of its CLOCK_MONOTONIC stamps,
// as an IIO device's crystal does. Truth: 1e9 / (rate (1 + ppm 1e-6)) ns.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "daemon/backend_factory.hpp"
#include "daemon/config.hpp"
#include "motor/scheme.hpp"

using namespace rotahrs;
using namespace rotahrs::daemon;

namespace {

// Stamps of the first samples; t0 = 0 lies in the past, so the loop catches
// up period by period without sleeping.
std::vector<std::int64_t> stamps(double ppm, int n) {
  const DaemonConfig cfg =
      parse_config("[imu]\nrate_hz = 200.0\n[sim]\nimu_clock_ppm = " + std::to_string(ppm) + "\n", "sim-test.toml");
  const motor::Sequencer seq(motor::RotaryScheme::paper16(cfg.motor.step_duration_s));
  const std::unique_ptr<SimWorld> world = make_sim_world(cfg, seq, 0);
  const Backends b = make_backends(cfg, world.get(), 0);
  std::vector<std::int64_t> t;
  for (ImuSample s; static_cast<int>(t.size()) < n;)
    if (b.imu->wait_sample(s) == ImuSource::Result::kSample) t.push_back(s.t_ns);
  return t;
}

}  // namespace

TEST(SimImu, ItsClockSetsTheSpacingOfItsStamps) {
  for (const double ppm : {0.0, 100.0, -250.0, 1000.0}) {
    const std::vector<std::int64_t> t = stamps(ppm, 4);
    const auto period_ns = std::llround(1e9 / (200.0 * (1.0 + ppm * 1e-6)));
    for (std::size_t k = 1; k < t.size(); ++k) EXPECT_EQ(t[k] - t[k - 1], period_ns) << ppm << " ppm, sample " << k;
  }
  // 100 ppm is 0.5 us a sample at 200 Hz: 5 ms, a whole period, in 50 s.
  EXPECT_EQ(std::llround(1e9 / 200.0) - std::llround(1e9 / (200.0 * 1.0001)), 500);
}

TEST(SimImu, AClockBeyondAThousandPpmIsRefusedNamingTheKey) {
  try {
    parse_config("[sim]\nimu_clock_ppm = 1500.0\n", "sim-test.toml");
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sim.imu_clock_ppm"), std::string::npos) << e.what();
  }
}
