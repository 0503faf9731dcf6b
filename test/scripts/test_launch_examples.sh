#!/usr/bin/env bash
# launch/examples/ekf_fusion.launch (the README's fusion guide) must stay loadable and say what the
# guide says: roslaunch resolves it (includes, args, evals) and its parameters are checked
# (msd_vo without tf, the EKF owning odom -> base_link, msd_vo's twist fused, its pose not).
# robot_localization itself is not needed: --dump-params starts no node. Exit 77 without roslaunch.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/launch_checks.sh"
example="${root}/launch/examples/ekf_fusion.launch"

if ! params=$(roslaunch --dump-params "${example}" 2>&1); then
  echo "FAIL: roslaunch cannot load ${example}: ${params}"
  exit 1
fi
# The YAML dump, flattened: one "key: value" per line, lists on one line.
flat=$(printf '%s\n' "${params}" | awk '/^[^ -]/ { if (key != "") print key line; key = $0; line = ""; next }
                                        { gsub(/^ *- */, ""); line = line " " $0 }
                                        END { if (key != "") print key line }')
expect() {  # expect KEY VALUE (what the fusion guide says)
  check "$1 = $2" "$(printf '%s\n' "${flat}" | sed -n "s|^$1: *||p" | tr -s ' ')" "$2"
}
expect /stereo_odometry/publish_tf false
expect /ekf_odom/publish_tf true
expect /ekf_odom/world_frame odom
expect /ekf_odom/odom_frame odom
expect /ekf_odom/base_link_frame base_link
expect /ekf_odom/odom0 /stereo_odometry/odometry
expect /ekf_odom/odom0_config "false false false false false false true true true true true true false false false"
expect /ekf_odom/odom0_differential false
exit "${status}"
