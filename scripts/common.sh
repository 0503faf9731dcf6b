# Shared by scripts/run_demo and scripts/run_tests: install what is missing,
# then build the package in an out-of-source catkin workspace.
# Source it; it defines MSD_VO_ROOT, MSD_VO_WS and the functions below.

set -euo pipefail

MSD_VO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The workspace lives in the repo (git ignores it) unless MSD_VO_WS says otherwise.
MSD_VO_WS="${MSD_VO_WS:-${MSD_VO_ROOT}/build_ws}"
# catkin and the ROS tools need the system python with its ROS modules, not a
# pyenv or venv python that may come first on PATH.
export PATH="/usr/bin:${PATH}"

say() { printf '\n\033[1m[msd_vo] %s\033[0m\n' "$*" >&2; }

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

# Debian 12 packages (Debian's own ROS 1). Keep in sync with package.xml.
DEBIAN_PACKAGES=(
  g++ cmake make pkg-config
  catkin python3-catkin-pkg python3-rospkg ros-environment ros-cmake-modules
  libroscpp-dev rosout python3-roslaunch rosbash rospack-tools
  python3-rostopic python3-rosservice python3-rosnode python3-rosmsg python3-rosparam
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-nav-msgs python3-std-srvs python3-tf2-msgs
  libnodeletlib-dev libnodelet-dev libnodeletlib-tools pluginlib-dev
  libtf2-dev libtf2-ros-dev libtf2-eigen-dev libtf2-geometry-msgs-dev
  libcv-bridge-dev libimage-transport-dev libimage-geometry-dev libmessage-filters-dev
  libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev libstd-srvs-dev
  ros-std-msgs ros-geometry-msgs ros-sensor-msgs ros-nav-msgs ros-std-srvs
  ros-message-generation ros-message-runtime
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  librosbag-dev python3-rosbag topic-tools librostest-dev python3-rostest
  libopencv-dev libeigen3-dev libyaml-cpp-dev
  libboost-program-options-dev libboost-filesystem-dev
  libgtest-dev libbenchmark-dev
  rviz xvfb x11-apps imagemagick
)

install_dependencies() {
  if [ -n "${MSD_VO_SKIP_INSTALL:-}" ]; then
    say "MSD_VO_SKIP_INSTALL is set: not installing packages"
    return
  fi
  if [ -f /etc/debian_version ] && ! ls /opt/ros/*/setup.bash >/dev/null 2>&1; then
    local missing=()
    local pkg
    for pkg in "${DEBIAN_PACKAGES[@]}"; do
      dpkg-query -W -f='${Status}' "${pkg}" 2>/dev/null | grep -q "install ok installed" || missing+=("${pkg}")
    done
    if [ "${#missing[@]}" -eq 0 ]; then
      say "all ${#DEBIAN_PACKAGES[@]} Debian packages are installed"
      return
    fi
    say "installing ${#missing[@]} missing Debian packages: ${missing[*]}"
    as_root apt-get update -qq
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
  else
    # Ubuntu + ROS Noetic from packages.ros.org: rosdep resolves package.xml.
    local setup
    setup="$(ls /opt/ros/*/setup.bash | head -n 1)"
    say "using ${setup}; installing dependencies with rosdep"
    set +u; source "${setup}"; set -u
    if ! [ -d /etc/ros/rosdep/sources.list.d ]; then as_root rosdep init; fi
    rosdep update
    rosdep install --from-paths "${MSD_VO_ROOT}" --ignore-src -y -r
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libbenchmark-dev xvfb x11-apps imagemagick
  fi
}

source_ros() {
  local setup
  for setup in /opt/ros/*/setup.bash; do
    if [ -f "${setup}" ]; then set +u; source "${setup}"; set -u; break; fi
  done
}

# Builds the package (Release) in ${MSD_VO_WS}; a rerun without changes only checks timestamps.
# The workspace's src/msd_vo holds one symlink per top-level entry of the repo rather than a
# link to the repo itself: the workspace lives inside the repo, and a link to the whole repo
# would let ROS tools (roslaunch's resource search) walk into it again and again.
link_sources() {
  local pkg="${MSD_VO_WS}/src/msd_vo"
  if [ -L "${pkg}" ]; then rm -f "${pkg}"; fi
  mkdir -p "${pkg}"
  local entry name
  for entry in "${MSD_VO_ROOT}"/* "${MSD_VO_ROOT}"/.ci; do
    [ -e "${entry}" ] || continue
    name="$(basename "${entry}")"
    if [ "${entry}" = "${MSD_VO_WS}" ] || [ "${name}" = "build_ws" ]; then continue; fi
    ln -sfn "${entry}" "${pkg}/${name}"
  done
  # drop links whose target is gone (a file removed from the repo), and the workspace itself
  find "${pkg}" -maxdepth 1 -xtype l -delete
  rm -f "${pkg}/build_ws"
}

# Arguments go to catkin_make (targets, -D options); MSD_VO_BUILD_TYPE overrides Release.
build_package() {
  local build_type="${MSD_VO_BUILD_TYPE:-Release}"
  source_ros
  mkdir -p "${MSD_VO_WS}/src"
  link_sources
  say "building msd_vo (${build_type}) in ${MSD_VO_WS}"
  (cd "${MSD_VO_WS}" && catkin_make -DCMAKE_BUILD_TYPE="${build_type}" -j2 "$@")
  set +u; source "${MSD_VO_WS}/devel/setup.bash"; set -u
}

# MSD_VO_DATA (the real data with ground truth) defaults to ../shared/data next to the repo when
# that folder exists; the tests that need it skip without it.
default_data_dir() {
  if [ -z "${MSD_VO_DATA:-}" ] && [ -d "${MSD_VO_ROOT}/../shared/data" ]; then
    MSD_VO_DATA="$(cd "${MSD_VO_ROOT}/../shared/data" && pwd)"
    export MSD_VO_DATA
  fi
}
