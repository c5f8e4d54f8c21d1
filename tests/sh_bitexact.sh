#!/bin/sh
# Bit-exactness across compilers: builds tests/bitexact_dump.c with the lift/ and mesh/ sources under
# gcc -O0 and clang -O2 (and gcc -O2 when clang is missing) and compares every coefficient, scale and
# zero-detail position they print.
cd "$(dirname "$0")/.." || exit 1
out=${TMPDIR:-/tmp}/sl_bitexact.$$
mkdir -p "$out" || exit 1
trap 'rm -rf "$out"' EXIT
passed=0; failed=0
src="tests/bitexact_dump.c lift/*.c mesh/mesh_hier.c mesh/mesh_err.c"
flags="-std=c11 -ffp-contract=off -Ilift -Imesh -Itests"
second=clang
command -v clang >/dev/null 2>&1 || { echo "bitexact: clang not found, comparing gcc -O0 with gcc -O2"; second=gcc; }
if gcc $flags -O0 $src -lm -o "$out/a" && $second $flags -O2 $src -lm -o "$out/b"; then
  passed=$((passed + 1))
else
  echo "bitexact: build failed"; failed=$((failed + 1))
fi
if [ "$failed" -eq 0 ]; then
  "$out/a" > "$out/a.txt"; ra=$?
  "$out/b" > "$out/b.txt"; rb=$?
  lines=$(wc -l < "$out/a.txt")
  if [ "$ra" -eq 0 ] && [ "$rb" -eq 0 ] && [ "$lines" -gt 1000 ] && ! grep -q "plan -\|analyze -" "$out/a.txt"; then
    passed=$((passed + 1))
  else
    echo "bitexact: dump failed (exit $ra/$rb, $lines lines)"; failed=$((failed + 1))
  fi
  # one check per dumped hierarchy/scheme block
  for name in $(grep -E '^[a-z-]+ [a-z]+ L=' "$out/a.txt" | awk '{print $1"_"$2}'); do
    n=${name%_*}; s=${name#*_}
    awk -v h="$n $s " 'index($0, h) == 1 {p = 1} /^[a-z-]+ [a-z]+ L=/ && index($0, h) != 1 {p = 0} p' "$out/a.txt" > "$out/a.blk"
    awk -v h="$n $s " 'index($0, h) == 1 {p = 1} /^[a-z-]+ [a-z]+ L=/ && index($0, h) != 1 {p = 0} p' "$out/b.txt" > "$out/b.blk"
    if [ -s "$out/a.blk" ] && cmp -s "$out/a.blk" "$out/b.blk"; then passed=$((passed + 1))
    else echo "bitexact: $n $s differs between gcc -O0 and $second -O2"; failed=$((failed + 1)); fi
  done
  if cmp -s "$out/a.txt" "$out/b.txt"; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
fi
echo "bitexact: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
