#!/bin/sh
# Bit-exactness of the Catmull-Clark and Doo-Sabin schemes across compilers: builds tests/t_lift_cc.c
# and tests/t_lift_ds.c with the lift/ and mesh/ sources under gcc -O0 and clang -O2 (gcc -O2 when
# clang is missing) and compares the --dump hashes (coefficients, scales, zero-detail positions).
cd "$(dirname "$0")/.." || exit 1
out=${TMPDIR:-/tmp}/sl_bitexact_ccds.$$
mkdir -p "$out" || exit 1
trap 'rm -rf "$out"' EXIT
passed=0; failed=0
flags="-std=c11 -ffp-contract=off -DT_NO_REMESH -Ilift -Imesh -Itests"
second=clang
command -v clang >/dev/null 2>&1 || { echo "bitexact_ccds: clang not found, comparing gcc -O0 with gcc -O2"; second=gcc; }
for t in t_lift_cc t_lift_ds; do
  src="tests/$t.c lift/*.c mesh/mesh_hier.c mesh/mesh_err.c"
  if gcc $flags -O0 $src -lm -o "$out/$t.a" && $second $flags -O2 $src -lm -o "$out/$t.b"; then
    a=$("$out/$t.a" --dump); ra=$?
    b=$("$out/$t.b" --dump); rb=$?
    if [ "$ra" -eq 0 ] && [ "$rb" -eq 0 ] && [ -n "$a" ] && [ "$a" = "$b" ]; then
      passed=$((passed + 1))
    else
      echo "bitexact_ccds: $t differs or failed: gcc -O0 '$a' ($ra), $second -O2 '$b' ($rb)"; failed=$((failed + 1))
    fi
  else
    echo "bitexact_ccds: $t build failed"; failed=$((failed + 1))
  fi
done
echo "bitexact_ccds: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
