#!/usr/bin/env bash
# Every Python file of the repo (scripts, rostest drivers, the dynamic_reconfigure generator) must
# parse with Python 3.8's grammar: Ubuntu 20.04 + Noetic has 3.8. (Library calls newer than 3.8
# are not caught here; Debian 11's Python 3.9 runs the scripts in scripts/test_platform.)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "${root}"
mapfile -t files < <( { find scripts test tools -name '*.py'; echo cfg/StereoOdometry.cfg;
  grep -rl '^#!/usr/bin/env python' scripts test tools 2>/dev/null || true; } | sort -u)
status=0
for file in "${files[@]}"; do
  [ -f "${file}" ] || continue
  if /usr/bin/python3 -c 'import ast, sys; ast.parse(open(sys.argv[1]).read(), sys.argv[1], feature_version=(3, 8))' \
    "${file}" 2>/tmp/msd_vo_py38.$$; then
    echo "ok: ${file}"
  else
    echo "FAIL: ${file} does not parse as Python 3.8: $(tail -n 1 /tmp/msd_vo_py38.$$)"
    status=1
  fi
done
rm -f /tmp/msd_vo_py38.$$
[ "${#files[@]}" -gt 0 ] || { echo "FAIL: no Python file found"; exit 1; }
exit "${status}"
