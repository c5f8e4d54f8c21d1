#!/bin/sh
# Bit-exactness of whole streams across compilers: builds the CLI under gcc -O0 and clang -O2 (gcc -O2 when
# clang is missing) and checks that both encode the presets in every topology to the same bytes, with normal
# shear frames on every level and with the default choice, and decode each other's streams to the same mesh.
# The shear frames are computed in binary64 (FORMAT.md, Normal shear); both builds disable contraction as the
# Makefile does, so this checks that two compilers and optimization levels agree, not what a contracting build
# would do (the golden streams of t_golden pin the bytes on every machine that runs the tests).
cd "$(dirname "$0")/.." || exit 1
out=${TMPDIR:-/tmp}/sl_bitexact_codec.$$
mkdir -p "$out" || exit 1
trap 'rm -rf "$out"' EXIT
passed=0; failed=0
src="codec/*.c entropy/*.c lift/*.c mesh/*.c remesh/*.c net/*.c tools/*.c"
flags="-std=c11 -ffp-contract=off -Icodec -Ientropy -Ilift -Imesh -Iremesh -Inet"
second=clang
command -v clang >/dev/null 2>&1 || { echo "bitexact_codec: clang not found, comparing gcc -O0 with gcc -O2"; second=gcc; }
if gcc $flags -O0 $src -lm -o "$out/a" && $second $flags -O2 $src -lm -o "$out/b"; then
  passed=$((passed + 1))
else
  echo "bitexact_codec: build failed"; failed=$((failed + 1))
fi
if [ "$failed" -eq 0 ]; then
  for topo in quad tri dual; do
    m="$out/$topo.ply"
    if ! "$out/a" remesh --preset five-blobs --topology "$topo" --levels 4 -o "$m" >/dev/null 2>&1; then
      echo "bitexact_codec: remesh $topo failed"; failed=$((failed + 1)); continue
    fi
    for shear in on auto; do
      s="$out/$topo-$shear"
      if "$out/a" encode "$m" -o "$s.a.slift" --shear "$shear" -q && "$out/b" encode "$m" -o "$s.b.slift" --shear "$shear" -q &&
         cmp -s "$s.a.slift" "$s.b.slift"; then
        passed=$((passed + 1))
      else
        echo "bitexact_codec: $topo --shear $shear: the two builds' streams differ"; failed=$((failed + 1)); continue
      fi
      if "$out/a" decode "$s.b.slift" -o "$s.a.ply" >/dev/null && "$out/b" decode "$s.a.slift" -o "$s.b.ply" >/dev/null &&
         cmp -s "$s.a.ply" "$s.b.ply" && "$out/b" verify "$m" "$s.a.slift" >/dev/null; then
        passed=$((passed + 1))
      else
        echo "bitexact_codec: $topo --shear $shear: cross decoding differs"; failed=$((failed + 1))
      fi
    done
  done
fi
echo "bitexact_codec: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
