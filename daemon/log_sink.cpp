#include "daemon/log_sink.hpp"

#include <spdlog/spdlog.h>

namespace rotahrs::daemon {

void LogLineSink::on_output(const NavOutput& out, const DaemonStatus& st) {
  if (out.t_ns - last_ns_ < interval_ns_) return;
  last_ns_ = out.t_ns;
  std::string error;
  if (truth_ != nullptr && out.flags.aligned) {
    const Attitude t = truth_->vehicle_attitude(out.t_ns);
    error = fmt::format(" | err vs sim truth {:+.3f} {:+.3f} {:+.3f}", out.pitch_deg - t.pitch_deg,
                        out.roll_deg - t.roll_deg, wrap_deg_180(out.heading_deg - t.heading_deg));
  }
  spdlog::info(
      "{:<26} pitch {:+7.3f} roll {:+7.3f} heading {:7.3f} deg (1-sigma {:.2f} {:.2f} {:.2f}) table {:+7.1f} "
      "{:+7.1f}{}",
      to_string(st.state), out.pitch_deg, out.roll_deg, out.heading_deg, out.sigma_deg[0], out.sigma_deg[1],
      out.sigma_deg[2], out.table.outer_z_rad * kRadToDeg, out.table.inner_y_rad * kRadToDeg, error);
}

void LogLineSink::on_state(const DaemonStatus&) {}

}  // namespace rotahrs::daemon
