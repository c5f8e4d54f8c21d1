#!/bin/sh
# bench/run.sh -- sublift against Draco on the same integer meshes (issue 6); `make bench` runs it,
# `make bench-large` runs it with LARGE=1 (adds the >= 1M-vertex meshes).
#
# Environment: BUILD (build dir holding bench/b_codec and bench/bx_draco; default build/release),
#   SUBLIFT (the CLI, default $BUILD/sublift), LARGE=1, RUNS (max timed runs per figure, default 20),
#   BUDGET (seconds of timed runs per figure, default 0.5), OUT (default bench/results), BEST=1 (also
#   time sublift's exhaustive encoder search, sl_cParams.best: slow).
# Steps: generate the corpus into corpus/gen/bench/ (git-ignored; regenerated when the command or the
# generator binary changes), then per mesh: raw/gzip -9/xz -9 sizes of the binary PLY, draco_encoder -cl 10
# (decoded and checked by bx_draco), Draco in process at levels 0..10 (timed at 0, 7, 10), sublift in process for every
# applicable scheme, and Draco best against `sublift encode`'s stream decoded alternately (bx_draco --pair);
# then every other bench program ($BUILD/bench/b_*, Markdown on stdout, LARGE passed
# on); finally bench/report.py writes bench.md, bench.csv and bench.svg into $OUT.
# A corpus mesh whose generator fails is skipped with a note. The exit status is non-zero if any codec
# failed to reproduce a mesh exactly (the report is still written and marks it).
set -u
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root" || exit 1
BUILD=${BUILD:-build/release}
SUBLIFT=${SUBLIFT:-$BUILD/sublift}
LARGE=${LARGE:-0}
RUNS=${RUNS:-20}
BUDGET=${BUDGET:-0.5}
OUT=${OUT:-bench/results}
gen=corpus/gen/bench
tmp=$OUT/run.tmp
BX=$BUILD/bench/bx_draco
BC=$BUILD/bench/b_codec
OMGEN=$BUILD/corpus/om_gen
mkdir -p "$gen" "$tmp"
rm -f "$tmp"/*.csv "$tmp"/*.drc "$tmp"/notes.txt "$tmp"/extra-*
status=0
note() { echo "bench: $*" >&2; echo "$*" >> "$tmp/notes.txt"; }
t_start=$(date +%s)

# ---- tools ------------------------------------------------------------------------------------------
have_draco=0
if [ -x "$BX" ]; then
  if "$BX" --selftest > "$tmp/selftest.txt" 2>&1; then have_draco=1
  else cat "$tmp/selftest.txt" >&2; note "bx_draco --selftest failed: Draco rows omitted"; status=1; fi
else
  note "no Draco harness ($BX): apt-get install libdraco-dev draco, then make bench"
fi
command -v draco_encoder > /dev/null 2>&1 || note "draco_encoder not found (apt-get install draco): no CLI cross-check"
[ -x "$BC" ] || note "no sublift bench program ($BC): sublift rows omitted"
if [ -d /usr/include/OpenMesh ] && { [ ! -x "$OMGEN" ] || [ corpus/om_gen.cpp -nt "$OMGEN" ] || [ bench/bench_util.h -nt "$OMGEN" ]; }; then
  mkdir -p "$(dirname "$OMGEN")"
  ${CXX:-c++} -std=c++17 -O2 -w -Ibench corpus/om_gen.cpp -lOpenMeshTools -lOpenMeshCore -o "$OMGEN" ||
    note "building corpus/om_gen.cpp failed"
fi
if [ -f /usr/share/doc/libcgal-dev/data.tar.gz ] || [ -n "${CGAL_DATA_TAR:-}" ]; then
  corpus/get_cgal.sh > /dev/null || note "corpus/get_cgal.sh failed"
else
  note "CGAL data missing (apt-get install libcgal-demo): no liver or OpenMesh meshes"
fi

# ---- corpus -----------------------------------------------------------------------------------------
# mk NAME GENERATOR ARGS...: (re)generate $gen/NAME.ply and list it in corpus.txt.
: > "$tmp/corpus.txt"
mk() {
  name=$1; shift
  bin=$1
  stamp="$* $(cksum < "$bin" 2> /dev/null)"
  if [ ! -s "$gen/$name.ply" ] || [ "$(cat "$gen/$name.cmd" 2> /dev/null)" != "$stamp" ]; then
    rm -f "$gen/$name.ply" "$gen/$name.cmd"
    t0=$(date +%s)
    if "$@" -o "$gen/$name.ply.tmp" > "$gen/$name.log" 2>&1 && mv "$gen/$name.ply.tmp" "$gen/$name.ply"; then
      printf '%s\n' "$stamp" > "$gen/$name.cmd"
      echo "bench: generated $name ($(($(date +%s) - t0)) s)" >&2
    else
      rm -f "$gen/$name.ply.tmp"
      note "corpus: $name skipped: $(tail -n 1 "$gen/$name.log")"
      return 0
    fi
  fi
  echo "$name $gen/$name.ply" >> "$tmp/corpus.txt"
}
mk_om() { # NAME loop|cc LEVELS BASE.off (om_gen takes the output path last, not -o)
  name=$1; kind=$2; lv=$3; base=$4
  [ -x "$OMGEN" ] && [ -f "$base" ] || { note "corpus: $name skipped (no OpenMesh or no $base)"; return 0; }
  stamp="$kind $lv 16 $base $(cksum < "$OMGEN")"
  if [ ! -s "$gen/$name.ply" ] || [ "$(cat "$gen/$name.cmd" 2> /dev/null)" != "$stamp" ]; then
    if "$OMGEN" "$kind" "$lv" 16 "$base" "$gen/$name.ply" > "$gen/$name.log" 2>&1; then
      printf '%s\n' "$stamp" > "$gen/$name.cmd"
    else
      rm -f "$gen/$name.ply"; note "corpus: $name skipped: $(tail -n 1 "$gen/$name.log")"; return 0
    fi
  fi
  echo "$name $gen/$name.ply" >> "$tmp/corpus.txt"
}

# the smooth remeshes (--normal 0): what a lossless coder must spend on a given remesh
S=$SUBLIFT
liver=corpus/data/images/liver.inr.gz
for preset in two-blobs five-blobs; do
  for topo in quad tri dual; do mk "$preset-$topo-5" "$S" remesh --preset "$preset" --topology "$topo" --levels 5 --normal 0; done
done
mk two-blobs-quad-6 "$S" remesh --preset two-blobs --levels 6 --normal 0
mk two-blobs-quad-7 "$S" remesh --preset two-blobs --levels 7 --normal 0
if [ -f "$liver" ]; then
  # a segmentation: remesh the label field (signed distance, smoothed 2 voxels); 16 and 12 bits
  mk liver-quad-3 "$S" remesh "$liver" --labels --topology quad --levels 3 --normal 0
  mk liver-quad-3-b12 "$S" remesh "$liver" --labels --topology quad --levels 3 --bits 12 --normal 0
  mk liver-quad-3-b2000 "$S" remesh "$liver" --labels --topology quad --levels 3 --base-faces 2000 --bits 12 --normal 0
  mk liver-tri-3 "$S" remesh "$liver" --labels --topology tri --levels 3 --normal 0
  mk liver-dual-3 "$S" remesh "$liver" --labels --topology dual --levels 3 --bits 12 --normal 0
fi
# normal remeshes (remesh --normal auto): the finest levels' new vertices on their normal lines, so that each
# codes as one number; the same surfaces, quanta and connectivity as the smooth remeshes above
for preset in two-blobs five-blobs; do
  for topo in quad tri dual; do mk "$preset-$topo-5-normal" "$S" remesh --preset "$preset" --topology "$topo" --levels 5 --normal auto; done
done
mk two-blobs-quad-7-normal "$S" remesh --preset two-blobs --levels 7 --normal auto
if [ -f "$liver" ]; then
  mk liver-quad-3-normal "$S" remesh "$liver" --labels --topology quad --levels 3 --normal auto
  mk liver-quad-3-b12-normal "$S" remesh "$liver" --labels --topology quad --levels 3 --bits 12 --normal auto
  mk liver-quad-3-b2000-normal "$S" remesh "$liver" --labels --topology quad --levels 3 --base-faces 2000 --bits 12 --normal auto
  mk liver-tri-3-normal "$S" remesh "$liver" --labels --topology tri --levels 3 --normal auto
  mk liver-dual-3-normal "$S" remesh "$liver" --labels --topology dual --levels 3 --bits 12 --normal auto
fi
M=corpus/data/meshes
mk_om elephant-loop-2 loop 2 "$M/elephant.off"
mk_om cow-cc-2 cc 2 "$M/cow.off"
mk_om dtorus-cc-3 cc 3 "$M/double-torus-example.off"
if [ "$LARGE" = 1 ]; then
  mk two-blobs-quad-8 "$S" remesh --preset two-blobs --levels 8 --normal 0
  mk two-blobs-quad-9 "$S" remesh --preset two-blobs --levels 9 --normal 0
  mk five-blobs-quad-8 "$S" remesh --preset five-blobs --levels 8 --normal 0
  mk two-blobs-tri-8 "$S" remesh --preset two-blobs --topology tri --levels 8 --normal 0
  if [ -f "$liver" ]; then
    mk liver-quad-5 "$S" remesh "$liver" --labels --topology quad --levels 5 --bits 12 --normal 0
    mk liver-tri-5 "$S" remesh "$liver" --labels --topology tri --levels 5 --bits 12 --normal 0
  fi
  mk_om elephant-loop-4 loop 4 "$M/elephant.off"
  mk_om cow-cc-4 cc 4 "$M/cow.off"
fi

# ---- measurements -----------------------------------------------------------------------------------
echo "mesh,path,V,F,raw,gzip,xz,cli_bytes,cli_verified" > "$tmp/meta.csv"
dh=--no-header; sh=--no-header
best=; [ "${BEST:-0}" = 1 ] && best=--best
echo "codec,mesh,V,F,scheme,level,bytes,enc_ms,dec_ms,enc_kib,dec_kib,verified" > "$tmp/rows.csv"
while read -r name ply; do
  # V and F from the PLY header.
  V=$(head -c 4096 "$ply" | sed -n 's/^element vertex \([0-9]*\).*/\1/p' | head -n 1)
  F=$(head -c 4096 "$ply" | sed -n 's/^element face \([0-9]*\).*/\1/p' | head -n 1)
  raw=$(wc -c < "$ply" | tr -d ' ')
  gz=$(gzip -9 -c "$ply" | wc -c | tr -d ' ')
  xzs=$(xz -9 -T1 -c "$ply" | wc -c | tr -d ' ')
  cli=; cliok=
  if [ $have_draco = 1 ] && command -v draco_encoder > /dev/null 2>&1; then
    if draco_encoder -i "$ply" -o "$tmp/$name.drc" -cl 10 > "$tmp/$name.cli.log" 2>&1; then
      cli=$(wc -c < "$tmp/$name.drc" | tr -d ' ')
      if "$BX" --no-header --check-drc "$tmp/$name.drc" "$name=$ply" > /dev/null; then cliok=1; else cliok=0; fi  # reported as NOT lossless in the table
    else
      note "$name: draco_encoder failed: $(tail -n 1 "$tmp/$name.cli.log")"
    fi
  fi
  echo "$name,$ply,$V,$F,$raw,$gz,$xzs,$cli,$cliok" >> "$tmp/meta.csv"
  # Big meshes get fewer Draco levels and runs, to keep `make bench` within minutes.
  lv=0-10; tl=0,7,10; n=$RUNS
  if [ "${V:-0}" -gt 100000 ]; then lv=0,7,10; tl=7,10; n=3; fi
  if [ "${V:-0}" -gt 500000 ]; then n=1; fi
  echo "bench: $name ($V vertices)" >&2
  if [ $have_draco = 1 ]; then
    "$BX" $dh -n "$n" -t "$BUDGET" -l "$lv" -T "$tl" "$name=$ply" >> "$tmp/rows.csv" || note "bx_draco reported errors for $name (see the tables)"
  fi
  if [ -x "$BC" ]; then
    "$BC" $sh $best -n "$n" -t "$BUDGET" "$name=$ply" >> "$tmp/rows.csv" || status=1
  fi
  # the decode speed of the summary: Draco best and sublift's default stream decoded alternately in one process;
  # decodes only, so up to RUNS pairs below 500k vertices (3 runs left the 123k-vertex liver's figure 20% noisy)
  pn=$n
  if [ "${V:-0}" -le 500000 ]; then pn=$RUNS; fi
  if [ $have_draco = 1 ] && "$S" encode "$ply" -o "$tmp/$name.slift" > /dev/null 2>&1; then
    "$BX" --no-header --pair "$tmp/$name.slift" -n "$pn" -t "$BUDGET" -l "$lv" "$name=$ply" >> "$tmp/rows.csv" ||
      note "bx_draco --pair reported errors for $name"
    rm -f "$tmp/$name.slift"
  fi
done < "$tmp/corpus.txt"

# ---- the other benchmark programs (bench/b_*.c print their own Markdown; appended to bench.md) ------
for b in "$BUILD"/bench/b_*; do
  case $b in *.o | *.d | */b_codec) continue ;; esac
  [ -x "$b" ] || continue
  n=$(basename "$b")
  echo "bench: $n" >&2
  if ! LARGE=$LARGE CORPUS="$tmp/corpus.txt" "$b" > "$tmp/extra-$n.md" 2> "$tmp/extra-$n.err"; then
    note "$n failed: $(tail -n 1 "$tmp/extra-$n.err")"
    status=1
  fi
done

# ---- report -----------------------------------------------------------------------------------------
{
  echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "host: $(uname -srm), $(grep -m1 'model name' /proc/cpuinfo 2> /dev/null | sed 's/.*: //'), $(nproc 2> /dev/null) cpus"
  echo "draco: $(dpkg-query -W -f '${Version}' libdraco-dev 2> /dev/null || echo unknown)"
  echo "compiler: $(${CC:-cc} --version 2> /dev/null | head -n 1)"
  echo "runs: best of up to $RUNS timed runs (after one warm-up) within ${BUDGET} s per figure, at least 5; 3 runs above 100k vertices, 1 above 500k (the paired decodes: up to $RUNS pairs up to 500k vertices)"
  echo "elapsed: $(($(date +%s) - t_start)) s"
} > "$tmp/env.txt"
python3 bench/report.py "$tmp" "$OUT" || status=1
echo "bench: wrote $OUT/bench.md, $OUT/bench.csv, $OUT/bench.svg ($(($(date +%s) - t_start)) s)" >&2
exit $status
