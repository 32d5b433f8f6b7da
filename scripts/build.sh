#!/usr/bin/env bash
# Installs missing Debian packages, makes the catkin workspace (src/ links to this repository) and builds
# sbd_cloth in Release with -j2. `scripts/build.sh --tests` also builds the test executables.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"

build_tests=0
[[ "${1:-}" == "--tests" ]] && build_tests=1

"${SBD_CLOTH_REPO}/scripts/install_deps.sh"

mkdir -p "${SBD_CLOTH_WS}/src" "${ROS_HOME}"
# The workspace builds one checkout. One that linked another (SBD_CLOTH_WS shared by two checkouts, or a
# checkout moved) is relinked to this one, and said so: the other checkout's next build relinks it back.
linked=$(readlink "${SBD_CLOTH_WS}/src/sbd_cloth" 2>/dev/null || true)
if [[ -n "${linked}" && "${linked}" != "${SBD_CLOTH_REPO}" ]]; then
  echo "sbd_cloth: workspace ${SBD_CLOTH_WS} built ${linked}; it now builds ${SBD_CLOTH_REPO}" >&2
fi
ln -sfn "${SBD_CLOTH_REPO}" "${SBD_CLOTH_WS}/src/sbd_cloth"

cd "${SBD_CLOTH_WS}"
catkin_args=(-DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=/usr/bin/python3 -j2)
catkin_make "${catkin_args[@]}" > "${SBD_CLOTH_WS}/build.log" 2>&1 || { tail -n 60 "${SBD_CLOTH_WS}/build.log"; exit 1; }
if [[ ${build_tests} -eq 1 ]]; then
  catkin_make "${catkin_args[@]}" tests >> "${SBD_CLOTH_WS}/build.log" 2>&1 || { tail -n 60 "${SBD_CLOTH_WS}/build.log"; exit 1; }
fi
echo "sbd_cloth: built in ${SBD_CLOTH_WS} (log: ${SBD_CLOTH_WS}/build.log)"
