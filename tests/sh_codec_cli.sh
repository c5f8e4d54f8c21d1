#!/bin/sh
# sh_codec_cli.sh -- `sublift encode / decode / verify / info / demo` end to end: every output format, float
# input, --keep-order, progressive --level, every scheme, one-line errors with non-zero exits.
SUBLIFT=${SUBLIFT:-build/release/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$(pwd)/$SUBLIFT ;; esac
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sh_codec_cli: CHECK failed: $*"; }
T=$(mktemp -d "${TMPDIR:-/tmp}/sh_codec_cli.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1

# run ARGS...: must exit 0
run() { if "$SUBLIFT" "$@" >out.txt 2>err.txt; then ok; else bad "$*: exit $?: $(head -2 err.txt)"; fi; }
# fails CMD ARGS...: non-zero exit and exactly one line "sublift CMD: ..." on stderr
fails() {
  cmd=$1
  "$SUBLIFT" "$@" >out.txt 2>err.txt; rc=$?
  if [ "$rc" -ne 0 ] && [ "$(wc -l <err.txt)" -eq 1 ] && grep -q "^sublift $cmd: " err.txt; then ok
  else bad "$*: exit $rc, stderr: $(head -3 err.txt)"; fi
}

for c in encode decode verify demo; do
  if "$SUBLIFT" $c --help | grep -q "^usage: sublift $c"; then ok; else bad "$c --help"; fi
done

run remesh --preset two-blobs --levels 3 -o q.ply
run remesh --preset five-blobs --topology tri --levels 3 -o t.ply
run remesh --preset two-blobs --topology dual --levels 3 -o d.ply

# every scheme of each topology round-trips through files and verifies
for s in auto linear cubic quintic cc interp-quad; do
  run encode q.ply -o q_$s.slift --scheme $s -q
  run verify q.ply q_$s.slift
done
for s in auto loop interp-tri; do run encode t.ply -o t_$s.slift --scheme $s -q; run verify t.ply t_$s.slift; done
for s in auto ds interp-dual; do run encode d.ply -o d_$s.slift --scheme $s -q; run verify d.ply d_$s.slift; done

# decode to every format; integers kept with --int, read back, re-encoded, and still the input mesh
for ext in ply obj off; do
  run decode q_auto.slift -o back.$ext --int
  run verify back.$ext q_auto.slift
  run encode back.$ext -o again_$ext.slift -q
  run verify q.ply again_$ext.slift
done
# default decode writes floats (the stream carries a quantization); verify re-quantizes them
run decode q_auto.slift -o float.ply
run verify float.ply q_auto.slift

# --keep-order: the decoded arrays are the input's
run encode q.ply -o keep.slift --keep-order -q
run verify q.ply keep.slift
if grep -q "same order" out.txt; then ok; else bad "verify --keep-order did not compare arrays"; fi
run decode keep.slift -o keep.ply --int
run info keep.ply --no-detect
# the decoded PLY of a keep-order stream is byte-identical to the input PLY
if cmp -s q.ply keep.ply; then ok; else bad "keep-order decode is not the input file"; fi

# progressive: level 1 of 3 has the level-1 vertex count (58 for two-blobs)
run decode q_auto.slift -o l1.ply --level 1
run info l1.ply --no-detect
if grep -q "^vertices:     58$" out.txt; then ok; else bad "level-1 preview has $(grep '^vertices' out.txt)"; fi

# float input needs a quantization; given one, it round-trips to the grid
run decode q_auto.slift -o f.obj
fails encode f.obj -o f.slift
run encode f.obj -o f.slift --bits 16 -q
run verify f.obj f.slift

# stream info
run info q_auto.slift
if grep -q "decodes:      OK" out.txt; then ok; else bad "info on a stream did not decode it"; fi

# errors: missing input, no structure, wrong scheme, truncated and corrupted streams, mismatching mesh
fails encode nosuch.ply -o x.slift
printf 'OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n3 2 0 3\n' > tet.off
fails encode tet.off -o x.slift
if [ ! -e x.slift ]; then ok; else bad "failed encode left an output file"; fi
fails encode q.ply -o x.slift --scheme loop
fails encode q.ply -o x.slift --scheme nosuch
size=$(wc -c < q_auto.slift)
head -c $((size - 7)) q_auto.slift > trunc.slift
fails decode trunc.slift -o x.ply
if grep -q "truncated" err.txt; then ok; else bad "truncation not reported as such: $(cat err.txt)"; fi
cp q_auto.slift flip.slift
printf '\377' | dd of=flip.slift bs=1 seek=$((size / 2)) conv=notrunc 2>/dev/null
fails decode flip.slift -o x.ply
fails verify t.ply q_auto.slift
fails decode q_auto.slift
"$SUBLIFT" bogus >out.txt 2>err.txt; rc=$?
if [ "$rc" -ne 0 ] && grep -q "^sublift: unknown command 'bogus'" err.txt; then ok; else bad "unknown command: exit $rc"; fi

# the main job
run demo --levels 3 --normal 0
if grep -q "verify: OK" out.txt && grep -q "(the smooth remesh)" out.txt; then ok; else bad "demo --normal 0 did not verify"; fi
smooth=$(sed -n 's/^  sublift (everything counted) *\([0-9]*\) B.*/\1/p' out.txt)
run demo --levels 3
if grep -q "verify: OK" out.txt && grep -q "(the finest 2 normal)" out.txt; then ok; else bad "demo (default) did not verify"; fi
default=$(sed -n 's/^  sublift (everything counted) *\([0-9]*\) B.*/\1/p' out.txt)
if [ -n "$default" ] && [ -n "$smooth" ] && [ "$default" -lt "$smooth" ]; then ok; else bad "demo default: $default B, smooth $smooth B"; fi
# -o into a directory that does not exist: the files are not written, so the demo fails (and says why)
if "$SUBLIFT" demo --levels 2 -o no/such/dir >out.txt 2>err.txt; then bad "demo -o into a missing directory exited 0"
elif grep -q "^sublift demo: cannot create" err.txt; then ok; else bad "demo -o missing dir: $(head -2 err.txt)"; fi
run demo --levels 3 --normal all
if grep -q "verify: OK" out.txt && grep -q "(the finest 3 normal)" out.txt; then ok; else bad "demo --normal did not verify"; fi
normal=$(sed -n 's/^  sublift (everything counted) *\([0-9]*\) B.*/\1/p' out.txt)
if [ -n "$normal" ] && [ -n "$smooth" ] && [ "$normal" -lt "$smooth" ]; then ok; else bad "demo --normal: $normal B, smooth $smooth B"; fi

echo "sh_codec_cli: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
