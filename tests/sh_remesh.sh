#!/bin/sh
# sh_remesh.sh -- `sublift remesh` end to end: presets, determinism, Gaussian files, raw volumes, bad input.
# Every failing run must exit non-zero and leave no output file (nor its .tmp) behind.
SUBLIFT=${SUBLIFT:-build/release/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$(pwd)/$SUBLIFT ;; esac
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sh_remesh: CHECK failed: $*"; }
T=$(mktemp -d "${TMPDIR:-/tmp}/sh_remesh.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1

# expect_ok NAME OUT ARGS...: exit 0 and OUT exists
expect_ok() {
  name=$1; out=$2; shift 2
  if "$SUBLIFT" remesh "$@" >"$name.log" 2>&1 && [ -s "$out" ]; then ok; else bad "$name: $(tail -1 "$name.log")"; fi
}
# expect_fail NAME STATUS ARGS... (-o is part of ARGS): exit STATUS, one-line error, no output file left
expect_fail() {
  name=$1; want=$2; shift 2
  rm -f out.ply out.ply.tmp
  "$SUBLIFT" remesh "$@" >"$name.log" 2>&1; rc=$?
  lines=$(wc -l <"$name.log")
  if [ "$rc" -eq "$want" ] && [ ! -e out.ply ] && [ ! -e out.ply.tmp ] && [ "$lines" -eq 1 ] &&
     grep -q '^sublift remesh: ' "$name.log"; then ok
  else bad "$name: exit $rc (want $want), $lines lines: $(head -1 "$name.log")"; fi
}

# help
if "$SUBLIFT" remesh --help | grep -q 'usage: sublift remesh'; then ok; else bad "--help"; fi

# presets: the paper's count, determinism (byte-identical runs), quantization comment
expect_ok two-blobs a.ply --preset two-blobs -o a.ply
grep -q '14338 vertices, 28672 edges, 14336 faces, 1 component, genus 0' two-blobs.log && ok || bad "two-blobs report"
grep -q '^projection  0 of 14338 vertices not converged' two-blobs.log && ok || bad "two-blobs convergence"
expect_ok two-blobs-again b.ply --preset two-blobs -o b.ply
cmp -s a.ply b.ply && ok || bad "two runs differ"
grep -a -q '^comment sublift quant origin 0 0 0 step 0.00016651092223153954$' a.ply && ok || bad "quant comment"
grep -a -q '^property int x$' a.ply && ok || bad "int32 coordinates"
expect_ok five-quad c.ply --preset five-blobs --levels 5 -o c.ply
grep -q '14338 vertices' five-quad.log && ok || bad "five-blobs count"
expect_ok five-tri d.ply --preset five-blobs --topology tri --levels 4 --normal 0 -o d.ply
grep -q '2562 vertices, 7680 edges, 5120 faces' five-tri.log && ok || bad "five-blobs tri counts"
expect_ok two-dual e.ply --preset two-blobs --topology dual --levels 3 -o e.ply
grep -q '896 vertices, 1792 edges, 898 faces' two-dual.log && ok || bad "two-blobs dual counts"
expect_ok bits f.ply --preset two-blobs --levels 2 --bits 10 --normal 0 -o f.ply
grep -a -q '^comment sublift quant origin -1.8' f.ply && ok || bad "bits origin = bbox min"
expect_ok step g.ply --preset two-blobs --levels 2 --step 0.001 -o g.ply
grep -q 'quantization step 0.001, origin 0 0 0' step.log && ok || bad "fixed step"

# a Gaussian list with an automatic base mesh
printf '# two blobs\n-1 0 0 1 1\n1 0 0 1 1\n' >two.txt
expect_ok gaussians h.ply --gaussians two.txt --levels 2 -o h.ply
grep -q '1 component, genus 0' gaussians.log && ok || bad "gaussians: one genus-0 component"

# a raw uint8 volume: a ball of radius 6 voxels (values 1 outside, 200 inside)
LC_ALL=C awk 'BEGIN{n=20; for(z=0;z<n;z++)for(y=0;y<n;y++)for(x=0;x<n;x++){d=(x-9.5)^2+(y-9.5)^2+(z-9.5)^2; printf "%c", (d<36)?200:1}}' >ball.raw
expect_ok raw i.ply --raw ball.raw --dims 20,20,20 --type uint8 --iso 100 --levels 2 -o i.ply
grep -q '1 component, genus 0' raw.log && ok || bad "raw ball: one genus-0 component"

# normal remeshing: same counts; auto keeps the smallest stream, so never larger than the smooth remesh
expect_ok normal-all j.ply --preset five-blobs --topology tri --levels 4 --normal all -o j.ply
grep -q '2562 vertices, 7680 edges, 5120 faces' normal-all.log && ok || bad "normal: counts"
grep -q '^projection  0 of 2562 vertices not converged' normal-all.log && ok || bad "normal: convergence"
cmp -s d.ply j.ply && bad "normal: same bytes as the smooth remesh" || ok
expect_ok normal-auto k.ply --preset five-blobs --topology tri --levels 4 --normal auto -o k.ply
grep -q '^normal      --normal auto chose [0-4] of 4 levels' normal-auto.log && ok || bad "normal auto: choice reported"
if "$SUBLIFT" encode d.ply -o d.slift >/dev/null 2>&1 && "$SUBLIFT" encode k.ply -o k.slift >/dev/null 2>&1 &&
   "$SUBLIFT" verify k.ply k.slift >/dev/null 2>&1 &&
   [ "$(wc -c <k.slift)" -le "$(wc -c <d.slift)" ]; then ok
else bad "normal auto: $(wc -c <k.slift 2>/dev/null) bytes, smooth remesh $(wc -c <d.slift 2>/dev/null)"; fi
expect_ok normal-2 l.ply --preset five-blobs --topology quad --levels 3 --normal 2 -o l.ply
expect_ok normal-0 m.ply --preset five-blobs --topology quad --levels 3 --normal 0 -o m.ply
# the default: the finest two levels normal (dual: one), reported as such
expect_ok normal-default n.ply --preset five-blobs --topology quad --levels 3 -o n.ply
cmp -s l.ply n.ply && ok || bad "the default is --normal 2"
cmp -s m.ply n.ply && bad "the default is the smooth remesh" || ok
grep -q '^normal      the finest 2 of 3 levels' normal-default.log && ok || bad "default: normal levels not reported"
expect_ok normal-default-dual q.ply --preset two-blobs --topology dual --levels 3 -o q.ply
expect_ok normal-1-dual r.ply --preset two-blobs --topology dual --levels 3 --normal 1 -o r.ply
cmp -s q.ply r.ply && ok || bad "the dual default is --normal 1"
expect_ok normal-default-l1 s.ply --preset two-blobs --levels 1 -o s.ply
grep -q '^normal      the finest 1 of 1 levels' normal-default-l1.log && ok || bad "default at 1 level: not 1 normal level"
# dual: auto skips the remeshes whose vertices stray more than two grid steps from the surface
expect_ok normal-dual o.ply --preset two-blobs --topology dual --levels 5 --normal auto -o o.ply
grep -q '^normal      --normal auto chose [0-5] of 5 levels' normal-dual.log && ok || bad "normal dual: choice reported"
grep -q 'skipped' normal-dual.log && ok || bad "normal dual: no remesh skipped"
expect_ok smooth-dual p.ply --preset two-blobs --topology dual --levels 5 --normal 0 -o p.ply
if "$SUBLIFT" encode o.ply -o o.slift >/dev/null 2>&1 && "$SUBLIFT" encode p.ply -o p.slift >/dev/null 2>&1 &&
   "$SUBLIFT" verify o.ply o.slift >/dev/null 2>&1 && [ "$(wc -c <o.slift)" -lt "$(wc -c <p.slift)" ]; then ok
else bad "normal dual: $(wc -c <o.slift 2>/dev/null) bytes, smooth remesh $(wc -c <p.slift 2>/dev/null)"; fi

# bad input: usage errors (exit 2) and runtime errors (exit 1)
expect_fail normal-bad 2 --preset two-blobs --normal sideways -o out.ply
expect_fail normal-levels 2 --preset two-blobs --normal 13 -o out.ply
expect_fail no-source 2 -o out.ply
expect_fail two-sources 2 --preset two-blobs --gaussians two.txt -o out.ply
expect_fail no-output 2 --preset two-blobs
expect_fail bad-levels 2 --preset two-blobs --levels 99 -o out.ply
expect_fail bad-topology 2 --preset two-blobs --topology hex -o out.ply
expect_fail bad-bits 2 --preset two-blobs --bits 0 -o out.ply
expect_fail bits-and-step 2 --preset two-blobs --bits 8 --step 0.1 -o out.ply
expect_fail bad-step 2 --preset two-blobs --step -1 -o out.ply
expect_fail bad-iso 2 --preset two-blobs --iso abc -o out.ply
expect_fail unknown-option 2 --preset two-blobs --frobnicate 1 -o out.ply
expect_fail missing-value 2 --preset two-blobs -o
expect_fail raw-no-dims 2 --raw ball.raw --type uint8 -o out.ply
expect_fail raw-bad-type 2 --raw ball.raw --dims 20,20,20 --type int64 -o out.ply
expect_fail raw-bad-dims 2 --raw ball.raw --dims 20,20 --type uint8 -o out.ply
expect_fail unknown-preset 1 --preset three-blobs -o out.ply
expect_fail missing-gaussians 1 --gaussians nonexistent.txt -o out.ply
printf '1 2 3\n' >broken.txt
expect_fail broken-gaussians 1 --gaussians broken.txt -o out.ply
expect_fail missing-volume 1 nonexistent.inr.gz -o out.ply
expect_fail raw-short 1 --raw ball.raw --dims 21,20,20 --type uint8 -o out.ply
expect_fail iso-no-surface 1 --preset two-blobs --iso 5 -o out.ply
expect_fail gauss-no-surface 1 --gaussians two.txt --iso 7 -o out.ply
expect_fail raw-no-surface 1 --raw ball.raw --dims 20,20,20 --type uint8 --iso 250 -o out.ply
expect_fail too-fine-step 1 --preset two-blobs --levels 1 --step 1e-9 -o out.ply
expect_fail unwritable 1 --preset two-blobs --levels 1 -o nonexistent-dir/out.ply
# an existing output is left untouched by a failing run
printf 'keep\n' >out.ply
"$SUBLIFT" remesh --preset two-blobs --iso 5 -o out.ply >/dev/null 2>&1
[ "$(cat out.ply)" = keep ] && [ ! -e out.ply.tmp ] && ok || bad "existing output clobbered"

echo "sh_remesh: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
