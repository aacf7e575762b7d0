#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and runs the
# main job on the simulated rig: the paper's simulation studies, with tables
# on the terminal and CSV/JSON/PNG in rotahrs-out/, then the live daemon
# rotahrsd on the simulated rig for ROTAHRSD_DEMO_S seconds (default 90).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh release
export CYCLONEDDS_URI="file://$PWD/config/cyclonedds-loopback.xml"
build/release/tools/rotahrs scheme-check paper-constant
build/release/tools/rotahrs sim error-free paper-constant paper-constant-worst \
  paper-sources-bias paper-sources-scale paper-sources-misalign paper-drift paper-noise paper-swing \
  --out rotahrs-out

# The live daemon on the simulated rig: levels over one rotation cycle (64 s
# with config/sim.toml), then navigates, one attitude line per second with
# its error against the simulator's truth. Stopped by SIGTERM to its PID:
# it parks the table and must exit 0.
mkdir -p rotahrs-out/daemon
build/release/daemon/rotahrsd --config config/sim.toml --state-dir rotahrs-out/daemon --bench &
daemon_pid=$!
sleep "${ROTAHRSD_DEMO_S:-90}"
kill -TERM "$daemon_pid"
daemon_rc=0
wait "$daemon_pid" || daemon_rc=$?
echo "rotahrsd exited with $daemon_rc (0 = table parked at home); state in rotahrs-out/daemon/rotahrsd.state.json"
[ "$daemon_rc" -eq 0 ]
