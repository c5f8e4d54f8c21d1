#!/bin/sh
# sh_liver.sh -- issue 3 liver acceptance: CGAL's segmented CT liver (Debian libcgal-demo) remeshed at iso 0.5
# into a closed manifold at 3 levels, >= 99.9% of vertices converged, max residual <= 0.05 voxel, <= 0.1% of
# the faces folded (asserted by `t_volume --liver`, label smoothing 2 voxels as the CLI's default), plus the CLI end to end. Skips (0 passed, 0 failed) only when the CGAL
# data is absent.
root=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${BUILD:-build/release}
case $BUILD in /*) ;; *) BUILD=$root/$BUILD ;; esac
SUBLIFT=${SUBLIFT:-$BUILD/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$root/$SUBLIFT ;; esac
liver=$root/corpus/data/images/liver.inr.gz
tarball=${CGAL_DATA_TAR:-/usr/share/doc/libcgal-dev/data.tar.gz}
passed=0; failed=0
ok()   { passed=$((passed + 1)); }
bad()  { failed=$((failed + 1)); echo "sh_liver: FAILED: $*"; }
if [ ! -f "$liver" ]; then
  if [ ! -f "$tarball" ]; then
    echo "sh_liver: note: skipped, CGAL data absent ($tarball; apt-get install libcgal-demo)"
    echo "sh_liver: 0 passed, 0 failed"
    exit 0
  fi
  if "$root/corpus/get_cgal.sh" >/dev/null; then ok; else bad "corpus/get_cgal.sh"; fi
fi
[ -f "$liver" ] || { echo "sh_liver: $passed passed, $((failed + 1)) failed"; exit 1; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/sh_liver.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
# A build without zlib cannot read .inr.gz (clear error): test on a decompressed copy instead.
if "$BUILD/tests/t_volume" --open "$liver" 2>&1 | grep -q 'built without zlib'; then
  echo "sh_liver: note: built without zlib, using a decompressed copy"
  gzip -dc "$liver" >"$tmp/liver.inr" || { echo "sh_liver: $passed passed, $((failed + 1)) failed"; exit 1; }
  liver=$tmp/liver.inr
fi

# API-level acceptance at three sizes: t_volume prints its figures and "liver: N passed, N failed".
for args in "2.0 500:3 500:4 2000:3"; do
  out=$("$BUILD/tests/t_volume" --liver "$liver" $args 2>&1); rc=$?
  printf '%s\n' "$out" | grep -v ' passed, '
  if [ $rc -eq 0 ]; then ok; else bad "t_volume --liver $args"; printf '%s\n' "$out" | tail -3; fi
done

# CLI end to end (volume path: INRIMAGE reader, automatic base, remesh, PLY writer).
labels=
if "$SUBLIFT" remesh --help 2>/dev/null | grep -q -- '--labels'; then labels=--labels; else labels="--smooth 1"; fi
if "$SUBLIFT" remesh "$liver" --iso 0.5 $labels --levels 3 --base-faces 500 -o "$tmp/liver.ply" >"$tmp/report" 2>&1 &&
   [ -s "$tmp/liver.ply" ]; then ok; else bad "sublift remesh liver ($labels)"; tail -3 "$tmp/report"; fi
# an iso value above every voxel (and any overshoot of the spline): no surface, non-zero exit, one-line error, no output file
if "$SUBLIFT" remesh "$liver" --iso 1000 --levels 1 -o "$tmp/none.ply" >"$tmp/err" 2>&1; then
  bad "iso 1000 accepted"
else
  if [ ! -e "$tmp/none.ply" ] && [ "$(grep -c . "$tmp/err")" -ge 1 ]; then ok; else bad "iso 1000: output left or no message"; fi
fi
echo "sh_liver: $passed passed, $failed failed"
[ $failed -eq 0 ]
