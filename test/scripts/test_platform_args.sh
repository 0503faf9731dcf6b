#!/usr/bin/env bash
# scripts/test_platform's argument handling and refusals, without building a chroot: each case
# must end within seconds with the documented exit status and a single line, create nothing in
# the root folder and leave no mount behind. One output line per check.
#
#   test/scripts/test_platform_args.sh [CHECK...]     default: every check, in this order:
#     help unknown_dist bad_option non_root unreachable_mirror no_space
#
# Exit status: 0 every check passed (or was skipped), 1 a check failed, 2 unknown check name,
# 77 every check that was asked for was skipped (test_platform_args.cpp reports it as skipped).
# TEST_PLATFORM_SCRIPT=PATH runs the checks against another copy of the script (to see that
# each check can fail).
# shellcheck disable=SC2317  # the checks are called by name (check_NAME), cleanup by the trap
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
script="${TEST_PLATFORM_SCRIPT:-${here}/../../scripts/test_platform}"
all_checks=(help unknown_dist bad_option non_root unreachable_mirror no_space)
# Every case that must fail before the network gets a mirror that does not answer as well: a
# script that wrongly got further still could not download anything.
dead_mirror=http://127.0.0.1:9/debian

tmp="$(mktemp -d)"
# the non-root run reads a copy of the script from here
chmod 755 "${tmp}"
tmpfs_dir="${tmp}/small"
is_root() { [ "$(id -u)" -eq 0 ]; }

# Mount points at or below DIR, deepest first (there must be none after a case).
mounts_under() { findmnt -rn -o TARGET | awk -v p="$1" '$0 == p || index($0, p "/") == 1' | sort -r; }

# Unmounts everything at or below DIR: the tmpfs, and whatever a broken script mounted in it.
unmount_under() {
  local target
  while IFS= read -r target; do
    [ -n "${target}" ] && { umount "${target}" 2>/dev/null || umount -l "${target}"; }
  done < <(mounts_under "$1")
}

cleanup() {
  if is_root; then unmount_under "${tmp}"; fi
  rm -rf --one-file-system "${tmp}"
}
trap cleanup EXIT

# run COMMAND...: output (stdout and stderr), status and seconds of COMMAND, from ${tmp}, with
# a time limit so that a hanging case fails instead of blocking the suite.
out="" status=0 elapsed=0
run() {
  local begin=${SECONDS}
  status=0
  out="$(cd "${tmp}" && timeout 60 "$@" 2>&1)" || status=$?
  elapsed=$((SECONDS - begin))
}

line_count() { if [ -z "$1" ]; then echo 0; else printf '%s\n' "$1" | wc -l; fi; }

# the output on one line, for a FAIL line
flat() { local text="${1//$'\n'/ | }"; echo "${text:0:400}"; }

failures=0 passes=0 skips=0
ok() { echo "ok    $1: $2"; passes=$((passes + 1)); }
fail() { echo "FAIL  $1: $2"; failures=$((failures + 1)); }
skip() { echo "skip  $1: $2"; skips=$((skips + 1)); }

# expect NAME STATUS PATTERN ROOT: the last run exited with STATUS, printed exactly one line
# matching the extended regular expression PATTERN, created nothing at ROOT and left nothing
# mounted under it. Prints nothing and returns 1 with a reason in ${why} otherwise.
why=""
expect_one_line() {
  local want="$1" pattern="$2" root="$3"
  why=""
  if [ "${status}" -ne "${want}" ]; then
    why="exit ${status}, expected ${want}"
  elif [ "$(line_count "${out}")" -ne 1 ]; then
    why="$(line_count "${out}") lines of output, expected 1"
  elif ! grep -Eq -- "${pattern}" <<<"${out}"; then
    why="the line does not match /${pattern}/"
  elif [ -n "$(mounts_under "${root}")" ]; then
    why="left mounted: $(mounts_under "${root}" | tr '\n' ' ')"
  elif [ -e "${root}" ]; then
    why="${root} was created"
  fi
  if [ -n "${why}" ]; then why="${why}; output: $(flat "${out}")"; return 1; fi
}

check_help() {
  local option
  for option in --help -h; do
    run "${script}" "${option}"
    if [ "${status}" -ne 0 ]; then fail help "${option}: exit ${status}, expected 0; output: $(flat "${out}")"; return; fi
    if ! grep -q '^Usage: scripts/test_platform DIST' <<<"${out}" || ! grep -q -- '--compiler gcc-N' <<<"${out}"; then
      fail help "${option}: no usage text; output: $(flat "${out}")"; return
    fi
  done
  ok help "--help and -h print the usage, exit 0"
}

check_unknown_dist() {
  local root="${tmp}/unknown_dist"
  run "${script}" buster --root "${root}" --mirror "${dead_mirror}"
  expect_one_line 2 "buster" "${root}" || { fail unknown_dist "buster: ${why}"; return; }
  run "${script}" --root "${root}" --mirror "${dead_mirror}"
  expect_one_line 2 "DIST" "${root}" || { fail unknown_dist "no DIST: ${why}"; return; }
  ok unknown_dist "buster and a missing DIST: exit 2, one line"
}

check_bad_option() {
  local root="${tmp}/bad_option" args words
  # @ROOT@ stands for the root folder, so that nothing outside ${tmp} can be touched
  local cases=("bookworm --frobnicate --root @ROOT@ --mirror @MIRROR@"
    "bookworm --compiler clang-14 --root @ROOT@ --mirror @MIRROR@"
    "bookworm --root @ROOT@ --mirror @MIRROR@ --compiler"
    "bookworm --mirror ftp://deb.debian.org/debian --root @ROOT@"
    "bookworm --mirror @MIRROR@ --root"
    "bookworm bullseye --root @ROOT@ --mirror @MIRROR@")
  for args in "${cases[@]}"; do
    args="${args//@ROOT@/${root}}"
    read -ra words <<<"${args//@MIRROR@/${dead_mirror}}"
    run "${script}" "${words[@]}"
    expect_one_line 2 "." "${root}" || { fail bad_option "'${words[*]}': ${why}"; return; }
  done
  ok bad_option "${#cases[@]} bad command lines: exit 2, one line each"
}

check_non_root() {
  local root="${tmp}/non_root"
  if is_root; then
    # as nobody, from a copy it can read (the repo may be under /root)
    install -m 755 "${script}" "${tmp}/test_platform"
    local drop=()
    if command -v setpriv >/dev/null; then
      drop=(setpriv --reuid=65534 --regid=65534 --clear-groups)
    else
      drop=(runuser -u nobody --)
    fi
    run "${drop[@]}" "${tmp}/test_platform" bookworm --root "${root}" --mirror "${dead_mirror}"
  else
    run "${script}" bookworm --root "${root}" --mirror "${dead_mirror}"
  fi
  expect_one_line 1 "as root" "${root}" || { fail non_root "${why}"; return; }
  ok non_root "refused without root: exit 1, one line"
}

check_unreachable_mirror() {
  local root="${tmp}/unreachable_mirror" prefix=()
  if ! is_root; then
    # the script checks for root first; a user namespace makes this user root enough for the
    # mirror check, which comes before anything that needs real root
    if unshare --user --map-root-user true 2>/dev/null; then
      prefix=(unshare --user --map-root-user)
    else
      skip unreachable_mirror "not root and no user namespace (unshare -r) to get past the root check"
      return
    fi
  fi
  # no free-space minimum: this check is about the mirror, whatever the disk holds
  run "${prefix[@]}" env MSD_VO_PLATFORM_MIN_GIB=0 "${script}" bookworm --root "${root}" --mirror "${dead_mirror}"
  expect_one_line 1 "cannot fetch ${dead_mirror}/dists/bookworm/Release" "${root}" || { fail unreachable_mirror "${why}"; return; }
  if [ "${elapsed}" -gt 20 ]; then fail unreachable_mirror "took ${elapsed} s, expected a quick refusal"; return; fi
  ok unreachable_mirror "--mirror http://127.0.0.1:9/debian: exit 1, one line, ${elapsed} s"
}

check_no_space() {
  if ! is_root; then skip no_space "needs root to mount a small tmpfs"; return; fi
  local root="${tmpfs_dir}/platform"
  mkdir -p "${tmpfs_dir}"
  mount -t tmpfs -o size=20m tmpfs "${tmpfs_dir}" || { fail no_space "cannot mount a tmpfs at ${tmpfs_dir}"; return; }
  run env -u MSD_VO_PLATFORM_MIN_GIB "${script}" bookworm --root "${root}" --mirror "${dead_mirror}"
  local result=0
  expect_one_line 1 "space" "${root}" || result=1
  unmount_under "${tmpfs_dir}"
  if [ "${result}" -ne 0 ]; then fail no_space "20 MiB tmpfs as --root: ${why}"; return; fi
  if [ -n "$(mounts_under "${tmpfs_dir}")" ]; then fail no_space "the tmpfs is still mounted"; return; fi
  ok no_space "20 MiB tmpfs as --root: exit 1, one line; tmpfs unmounted"
}

checks=("$@")
[ "${#checks[@]}" -gt 0 ] || checks=("${all_checks[@]}")
for check in "${checks[@]}"; do
  case " ${all_checks[*]} " in
    *" ${check} "*) ;;
    *) echo "unknown check '${check}' (${all_checks[*]})" >&2; exit 2 ;;
  esac
done
[ -x "${script}" ] || { echo "FAIL  ${script} is not an executable file"; exit 1; }
for check in "${checks[@]}"; do
  "check_${check}"
  # nothing may stay mounted under the test's folder after a check
  if [ -n "$(mounts_under "${tmp}")" ]; then
    fail "${check}" "left mounted: $(mounts_under "${tmp}" | tr '\n' ' ')"
  fi
done
echo "${passes} passed, ${failures} failed, ${skips} skipped"
if [ "${failures}" -gt 0 ]; then exit 1; fi
if [ "${passes}" -eq 0 ] && [ "${skips}" -gt 0 ]; then exit 77; fi
exit 0
