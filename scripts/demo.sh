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
  paper-sources-bias paper-sources-scale paper-sources-misalign paper-drift paper-noise paper-noise-only \
  paper-swing paper-install --out rotahrs-out
# Beyond the paper: online gyro calibration against the table, side by side.
build/release/tools/rotahrs sim paper-constant paper-constant-worst --set 'run.modes=["rotating"]' \
  --set 'estimator.gyro_cal=["off","on"]' --out rotahrs-out/gyro-cal
# Installation calibration on the simulated rig; writes rotahrs-out/calibration.toml.
build/release/tools/rotahrs calibrate paper-install --out rotahrs-out/calibration.toml

# The live daemon on the simulated rig: levels over one rotation cycle (64 s
# with config/sim.toml), then navigates, one attitude line per second with
# its error against the simulator's truth. Stopped by SIGTERM to its PID:
# it parks the table and must exit 0.
mkdir -p rotahrs-out/daemon
build/release/daemon/rotahrsd --config config/sim.toml --state-dir rotahrs-out/daemon --bench &
daemon_pid=$!
demo_s="${ROTAHRSD_DEMO_S:-90}"
# Its outputs from other processes, while it navigates (after the 64 s
# levelling): the shared-memory snapshot (watch, get) and one DDS command
# round trip (the simulator's true heading, so the attitude stays right).
# Every client is bounded by its own options and by timeout.
client_at_s=$(( demo_s > 80 ? 70 : demo_s / 2 ))
sleep "$client_at_s"
rotahrs=build/release/tools/rotahrs
timeout 20 "$rotahrs" watch --seconds 3 --rate 1 || echo "rotahrs watch exited with $?"
timeout 10 "$rotahrs" get || echo "rotahrs get exited with $?"
timeout 20 "$rotahrs" cmd set-heading 30 --timeout 10 || echo "rotahrs cmd exited with $?"
timeout 10 "$rotahrs" dds-echo status --count 1 --seconds 5 || echo "rotahrs dds-echo exited with $?"
sleep $(( demo_s > client_at_s + 10 ? demo_s - client_at_s - 10 : 1 ))
kill -TERM "$daemon_pid"
daemon_rc=0
wait "$daemon_pid" || daemon_rc=$?
echo "rotahrsd exited with $daemon_rc (0 = table parked at home); state in rotahrs-out/daemon/rotahrsd.state.json"
[ "$daemon_rc" -eq 0 ]
