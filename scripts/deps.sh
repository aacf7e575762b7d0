#!/usr/bin/env bash
# Installs the Debian packages rotahrs needs, only those that are missing.
# Idempotent; needs root (or sudo) only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config clang clang-format libclang-rt-14-dev
  libeigen3-dev libboost-dev libspdlog-dev libfmt-dev
  cyclonedds-dev cyclonedds-tools libgpiod-dev libtomlplusplus-dev
  libsystemd-dev systemd nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox
  libddsc0debian libssl-dev openssl  # DDS Security: Cyclone's plugins, OpenSSL C API (docs/security.md)
  gpsd gpsd-clients  # the NMEA test's real client (DaemonNmea.*, docs/nmea.md)
  dpkg-dev lintian  # the Debian package: dpkg-shlibdeps (CPack), its check (docs/packaging.md)
  rt-tests  # cyclictest: the kernel's wake-up latency beside the daemon's (bench_daemon, docs/performance.md)
  python3  # the pure-Python example snapshot reader, run against the daemon (examples/, test_rotahrsd)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "deps: installing ${missing[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
