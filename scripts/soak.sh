#!/usr/bin/env bash
# Soak run of the node: `scripts/soak.sh SECONDS [SEED]` builds (if needed) and runs test/ros/soak.test for
# SECONDS of commands (a seeded random mix of valid and invalid ones over the ~command topic and service at 50 Hz,
# tf frames moving at random) on a 64 x 64 cloth, then prints what it sent and measured, and exits non-zero if
# ~state was ever non-finite, a service answer was wrong, RSS grew by more than 20 MB after the warm-up, the tick
# rate left +-5 % of ~rate, or the node died. The test suite runs it for 60 s; for hours: scripts/soak.sh 14400.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
seconds=${1:-}
seed=${2:-7}
if ! [[ "${seconds}" =~ ^[0-9]+$ ]] || [[ "${seconds}" -lt 10 ]] || ! [[ "${seed}" =~ ^[0-9]+$ ]]; then
  echo "usage: $0 SECONDS [SEED]   (SECONDS >= 10, both integers)" >&2
  exit 2
fi
"${SBD_CLOTH_REPO}/scripts/build.sh"
sbd_cloth_source_devel
# rostest's own master on a free port; the node's log (a warning per refused topic command) goes to ROS_HOME/log.
rostest --text sbd_cloth soak.test "duration:=${seconds}" "seed:=${seed}"
