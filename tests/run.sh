#!/bin/sh
# Runs every test program given as an argument; sums their "N passed, N failed" lines.
# Exit status is non-zero if any program fails or crashes.
passed=0; failed=0; status=0
for t in "$@"; do
  out=$("$t" 2>&1); rc=$?
  printf '%s\n' "$out" | grep -E 'CHECK failed|error|Error' | head -20
  line=$(printf '%s\n' "$out" | grep -E '[0-9]+ passed, [0-9]+ failed' | tail -n 1)
  if [ -z "$line" ]; then
    echo "$t: no result line (exit $rc)"; printf '%s\n' "$out" | tail -5; failed=$((failed + 1)); status=1; continue
  fi
  echo "$line"
  p=$(printf '%s' "$line" | sed -E 's/.* ([0-9]+) passed, ([0-9]+) failed.*/\1/')
  f=$(printf '%s' "$line" | sed -E 's/.* ([0-9]+) passed, ([0-9]+) failed.*/\2/')
  passed=$((passed + p)); failed=$((failed + f))
  if [ "$rc" -ne 0 ]; then status=1; [ "$f" -eq 0 ] && failed=$((failed + 1)) && echo "$t: exit $rc"; fi
done
echo "$passed passed, $failed failed"
exit $status
