#!/bin/sh
# sh_cli_info.sh -- `sublift info` end to end: figures on fixtures, quantization options, one-line errors.
SUBLIFT=${SUBLIFT:-build/release/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$(pwd)/$SUBLIFT ;; esac
DATA=$(pwd)/tests/data
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sh_cli_info: CHECK failed: $*"; }
T=$(mktemp -d "${TMPDIR:-/tmp}/sh_cli_info.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1

# has FILE LINE...: info on FILE exits 0 and prints every given line exactly
has() {
  f=$1; shift
  if ! "$SUBLIFT" info $OPTS "$f" >out.txt 2>err.txt; then bad "info $OPTS $f: exit $?: $(head -1 err.txt)"; return; fi
  for l in "$@"; do
    if grep -qxF -- "$l" out.txt; then ok; else bad "info $OPTS $f: no line '$l'"; fi
  done
}
# fails STATUS ARGS...: exit STATUS with exactly one line "sublift info: ..." on stderr
fails() {
  want=$1; shift
  "$SUBLIFT" info "$@" >out.txt 2>err.txt; rc=$?
  if [ "$rc" -eq "$want" ] && [ "$(wc -l <err.txt)" -eq 1 ] && grep -q '^sublift info: ' err.txt; then ok
  else bad "info $*: exit $rc (want $want): $(head -2 err.txt)"; fi
}

if "$SUBLIFT" info --help | grep -q '^usage: sublift info'; then ok; else bad "--help"; fi

OPTS=
has "$DATA/io_cube_be.ply" "vertices:     8" "faces:        6 (24 corners)" "degrees:      4:6" \
  "edges:        12 (0 on the boundary)" "valences:     3:8" "euler:        2" "genus:        0" \
  "manifold:     yes, oriented" "coordinates:  integer, x -50..50, y -50..50, z -50..50" \
  "quantization: origin 10 20 30, step 0.5"
has "$DATA/io_mixed.obj" "vertices:     9 (1 not used by any face)" "degrees:      3:1 4:1 5:1" \
  "edges:        10 (8 on the boundary)" "boundary:     1 loop; 0 of 1 components closed" "euler:        1"
has "$DATA/io_tet.noext" "file:         $DATA/io_tet.noext (by content)" "faces:        4 (12 corners)" \
  "coordinates:  float (encoding needs --bits or --step)" "genus:        0"
OPTS="--bits 4"
has "$DATA/io_tet.noext" "coordinates:  integer (quantized here), x 0..15, y 0..15, z 0..15" \
  "quantization: origin 0 0 0, step 0.10000000000000001"
OPTS="--step 0.5 --no-detect"
has "$DATA/io_tet.noext" "coordinates:  integer (quantized here), x 0..3, y 0..3, z 0..3" "structure:    (detection skipped)"

# a 4x4 quad torus written here: genus 1, all valence 4
i=0; : >t.obj
for y in 0 1 2 3; do for x in 0 1 2 3; do echo "v $x $y 0" >>t.obj; done; done
for y in 0 1 2 3; do for x in 0 1 2 3; do
  a=$((y * 4 + x + 1)); b=$((y * 4 + (x + 1) % 4 + 1)); c=$(((y + 1) % 4 * 4 + (x + 1) % 4 + 1)); d=$(((y + 1) % 4 * 4 + x + 1))
  echo "f $a $b $c $d" >>t.obj
done; done
OPTS=
has t.obj "vertices:     16" "edges:        32 (0 on the boundary)" "valences:     4:16" "genus:        1"
# a flipped face: reported, not fatal
sed '17s/f \([0-9]*\) \([0-9]*\) \([0-9]*\) \([0-9]*\)/f \4 \3 \2 \1/' t.obj >flip.obj
if "$SUBLIFT" info flip.obj | grep -q '^manifold:     no: inconsistent orientation'; then ok; else bad "flip.obj"; fi

if "$SUBLIFT" info >out.txt 2>err.txt; then bad "no arguments accepted"; elif [ $? -eq 2 ]; then ok; else bad "no arguments: wrong status"; fi
fails 2 --frobnicate x.obj
fails 2 --bits 0 x.obj
fails 2 --bits 3 --step 1 x.obj
fails 2 --topo hex x.obj
fails 2 a.obj b.obj
fails 1 missing.ply
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nend_header\n' >huge.ply
fails 1 huge.ply
head -c 200 "$DATA/io_cube_be.ply" >cut.ply
fails 1 cut.ply
printf 'v 0 0 0\nf 1 2 3\n' >range.obj
fails 1 range.obj
fails 1 --bits 8 "$DATA/io_cube_be.ply"

echo "sh_cli_info: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
