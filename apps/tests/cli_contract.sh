#!/usr/bin/env bash
# The program's contract (docs/cli.md): unknown flags and sub-commands exit 2 with one line on
# stderr naming the problem; --help and --version exit 0.
set -u
bin=$1
fail=0
expect() {  # expect <status> <stderr-regex> -- args...
  local want=$1 re=$2; shift 3
  local err; err=$("$bin" "$@" 2>&1 >/dev/null); local got=$?
  if [ "$got" -ne "$want" ]; then echo "FAIL: synthrl $* exited $got, expected $want"; fail=1; fi
  if [ -n "$re" ] && ! grep -Eq "$re" <<<"$err"; then echo "FAIL: synthrl $*: stderr '$err' !~ /$re/"; fail=1; fi
}
expect 0 "" -- --help
expect 0 "" -- --version
expect 2 "no-such-flag" -- --no-such-flag
expect 2 "" -- no-such-command
expect 2 "" --
out=$("$bin" version) || { echo "FAIL: version"; fail=1; }
grep -q '"version":"0.1.0"' <<<"$out" || { echo "FAIL: version JSON: $out"; fail=1; }
exit $fail
