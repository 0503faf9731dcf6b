# Sourced by the launch-file checks (test_launch_*.sh): sets root (the repository), exits 77
# (skip) without roslaunch, and gives check WHAT GOT EXPECTED, which prints ok or FAIL and sets
# status to 1 on a mismatch; the script ends with exit "${status}".
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
if ! command -v roslaunch >/dev/null 2>&1; then
  echo "SKIP: roslaunch is not on PATH"
  exit 77
fi
status=0
check() {  # check WHAT GOT EXPECTED
  if [ "$2" = "$3" ]; then
    echo "ok: $1"
  else
    echo "FAIL: $1: got '$2', expected '$3'"
    status=1
  fi
}
