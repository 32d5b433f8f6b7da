#!/usr/bin/env bash
# Installs, with apt, exactly the Debian packages sbd_cloth needs that are not installed yet.
# Idempotent and quiet when everything is present. Needs root (or sudo) only when something is missing.
set -euo pipefail

# Build, runtime and test dependencies (Debian's own ROS 1 packages, see README.md "Dependencies"), Python modules
# included: test/check_python_deps.py (in the suite) fails when a Python file of the repository imports a module
# whose Debian package is not named here.
packages=(
  build-essential cmake googletest libgtest-dev libgmock-dev
  catkin ros-message-generation ros-message-runtime libroscpp-dev libeigen3-dev
  libstd-msgs-dev ros-std-msgs libgeometry-msgs-dev ros-geometry-msgs libstd-srvs-dev ros-std-srvs
  libvisualization-msgs-dev ros-visualization-msgs libsensor-msgs-dev ros-sensor-msgs
  libtf2-ros-dev libtf2-eigen-dev libtf2-msgs-dev ros-tf2-msgs libdiagnostic-updater-dev
  libdiagnostic-msgs-dev ros-diagnostic-msgs python3-diagnostic-msgs
  libroslib-dev librostest-dev python3-rostest python3-roslaunch python3-rosmaster rosout
  rospack-tools rosbash tf2-tools python3-rospy python3-rostopic python3-rosservice python3-rosparam python3-rosnode
  python3-std-msgs python3-geometry-msgs python3-std-srvs python3-visualization-msgs python3-sensor-msgs
  python3-tf2-msgs python3-tf2-ros python3-rosgraph python3-roslib
  python3-numpy python3-matplotlib python3-pil python3-yaml
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  libtinyobjloader-dev libbullet-dev libtbb-dev
  libassimp-dev liburdf-dev ros-robot-state-publisher python3-rosgraph-msgs
  clang-14 libclang-rt-14-dev
  rviz xvfb imagemagick
  catkin-lint
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${db:Status-Abbrev}' "$p" 2>/dev/null || true)
  [[ "$status" == ii* ]] || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "sbd_cloth: installing ${#missing[@]} missing Debian packages: ${missing[*]}"
sudo_cmd=()
[[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "sbd_cloth: dependencies installed"
