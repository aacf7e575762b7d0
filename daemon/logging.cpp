#include "daemon/logging.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace rotahrs::daemon {
namespace {

spdlog::level::level_enum spdlog_level(LogLevel l) {
  switch (l) {
    case LogLevel::kTrace:
      return spdlog::level::trace;
    case LogLevel::kDebug:
      return spdlog::level::debug;
    case LogLevel::kInfo:
      return spdlog::level::info;
    case LogLevel::kWarn:
      return spdlog::level::warn;
    case LogLevel::kError:
      return spdlog::level::err;
  }
  return spdlog::level::info;
}

}  // namespace

std::string log_safe(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto u = static_cast<unsigned char>(ch);
    switch (ch) {
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (u >= 0x20 && u < 0x7f) {
          out += ch;
        } else {
          out += "\\x";
          out += kHex[u >> 4];
          out += kHex[u & 0xf];
        }
    }
  }
  return out;
}

std::string setup_logging(const DaemonSettings& s) {
  std::vector<spdlog::sink_ptr> sinks{std::make_shared<spdlog::sinks::stderr_sink_mt>()};
  std::string error;
  if (!s.log_file.empty()) {
    try {
      sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(s.log_file, false));
    } catch (const spdlog::spdlog_ex& e) {
      error = "cannot open log file " + s.log_file + ": " + e.what();
    }
  }
  auto logger = std::make_shared<spdlog::logger>("rotahrsd", sinks.begin(), sinks.end());
  logger->set_level(spdlog_level(s.log_level));
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e %^%l%$ %v");
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return error;
}

void log_events(Ring<Event>& events, std::int64_t t0_ns) {
  for (Event e; events.pop(e);) {
    const double t = static_cast<double>(e.t_ns - t0_ns) * 1e-9;
    const auto level = e.level == Event::Level::kError  ? spdlog::level::err
                       : e.level == Event::Level::kWarn ? spdlog::level::warn
                                                        : spdlog::level::info;
    spdlog::log(level, "[t={:.3f} s] {} ({:.3f}, {:.3f})", t, e.what, e.a, e.b);
  }
}

}  // namespace rotahrs::daemon
