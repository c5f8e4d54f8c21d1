#!/bin/sh
# sh_spec.sh -- docs/FORMAT.md is complete enough to read streams without the C code: tests/spec/slift_spec.py,
# an educational reader written from the specification alone (Python 3, standard library), must print exactly
# what the C decoder prints through the public API (tests/spec_dump.c): the base faces, the base coefficients
# (true-scale previews, where the reader derives sigma_0), the Order_Block's permutations, and the same error
# on damaged streams (tests/spec/make_cases.py), which must also be the one FORMAT.md names.
# Streams: tests/golden/*.slft and streams made here with the CLI. See tests/spec/README.md.
root=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-build/release}
case $BUILD in /*) ;; *) BUILD=$root/$BUILD ;; esac
SUBLIFT=${SUBLIFT:-$BUILD/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$root/$SUBLIFT ;; esac
DUMP=$BUILD/tests/spec_dump
SPEC=$root/tests/spec
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sh_spec: CHECK failed: $*"; }
if ! command -v python3 >/dev/null 2>&1; then
  echo "sh_spec: note: skipped, python3 not found (apt-get install python3)"
  echo "sh_spec: 0 passed, 0 failed"
  exit 0
fi
if [ ! -x "$DUMP" ]; then echo "sh_spec: $DUMP missing (make $DUMP)"; echo "sh_spec: 0 passed, 1 failed"; exit 1; fi
T=$(mktemp -d "${TMPDIR:-/tmp}/sh_spec.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1

# same FILE [coef|faces] [order]: both readers accept FILE and print the same data lines; coef: the Python
# reader decodes the base coefficients (faces: it must not, sigma_0 being underivable); order: an Order_Block
same() {
  f=$1; shift
  python3 "$SPEC/slift_spec.py" "$f" >py.txt 2>py.err; prc=$?
  "$DUMP" "$f" >c.txt 2>c.err; drc=$?
  grep -v '^#' py.txt >py.dat
  grep -v '^#' c.txt >c.dat
  grep -q '^coef ' py.dat || { grep -v '^coef ' c.dat >c2.dat; mv c2.dat c.dat; }
  if [ $prc -eq 0 ] && [ $drc -eq 0 ] && [ "$(tail -1 py.dat)" = "end ok" ] && cmp -s py.dat c.dat; then ok
  else bad "$(basename "$f"): python $prc, spec_dump $drc: $(diff py.dat c.dat | head -3 | tr '\n' ' ') $(head -1 py.err)"; fi
  for want in "$@"; do
    case $want in
      coef) grep -q '^coef ' py.dat && ok || bad "$(basename "$f"): base coefficients not decoded";;
      faces) grep -q '^# coefficients: not decoded' py.txt && ok || bad "$(basename "$f"): expected sigma_0 to be underivable";;
      order) grep -q '^order ' py.dat && ok || bad "$(basename "$f"): no Order_Block";;
    esac
  done
}

# the committed golden streams
G=$root/tests/golden
for f in "$G"/*.slft; do
  case $(basename "$f") in
    *-interp.slft|*-cubic.slft|*-quad-auto.slft) same "$f" coef;;       # sigma_0 constant
    *-loop.slft|*-ds.slft|*-dual-auto.slft|*-tri-auto.slft) same "$f" faces;; # scale-tracked above step 0
    *-cc-keep.slft) same "$f" faces order;;
    *) same "$f";;
  esac
done

# streams made here: every topology, the schemes the reader decodes fully and some it does not
for topo in quad tri dual; do
  "$SUBLIFT" remesh --preset two-blobs --topology $topo --levels 3 -o $topo.ply >/dev/null 2>remesh.err || bad "remesh $topo: $(cat remesh.err)"
done
enc() { # enc OUT IN ARGS...
  out=$1; in=$2; shift 2
  if "$SUBLIFT" encode "$in" -o "$out" -q "$@" 2>enc.err; then :; else bad "encode $out $*: $(head -1 enc.err)"; fi
}
enc q-interp.slft quad.ply --scheme interp-quad;  same q-interp.slft coef
enc q-cubic.slft quad.ply --scheme cubic;         same q-cubic.slft coef
enc q-quintic2.slft quad.ply --scheme quintic --levels 2; same q-quintic2.slft coef
enc q-linear.slft quad.ply --scheme linear --shear off; same q-linear.slft coef
enc q-cc.slft quad.ply --scheme cc;               same q-cc.slft faces
enc t-loop.slft tri.ply --scheme loop;            same t-loop.slft faces
enc t-interp.slft tri.ply --scheme interp-tri;    same t-interp.slft coef
enc d-ds.slft dual.ply --scheme ds;               same d-ds.slft faces
enc d-interp.slft dual.ply --scheme interp-dual;  same d-interp.slft coef
# one level: the scale-tracked step 0's sigma_0 follows from the base mesh (Loop beta, Catmull-Clark c_v,
# Doo-Sabin tau), so the scale-aware base prediction is checked with unequal scales
enc q-cc1.slft quad.ply --scheme cc --levels 1;   same q-cc1.slft coef
enc t-loop1.slft tri.ply --scheme loop --levels 1; same t-loop1.slft coef
enc d-ds1.slft dual.ply --scheme ds --levels 1;   same d-ds1.slft coef
# --keep-order on shuffled input (vertices and faces permuted, faces rotated)
python3 "$SPEC/make_cases.py" --shuffle quad.ply quad-shuf.ply 7 || bad "shuffle quad.ply"
python3 "$SPEC/make_cases.py" --shuffle dual.ply dual-shuf.ply 8 || bad "shuffle dual.ply"
enc q-keep.slft quad-shuf.ply --scheme interp-quad --keep-order; same q-keep.slft coef order
enc d-keep1.slft dual-shuf.ply --scheme ds --levels 1 --keep-order; same d-keep1.slft coef order
# the raw copy of the reader itself
if python3 "$SPEC/slift_spec.py" --raw-copy q-keep-raw.slft q-keep.slft >/dev/null && [ -s q-keep-raw.slft ] &&
   ! cmp -s q-keep.slft q-keep-raw.slft; then ok; else bad "--raw-copy q-keep.slft"; fi
same q-keep-raw.slft coef order
python3 "$SPEC/slift_spec.py" q-keep-raw.slft >raw.txt
if grep -q '^# Base_Block: raw' raw.txt && grep -q '^# Order_Block: raw' raw.txt; then ok; else bad "q-keep-raw.slft: blocks not raw"; fi

# damaged and edited streams, and tests/golden-errors: both readers agree, with the error FORMAT.md names
mkdir cases
python3 "$SPEC/make_cases.py" --dump "$DUMP" cases "$G/two-blobs-quad-interp.slft" "$G/two-blobs-tri-loop.slft" \
  "$G/two-blobs-quad-cc-keep.slft" q-keep.slft d-keep1.slft t-interp.slft \
  --named "$root"/tests/golden-errors/*.slft >cases.txt 2>cases.err
grep 'CHECK failed' cases.txt | head -20
line=$(grep -E '^make_cases: [0-9]+ passed, [0-9]+ failed$' cases.txt)
if [ -n "$line" ]; then
  p=$(echo "$line" | sed -E 's/.* ([0-9]+) passed, ([0-9]+) failed/\1/'); f=$(echo "$line" | sed -E 's/.* ([0-9]+) passed, ([0-9]+) failed/\2/')
  pass=$((pass + p)); fail=$((fail + f))
else
  bad "make_cases.py: no result line: $(tail -3 cases.err | tr '\n' ' ')"
fi

# the CLI names the same errors (sl_errorName) for the damage FORMAT.md names
cli() { # cli FILE SL_ERR_...: `sublift decode` and `sublift info` fail with that error's name
  case $2 in
    SL_ERR_TRUNCATED) msg="truncated stream";; SL_ERR_TRAILING) msg="trailing bytes after the frame";;
    SL_ERR_CORRUPT) msg="corrupted stream";; SL_ERR_VERSION) msg="not a sublift stream or unsupported format version";;
  esac
  python3 "$SPEC/slift_spec.py" "$1" >py.txt
  if grep -qx "error $2" py.txt; then ok; else bad "$1: the Python reader does not report $2"; fi
  for cmd in "decode -o out.ply" info; do
    if "$SUBLIFT" $cmd "$1" >/dev/null 2>cli.err; then bad "sublift $cmd $1 accepted"
    elif grep -q ": $msg\$" cli.err; then ok; else bad "sublift $cmd $1: $(head -1 cli.err) (want $msg)"; fi
  done
}
n=$(wc -c <q-interp.slft)
head -c $((n - 7)) q-interp.slft >cut.slft;                  cli cut.slft SL_ERR_TRUNCATED
{ cat q-interp.slft; printf 'x'; } >trail.slft;               cli trail.slft SL_ERR_TRAILING
{ head -c 4 q-interp.slft; printf '\007'; tail -c +6 q-interp.slft; } >version.slft; cli version.slft SL_ERR_VERSION
{ head -c 20 q-interp.slft; printf '\377'; tail -c +22 q-interp.slft; } >hdr.slft; cli hdr.slft SL_ERR_CORRUPT
{ head -c $((n - 2)) q-interp.slft; printf '\125\252'; } >crc.slft; cli crc.slft SL_ERR_CORRUPT

echo "sh_spec: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
