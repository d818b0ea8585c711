#!/usr/bin/env bash
# tools/compare-golden: numbers within the tolerance match, beyond it or with other text they do
# not, folders must hold the same files.
set -u
cmp=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail=0
expect() {  # expect STATUS args...
  local want=$1; shift
  "$cmp" "$@" > "$d/out" 2>&1
  local got=$?
  [ "$got" = "$want" ] || { echo "FAIL: compare-golden $* exited $got, expected $want: $(cat "$d/out")"; fail=1; }
}
mkdir -p "$d/want" "$d/got"
printf 'loss 1 2\n0.1234567890123456 -3e-05 nan 7\n' > "$d/want/a.txt"
printf 'loss 1 2\n0.1234567890123457 -3.0000000000000001e-05 nan 7\n' > "$d/got/a.txt"
expect 0 "$d/got/a.txt" "$d/want/a.txt"                       # last-digit moves
printf 'loss 1 2\n0.1234567 -3e-05 nan 7\n' > "$d/got/b.txt"
expect 1 "$d/got/b.txt" "$d/want/a.txt"                        # beyond 1e-12 of the line scale (7)
expect 0 --rtol 1e-7 "$d/got/b.txt" "$d/want/a.txt"
printf 'grad 0.5 -3.1e-21\n7e-20\n' > "$d/want/z.txt"
printf 'grad 0.5 1.7e-19\n7e-20\n' > "$d/got/z.txt"
expect 0 "$d/got/z.txt" "$d/want/z.txt"   # about 0 beside 0.5: judged on the line's scale
printf 'grad 0.5 -3.1e-21\n1.7e-19\n' > "$d/got/y.txt"
expect 1 "$d/got/y.txt" "$d/want/z.txt"   # alone on its line: relative to itself
printf 'lost 1 2\n0.1234567890123456 -3e-05 nan 7\n' > "$d/got/c.txt"
expect 1 "$d/got/c.txt" "$d/want/a.txt"                        # other text
printf 'loss 1 2\n0.1234567890123456 -3e-05 nan 7 8\n' > "$d/got/e.txt"
expect 1 "$d/got/e.txt" "$d/want/a.txt"                        # another count of numbers
ex=(--exclude b.txt --exclude c.txt --exclude e.txt --exclude y.txt)
expect 0 "$d/got" "$d/want" "${ex[@]}"
expect 1 "$d/got" "$d/want"                                    # extra files in got
rm "$d/got/a.txt"
expect 1 "$d/got" "$d/want" "${ex[@]}"                         # a missing file
exit $fail
