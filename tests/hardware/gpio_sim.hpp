#pragma once
// The gpio-sim chip the integration tests run against, where one exists
// (the gpio-sim module and a bank configured through configfs).
#include <gpiod.hpp>
#include <optional>
#include <string>

namespace rotahrs::testing {

inline constexpr const char* kNoGpioSimMessage =
    "no gpio-sim chip with 4 lines present (modprobe gpio-sim and create a bank in /sys/kernel/config/gpio-sim to run "
    "this test)";

inline std::optional<std::string> find_gpio_sim_chip(unsigned min_lines = 4) {
  try {
    for (auto& chip : gpiod::make_chip_iter()) {
      if (chip.label().rfind("gpio-sim", 0) == 0 && chip.num_lines() >= min_lines) return chip.name();
    }
  } catch (const std::exception&) {
    // No /dev/gpiochip* at all.
  }
  return std::nullopt;
}

}  // namespace rotahrs::testing
