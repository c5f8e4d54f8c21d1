#!/bin/sh
# make_liver.sh -- remesh CGAL's liver (data/images/liver.inr.gz, iso 0.5) at several levels and topologies
# into corpus/gen/ (git-ignored). Usage: corpus/make_liver.sh [path/to/sublift]
# Extracts the data first (corpus/get_cgal.sh). Output names: liver_<topology>_L<levels>_b<baseFaces>.ply.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
sublift=${1:-${SUBLIFT:-$here/../build/release/sublift}}
[ -x "$sublift" ] || { echo "make_liver.sh: $sublift not found (run make first)" >&2; exit 1; }
"$here/get_cgal.sh" >/dev/null
liver=$here/data/images/liver.inr.gz
mkdir -p "$here/gen"
# A label volume: prefer the signed-distance label field; older CLIs only have Gaussian smoothing.
if "$sublift" remesh --help 2>/dev/null | grep -q -- '--labels'; then field="--labels --smooth 1"; else field="--smooth 1"; fi
for spec in quad:3:500 quad:4:500 quad:3:2000 tri:3:1000 tri:4:1000 dual:3:500; do
  topo=${spec%%:*}; rest=${spec#*:}; levels=${rest%%:*}; faces=${rest#*:}
  out=$here/gen/liver_${topo}_L${levels}_b${faces}.ply
  echo "== $out"
  # shellcheck disable=SC2086
  "$sublift" remesh "$liver" --iso 0.5 $field --topology "$topo" --levels "$levels" --base-faces "$faces" -o "$out"
done
