#!/usr/bin/env bash
# The bench programs' command lines: --help exits 0 and shows the defaults; bad numbers, bad
# sizes, unknown options and unknown methods are usage errors (exit 2, one line on stderr naming
# the value) found before any work starts.
set -uo pipefail
raster=${1:?usage: bench_cli_test.sh STRATA_RASTER_BENCH STRATA_BENCH}
bench=${2:?usage: bench_cli_test.sh STRATA_RASTER_BENCH STRATA_BENCH}
err=$(mktemp)
trap 'rm -f "$err"' EXIT
failures=0
fail() { echo "bench_cli_test: $*" >&2; failures=$((failures + 1)); }

# expect CODE NEEDLE PROGRAM ARGS...: exit CODE; for CODE 2 exactly one stderr line with NEEDLE,
# for CODE 0 NEEDLE on stdout
expect() {
  local code=$1 needle=$2
  shift 2
  local out rc
  out=$(timeout 60 "$@" 2>"$err"); rc=$?
  local cmd="$(basename "$1") ${*:2}"
  [ "$rc" -eq "$code" ] || { fail "$cmd: exit $rc, expected $code; stderr: $(cat "$err")"; return; }
  if [ "$code" -eq 0 ]; then
    grep -qF -- "$needle" <<<"$out" || fail "$cmd: stdout lacks '$needle'"
  else
    [ "$(wc -l <"$err")" -eq 1 ] || fail "$cmd: expected one line on stderr, got: $(cat "$err")"
    grep -qF -- "$needle" "$err" || fail "$cmd: stderr lacks '$needle': $(cat "$err")"
  fi
}

expect 0 "--repeat" "$raster" --help
expect 0 "15" "$raster" --help                    # the default repeat count is shown
expect 0 "abuffer,peel,peel-8" "$raster" --help   # and the default methods
expect 2 "--repeat" "$raster" --repeat abc
expect 2 "--repeat" "$raster" --repeat 0
expect 2 "--size" "$raster" --size 10
expect 2 "--size" "$raster" --size 0x5
expect 2 "unknown method 'nope'" "$raster" --methods abuffer,nope
expect 2 "unknown method 'nope-4'" "$raster" --methods nope-4
expect 2 "--bogus" "$raster" --bogus

expect 0 "--suite" "$bench" --help
expect 0 "quick" "$bench" --help                  # the default suite is shown
expect 2 "--repeat" "$bench" --repeat abc
expect 2 "--repeat" "$bench" --repeat -3
expect 2 "--suite" "$bench" --suite nope --list
expect 2 "nope" "$bench" steady-state --method nope
expect 2 "--frames" "$bench" steady-state --frames x
expect 0 "--rounds" "$bench" samples --help
expect 2 "nope" "$bench" samples --methods nope
expect 2 "--rounds" "$bench" samples --rounds 0
expect 1 "must be 1, 2, 4, 8 or 16, got 3" "$bench" samples --samples 1 3
expect 1 "start with 1" "$bench" samples --samples 2 4
expect 2 "--bogus" "$bench" --bogus
expect 2 "--results-doc" "$bench" --suite smoke --out /nonexistent/x --results-doc /nonexistent/r.md --no-charts

[ "$failures" -eq 0 ] || exit 1
echo "bench_cli_test: every check passed"
