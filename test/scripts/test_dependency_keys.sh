#!/usr/bin/env bash
# The rosdep keys of package.xml and the key table of scripts/common.sh (which the Debian install
# uses) must be the same set: a key only in package.xml is missing on Debian, one only in
# common.sh is missing on Noetic (rosdep). Exits 1 and names the difference otherwise.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
source "${root}/scripts/common.sh"

xml_keys=$(sed -n 's/.*<\(depend\|build_depend\|exec_depend\|test_depend\|buildtool_depend\|build_export_depend\)>\([^<]*\)<.*/\2/p' \
  "${root}/package.xml" | sort -u)
table_keys=$(for entry in "${ROSDEP_KEYS_TO_DEBIAN[@]}"; do printf '%s\n' "${entry%%=*}"; done | sort -u)

status=0
only_xml=$(comm -23 <(printf '%s\n' "${xml_keys}") <(printf '%s\n' "${table_keys}"))
only_table=$(comm -13 <(printf '%s\n' "${xml_keys}") <(printf '%s\n' "${table_keys}"))
if [ -n "${only_xml}" ]; then
  echo "FAIL: in package.xml but not in scripts/common.sh ROSDEP_KEYS_TO_DEBIAN: $(echo ${only_xml})"
  status=1
fi
if [ -n "${only_table}" ]; then
  echo "FAIL: in scripts/common.sh ROSDEP_KEYS_TO_DEBIAN but not in package.xml: $(echo ${only_table})"
  status=1
fi
# Every find_package of CMakeLists.txt (and each catkin component) has its key.
declare -A cmake_to_key=([OpenCV]=libopencv-dev [Eigen3]=eigen [Ceres]=libceres-dev [yaml-cpp]=yaml-cpp [Boost]=boost
  [catkin]=catkin [rostest]=rostest [Threads]=- [benchmark]=-)
for name in $(sed -n 's/^ *find_package(\([A-Za-z0-9_-]*\).*/\1/p' "${root}/CMakeLists.txt" | sort -u); do
  key="${cmake_to_key[${name}]:-unknown}"
  if [ "${key}" = "unknown" ]; then
    echo "FAIL: find_package(${name}) in CMakeLists.txt has no rosdep key in this test's table"
    status=1
  elif [ "${key}" != "-" ] && ! grep -qx "${key}" <<<"${xml_keys}"; then
    echo "FAIL: find_package(${name}) needs the key ${key} in package.xml"
    status=1
  fi
done
components=$(sed -n "/^set(MSD_VO_ROS_COMPONENTS/,/)/p" "${root}/CMakeLists.txt" | sed -e "s/^set(MSD_VO_ROS_COMPONENTS//" | tr -d "()" | tr " " "\n" \
  | grep -v "^$")
for component in ${components}; do
  if ! grep -qx "${component}" <<<"${xml_keys}"; then
    echo "FAIL: catkin component ${component} is not a dependency in package.xml"
    status=1
  fi
done
count=$(printf '%s\n' "${xml_keys}" | wc -l)
[ "${status}" -eq 0 ] && echo "OK: ${count} rosdep keys, the same in package.xml and scripts/common.sh"
exit "${status}"
