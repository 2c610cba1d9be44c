#!/usr/bin/env bash
# scripts/run prints its usage at once for --help and for an unknown job: exit 0 / 2, usage on
# stdout / stderr, and no setup or build (the build folder it would use is never created; a
# scripts/setup that would fail is never run).
set -uo pipefail
src=${1:?usage: scripts_run_test.sh SOURCE_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# a copy of the script beside a scripts/setup that fails loudly, so that running it shows
mkdir -p "$work/tree/scripts"
cp "$src/scripts/run" "$work/tree/scripts/run"
printf '#!/bin/sh\necho "setup ran" >&2\nexit 99\n' >"$work/tree/scripts/setup"
chmod +x "$work/tree/scripts/run" "$work/tree/scripts/setup"
export STRATA_BUILD_DIR="$work/build"
fail() { echo "scripts_run_test: $*" >&2; exit 1; }

for h in --help -h help; do
  out=$(timeout 10 "$work/tree/scripts/run" "$h" 2>"$work/err"); rc=$?
  [ $rc -eq 0 ] || fail "run $h: exit $rc, expected 0 ($(cat "$work/err"))"
  grep -q '^usage: scripts/run' <<<"$out" || fail "run $h: no usage on stdout: $out"
  grep -q 'bench-suite' <<<"$out" || fail "run $h: the usage does not list the jobs"
  [ -s "$work/err" ] && fail "run $h: stderr not empty: $(cat "$work/err")"
done
timeout 10 "$work/tree/scripts/run" frobnicate >"$work/out" 2>"$work/err"; rc=$?
[ $rc -eq 2 ] || fail "run frobnicate: exit $rc, expected 2"
grep -q "unknown job 'frobnicate'" "$work/err" || fail "run frobnicate: stderr does not name the job: $(cat "$work/err")"
grep -q '^usage: scripts/run' "$work/err" || fail "run frobnicate: no usage on stderr"
[ -e "$work/build" ] && fail "a build folder was created"
# a known job does reach setup (so the check above means something)
timeout 10 "$work/tree/scripts/run" demo >/dev/null 2>"$work/err"; rc=$?
[ $rc -eq 99 ] && grep -q "setup ran" "$work/err" || fail "run demo did not run setup first (exit $rc)"
echo "scripts_run_test: usage at once for --help, -h, help and an unknown job"
