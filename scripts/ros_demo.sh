#!/usr/bin/env bash
# The odometry through ROS, end to end, on a built workspace:
#   sequence (synthetic, or a KITTI folder) -> bag (kitti_to_bag) -> rosbag play --clock
#   -> the nodelet (launch/stereo_odometry.launch) -> rosbag record -> KITTI poses
#   (scripts/odometry_to_kitti.py) -> evaluate_odometry + plot.
# Starts its own roscore on a free port (your own ROS master, if any, is not touched) and stops
# every process it started when it ends, fails or is interrupted.
set -euo pipefail

usage() {
  cat <<'EOF'
Usage: scripts/ros_demo.sh [options]

Plays a stereo sequence through msd_vo's stereo odometry nodelet and evaluates what it published.

Options:
  --kitti DIR     a KITTI odometry folder (image_0/, image_1/, calib.txt, times.txt, optional
                  poses.txt) instead of the synthetic sequence; evaluated when it has poses.txt
  --frames N      frames to use (default: the synthetic default, 300; a KITTI folder: all)
  --scenario NAME the synthetic drive of make_synthetic_sequence --scenario NAME (street, the
                  default; fast_turns, handheld, turns, highway, exposure, traffic, truck:
                  make_synthetic_sequence --help)
  --rate R        playback speed factor of rosbag play (default 1)
  --output DIR    where everything goes (default: $MSD_VO_WS/ros_demo)
  --plot PNG      top view of ground truth and estimate (default: OUTPUT/trajectory.png)
  --standalone    run stereo_odometry_node instead of the nodelet
  --rviz          also open rviz (config/rviz/kitti.rviz; needs a display)
  --screenshot PNG  run rviz headless (Xvfb, 1280x800) with config/rviz/kitti.rviz and save what
                  it shows when the bag has played (how doc/rviz_synthetic_street.png is made); fails when
                  rviz does not come up with the config
  -h, --help      print this help

Outputs in OUTPUT: sequence/ (synthetic only), sequence.bag, odometry.bag (recorded
/stereo_odometry/odometry, info, tf_static), estimate.txt (KITTI poses of the left camera),
ground_truth.txt (at the same stamps), evaluation.txt, the plot, logs/ (ROS logs).
Needs a built workspace: $MSD_VO_WS/devel/setup.bash (default workspace: build_ws in the repo).
Exit status: 0 done, 1 a step failed, 2 bad arguments, 130 interrupted.
EOF
}

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="${MSD_VO_WS:-${ROOT}/build_ws}"
kitti="" frames="" scenario="" rate="1" output="" plot="" standalone="false" rviz="false" screenshot=""
while [ $# -gt 0 ]; do
  case "$1" in
    --kitti) kitti="${2:?--kitti needs a folder}"; shift 2 ;;
    --frames) frames="${2:?--frames needs a number}"; shift 2 ;;
    --scenario) scenario="${2:?--scenario needs a name}"; shift 2 ;;
    --rate) rate="${2:?--rate needs a factor}"; shift 2 ;;
    --output) output="${2:?--output needs a folder}"; shift 2 ;;
    --plot) plot="${2:?--plot needs a file name}"; shift 2 ;;
    --standalone) standalone="true"; shift ;;
    --rviz) rviz="true"; shift ;;
    --screenshot) screenshot="${2:?--screenshot needs a file name}"; shift 2 ;;
    -h | --help) usage; exit 0 ;;
    *) echo "error: unknown argument '$1' (see scripts/ros_demo.sh --help)" >&2; exit 2 ;;
  esac
done
if [ -n "${kitti}" ] && [ -n "${scenario}" ]; then
  echo "error: --scenario is for the synthetic drive, not with --kitti" >&2; exit 2
fi
if [ -n "${scenario}" ] && ! [[ "${scenario}" =~ ^[a-z_]+$ ]]; then
  echo "error: --scenario takes a name such as turns, got '${scenario}'" >&2; exit 2
fi
if [ -n "${frames}" ] && ! [[ "${frames}" =~ ^[1-9][0-9]*$ ]]; then
  echo "error: --frames must be a positive whole number, got '${frames}'" >&2; exit 2
fi
if ! [[ "${rate}" =~ ^[0-9]*\.?[0-9]+$ ]] || [[ "${rate}" =~ ^0*\.?0*$ ]]; then
  echo "error: --rate must be a positive number, got '${rate}'" >&2; exit 2
fi
if [ -n "${kitti}" ] && ! [ -d "${kitti}" ]; then
  echo "error: --kitti: '${kitti}' is not a folder" >&2; exit 2
fi
output="${output:-${WS}/ros_demo}"
mkdir -p "${output}"
output="$(cd "${output}" && pwd)"
plot="${plot:-${output}/trajectory.png}"
[ -n "${kitti}" ] && kitti="$(cd "${kitti}" && pwd)"
if [ -n "${screenshot}" ]; then
  [[ "${screenshot}" == *.png ]] || { echo "error: --screenshot: the file name must end in .png" >&2; exit 2; }
  [ "${rviz}" = false ] || { echo "error: --rviz and --screenshot exclude each other" >&2; exit 2; }
  for tool in Xvfb xwd convert; do
    command -v "${tool}" >/dev/null || { echo "error: --screenshot needs ${tool} (xvfb, x11-apps, imagemagick)" >&2; exit 2; }
  done
  screenshot="$(cd "$(dirname "${screenshot}")" && pwd)/$(basename "${screenshot}")"
fi

say() { printf '\n\033[1m[ros_demo] %s\033[0m\n' "$*" >&2; }
fail() { printf '\033[1;31m[ros_demo] error: %s\033[0m\n' "$*" >&2; exit 1; }

# ROS needs the system python with its ROS modules, not a pyenv or venv python.
export PATH="/usr/bin:${PATH}"
[ -f "${WS}/devel/setup.bash" ] || fail "no built workspace at ${WS} (devel/setup.bash is missing): build first, e.g. scripts/run_demo, or set MSD_VO_WS"
set +u
# shellcheck disable=SC1091
source "${WS}/devel/setup.bash"
set -u
bin="${WS}/devel/lib/msd_vo"
for tool in make_synthetic_sequence kitti_to_bag evaluate_odometry; do
  [ -x "${bin}/${tool}" ] || fail "${bin}/${tool} is not built"
done

# --- processes: each in its own session, all stopped on exit ------------------------------------
pids=()
cleanup() {
  local status=$?
  trap - EXIT INT TERM
  local pid
  for pid in "${pids[@]}"; do
    kill -INT -- "-${pid}" 2>/dev/null || true
  done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "${pid}" 2>/dev/null || break; sleep 0.1; done
    kill -KILL -- "-${pid}" 2>/dev/null || true
    wait "${pid}" 2>/dev/null || true
  done
  if [ "${#pids[@]}" -gt 0 ]; then echo "[ros_demo] stopped every process it started" >&2; fi
  exit "${status}"
}
trap cleanup EXIT
trap 'echo "[ros_demo] interrupted" >&2; exit 130' INT TERM

# start LOGFILE COMMAND...: runs COMMAND in the background in a session of its own.
start() {
  local log="$1"
  shift
  setsid "$@" >"${log}" 2>&1 &
  pids+=("$!")
}

# Waits until the ROS graph satisfies a condition: wait_for DESCRIPTION SECONDS PYTHON_EXPRESSION
# (evaluated with pubs/subs = {topic: [node, ...]} of the master's state).
wait_for() {
  local what="$1" seconds="$2" condition="$3"
  python3 - "${seconds}" "${condition}" <<'EOF' || fail "timed out waiting for ${what} (logs in ${output}/logs)"
import sys, time, rosgraph
deadline = time.time() + float(sys.argv[1])
master = rosgraph.Master("/ros_demo")
while time.time() < deadline:
    try:
        state = master.getSystemState()
        pubs = dict((t, n) for t, n in state[0])
        subs = dict((t, n) for t, n in state[1])
        if eval(sys.argv[2]):
            sys.exit(0)
    except Exception:
        pass
    time.sleep(0.2)
sys.exit(1)
EOF
}

# --- 1. the sequence ----------------------------------------------------------------------------
if [ -n "${kitti}" ]; then
  sequence="${kitti}"
  say "1/6 sequence: ${sequence}"
else
  sequence="${output}/sequence"
  say "1/6 rendering the synthetic sequence into ${sequence}"
  "${bin}/make_synthetic_sequence" "${sequence}" --force ${frames:+--frames "${frames}"} \
    ${scenario:+--scenario "${scenario}"}
fi

# --- 2. the bag ---------------------------------------------------------------------------------
bag="${output}/sequence.bag"
say "2/6 writing the bag ${bag}"
"${bin}/kitti_to_bag" "${sequence}" "${bag}" ${frames:+--frames "${frames}"}

# --- 3. roscore + the odometry ------------------------------------------------------------------
port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
export ROS_MASTER_URI="http://127.0.0.1:${port}" ROS_HOSTNAME=127.0.0.1 ROS_LOG_DIR="${output}/logs"
unset ROS_IP
mkdir -p "${ROS_LOG_DIR}"
say "3/6 starting roscore on port ${port} and the odometry ($([ "${standalone}" = true ] && echo node || echo nodelet))"
start "${ROS_LOG_DIR}/roscore.log" roscore -p "${port}"
wait_for "roscore" 30 "True"
rosparam set use_sim_time true
start "${ROS_LOG_DIR}/odometry.log" roslaunch --wait "${ROOT}/launch/stereo_odometry.launch" \
  standalone:="${standalone}" rviz:=false
if [ "${rviz}" = true ]; then
  start "${ROS_LOG_DIR}/rviz.log" rosrun rviz rviz -d "${ROOT}/config/rviz/kitti.rviz"
elif [ -n "${screenshot}" ]; then
  # A display of our own; xvfb-run's authentication would keep xwd out.
  display=""
  for n in $(seq 90 140); do
    if ! [ -e "/tmp/.X11-unix/X${n}" ] && ! [ -e "/tmp/.X${n}-lock" ]; then display=":${n}"; break; fi
  done
  [ -n "${display}" ] || fail "no free X display number in :90..:140 for Xvfb"
  start "${ROS_LOG_DIR}/xvfb.log" Xvfb "${display}" -screen 0 1280x800x24 -ac -nolisten tcp
  for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X${display#:}" ] && break; sleep 0.1; done
  start "${ROS_LOG_DIR}/rviz.log" env DISPLAY="${display}" rosrun rviz rviz -d "${ROOT}/config/rviz/kitti.rviz"
  rviz_pid="${pids[-1]}"
  wait_for "rviz to subscribe to /stereo_odometry/path" 60 "subs.get('/stereo_odometry/path')"
fi
wait_for "the odometry to subscribe to /stereo/{left,right}/{image_rect,camera_info}" 60 \
  "all(subs.get('/stereo/%s/%s' % (s, t)) for s in ('left', 'right') for t in ('image_rect', 'camera_info'))"

# --- 4. record, 5. play -------------------------------------------------------------------------
recorded="${output}/odometry.bag"
rm -f "${recorded}" "${recorded}.active"
say "4/6 recording /stereo_odometry/{odometry,info} and /tf_static into ${recorded}"
start "${ROS_LOG_DIR}/record.log" rosrun rosbag record -O "${recorded}" \
  /stereo_odometry/odometry /stereo_odometry/info /tf_static __name:=ros_demo_recorder
record_pid="${pids[-1]}"
wait_for "rosbag record" 30 "'/ros_demo_recorder' in subs.get('/stereo_odometry/odometry', [])"

say "5/6 playing the bag at rate ${rate} (rosbag play --clock)"
# -d: the odometry subscribes before the play starts, but its connections to the player's new
# publishers are made after the player advertises; with 0.5 s a fresh-clone run on 2026-12-24 lost
# the first 6 frames that way (the rostests wait 1.5 s for the same reason, bag_regression.py).
# --wait-for-subscribers cannot be used here: without rviz nobody subscribes the ground truth.
start "${ROS_LOG_DIR}/play.log" rosrun rosbag play --clock -d 1.5 -r "${rate}" "${bag}"
play_pid="${pids[-1]}"
wait "${play_pid}" || fail "rosbag play failed (see ${ROS_LOG_DIR}/play.log)"
sleep 2  # the odometry of the last frames is still on its way
if [ -n "${screenshot}" ]; then
  kill -0 "${rviz_pid}" 2>/dev/null || fail "rviz exited (see ${ROS_LOG_DIR}/rviz.log)"
  # 8-bit palette PNG: the picture stays well under 500 kB
  DISPLAY="${display}" xwd -root -silent | convert xwd:- -colors 256 "PNG8:${screenshot}"
  echo "rviz screenshot: ${screenshot} ($(du -k "${screenshot}" | cut -f1) kB)"
fi
kill -INT "${record_pid}"
for _ in $(seq 100); do kill -0 "${record_pid}" 2>/dev/null || break; sleep 0.1; done
[ -f "${recorded}" ] || fail "rosbag record did not write ${recorded} (see ${ROS_LOG_DIR}/record.log)"

# --- 6. poses, evaluation, plot -----------------------------------------------------------------
say "6/6 converting the recorded odometry to KITTI poses and evaluating"
estimate="${output}/estimate.txt"
ground_truth="${output}/ground_truth.txt"
convert_args=("${recorded}" "${estimate}" --input-bag "${bag}")
has_truth=false
if [ -f "${sequence}/poses.txt" ]; then
  convert_args+=(--ground-truth "${ground_truth}")
  has_truth=true
fi
python3 "${ROOT}/scripts/odometry_to_kitti.py" "${convert_args[@]}"
images="$(python3 -c 'import sys, rosbag; print(rosbag.Bag(sys.argv[1]).get_message_count("/stereo/left/image_rect"))' "${bag}")"
poses="$(grep -c . "${estimate}")"
dropped=$((images - poses))
echo "images played: ${images}, odometry messages recorded: ${poses}, dropped: ${dropped}"
if [ "${dropped}" -gt 0 ]; then
  # Not an error of the odometry's, but its figures are then not those of every frame.
  echo "WARNING: ${dropped} of ${images} frames have no odometry: the odometry, the player or the recorder did" \
       "not keep up (a busy or slow machine). The figures below are of the frames that were processed, with" \
       "the gaps between them, and are not comparable with an offline run; on an idle machine, or with a lower" \
       "--rate (now ${rate}), every frame is processed." >&2
fi
if [ "${has_truth}" = true ]; then
  "${bin}/evaluate_odometry" "${ground_truth}" "${estimate}" --plot "${plot}" \
    --title "msd_vo through ROS ($(basename "${sequence}"), rate ${rate})" | tee "${output}/evaluation.txt"
fi

say "done. Outputs in ${output}:"
echo "  bag played          ${bag}"
echo "  recorded odometry   ${recorded}"
echo "  estimate (KITTI)    ${estimate}"
if [ "${has_truth}" = true ]; then
  echo "  ground truth        ${ground_truth}   (the bag's ground truth at the same stamps)"
  echo "  evaluation          ${output}/evaluation.txt"
  echo "  plot                ${plot}"
fi
[ -n "${screenshot}" ] && echo "  rviz screenshot     ${screenshot}"
echo "  ROS logs            ${ROS_LOG_DIR}"
echo "  view it again:      roslaunch ${ROOT}/launch/kitti.launch bag:=${bag}"
