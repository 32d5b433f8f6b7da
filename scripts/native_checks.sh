#!/usr/bin/env bash
# The core gtests under AddressSanitizer + UndefinedBehaviorSanitizer and the libFuzzer targets (test/native),
# built with clang in their own folder (${SBD_CLOTH_WS}/native) and run through ctest; exits non-zero on any
# sanitizer report, test failure or fuzzer finding. scripts/test.sh runs it with 10 s per fuzz target.
#
#   scripts/native_checks.sh [--fuzz-seconds 10]    # e.g. --fuzz-seconds 3600 for an hour per target
# Needs the catkin build first (scripts/build.sh): the command fuzzer uses its generated message headers.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

fuzz_seconds=10
if [[ "${1:-}" == "--fuzz-seconds" ]]; then
  [[ "${2:-}" =~ ^[0-9]+$ ]] || { echo "native_checks.sh: --fuzz-seconds needs a whole number of seconds" >&2; exit 2; }
  fuzz_seconds=$2
fi

"${SBD_CLOTH_REPO}/scripts/install_deps.sh"
build="${SBD_CLOTH_WS}/native"
mkdir -p "${build}"
cmake -S "${SBD_CLOTH_REPO}/test/native" -B "${build}" -DCMAKE_CXX_COMPILER=clang++-14 \
  -DSBD_CLOTH_FUZZ_SECONDS="${fuzz_seconds}" -DSBD_CLOTH_MESSAGE_INCLUDE="${SBD_CLOTH_WS}/devel/include" \
  > "${build}/configure.log" 2>&1 || { tail -n 40 "${build}/configure.log"; exit 1; }
cmake --build "${build}" -j2 > "${build}/build.log" 2>&1 || { tail -n 60 "${build}/build.log"; exit 1; }
cd "${build}"
ctest -j2 --output-on-failure --timeout $((fuzz_seconds + 600))
