# Sourced by the other scripts: a clean, Debian-only environment for catkin and ROS.
# Debian's ROS lives under /usr; a pyenv or conda python3 earlier on PATH cannot import its modules.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:${PATH}
this_repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# A shell that sourced another checkout's env.sh carries that checkout's workspace and ROS_HOME: building there
# would link that workspace's package to this checkout (build.sh) and test the wrong sources. Start afresh.
if [[ -n "${SBD_CLOTH_REPO:-}" && "$(cd "${SBD_CLOTH_REPO}" 2>/dev/null && pwd -P)" != "$(cd "${this_repo}" && pwd -P)" ]]; then
  echo "sbd_cloth: this shell's environment is another checkout's (${SBD_CLOTH_REPO}); using ${this_repo}'s own" \
       "workspace instead of ${SBD_CLOTH_WS:-?}" >&2
  unset SBD_CLOTH_WS ROS_HOME ROS_LOG_DIR
fi
SBD_CLOTH_REPO=${this_repo}
unset this_repo
# The catkin workspace lives inside the repository but is ignored by git; override with SBD_CLOTH_WS.
SBD_CLOTH_WS=${SBD_CLOTH_WS:-${SBD_CLOTH_REPO}/.ws}
# ROS writes logs and test results under ROS_HOME; keep them in the workspace, not in ~/.ros.
export ROS_HOME=${ROS_HOME:-${SBD_CLOTH_WS}/ros_home}
export ROS_LOG_DIR=${ROS_LOG_DIR:-${ROS_HOME}/log}
export PYTHONDONTWRITEBYTECODE=1
export SBD_CLOTH_REPO SBD_CLOTH_WS

# Sources the workspace's devel space (it trips over `set -u`, so relax that around it).
sbd_cloth_source_devel() {
  set +u
  # shellcheck disable=SC1091
  source "${SBD_CLOTH_WS}/devel/setup.bash"
  set -u
}
