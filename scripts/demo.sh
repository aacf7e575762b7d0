#!/usr/bin/env bash
# The README's main command: installs what is missing, builds, and runs the
# main job on the simulated rig: the paper's simulation studies, with tables
# on the terminal and CSV/JSON/PNG in rotahrs-out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh release
export CYCLONEDDS_URI="file://$PWD/config/cyclonedds-loopback.xml"
build/release/tools/rotahrs scheme-check paper-constant
build/release/tools/rotahrs sim error-free paper-constant paper-constant-worst \
  paper-sources-bias paper-sources-scale paper-sources-misalign paper-drift paper-noise paper-swing \
  --out rotahrs-out
