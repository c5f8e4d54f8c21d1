#!/bin/sh
# sh_gltf.sh -- glTF (.glb, .gltf) through the CLI: a stream decoded to glTF and encoded again gives the same
# stream byte for byte (integers and quantization survive), polygons come back as triangles, and damaged or
# hostile files end with one line and exit 1. A CLI built without libtinygltf must say so for glTF names.
SUBLIFT=${SUBLIFT:-build/release/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$(pwd)/$SUBLIFT ;; esac
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sh_gltf: CHECK failed: $*"; }
T=$(mktemp -d "${TMPDIR:-/tmp}/sh_gltf.XXXXXX") || exit 1
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1

# fails CMD ARGS...: exit 1 with exactly one line "sublift CMD: ..." on stderr, and that line matches $WANT
fails() {
  c=$1
  "$SUBLIFT" "$@" >out.txt 2>err.txt; rc=$?
  if [ "$rc" -eq 1 ] && [ "$(wc -l <err.txt)" -eq 1 ] && grep -q "^sublift $c: .*$WANT" err.txt; then ok
  else bad "$*: exit $rc, want 1 and one line with '$WANT': $(head -2 err.txt)"; fi
}

"$SUBLIFT" remesh --preset two-blobs --topology tri --levels 3 -o t.ply >/dev/null 2>&1 || bad "remesh tri"
"$SUBLIFT" remesh --preset two-blobs --topology quad --levels 3 -o q.ply >/dev/null 2>&1 || bad "remesh quad"
"$SUBLIFT" encode t.ply -o t.slift -q && "$SUBLIFT" encode q.ply -o q.slift -q || bad "encode the PLY meshes"

if ! "$SUBLIFT" decode --help | grep -q 'glb'; then
  WANT='without glTF support'
  fails decode t.slift -o t.glb
  fails encode t.glb -o x.slift
  echo "sh_gltf: note: sublift built without libtinygltf: only the refusal is tested"
  echo "sh_gltf: $pass passed, $fail failed"
  [ $fail -eq 0 ]; exit
fi

# round trips: the same integers, the same quantization, hence the same stream
for ext in glb gltf; do
  if "$SUBLIFT" decode t.slift -o "t.$ext" && "$SUBLIFT" encode "t.$ext" -o "t-$ext.slift" -q; then
    if cmp -s t.slift "t-$ext.slift"; then ok; else bad "t.slift -> t.$ext -> stream: not the same bytes"; fi
    if "$SUBLIFT" verify t.ply "t-$ext.slift" >/dev/null; then ok; else bad "verify t.ply t-$ext.slift"; fi
  else
    bad "decode/encode through .$ext"
  fi
done
head -c 4 t.glb | grep -q '^glTF$' && ok || bad ".glb is not binary glTF"
grep -q '"generator": "sublift"' t.gltf && grep -q '"sublift"' t.gltf && ok || bad ".gltf lacks the quantization extras"
# remesh writes glTF too: the same mesh, hence the same stream
if "$SUBLIFT" remesh --preset two-blobs --topology tri --levels 3 -o r.glb >/dev/null 2>&1 &&
   "$SUBLIFT" encode r.glb -o r.slift -q && cmp -s t.slift r.slift; then ok; else bad "remesh -o r.glb"; fi
# --int: the integers without the node transform; the stream then has no quantization
if "$SUBLIFT" decode t.slift -o ti.glb --int && "$SUBLIFT" encode ti.glb -o ti.slift -q &&
   "$SUBLIFT" verify t.ply ti.slift >/dev/null && ! cmp -s t.slift ti.slift; then ok; else bad "--int round trip"; fi

# info, and polygons as fans: the quad mesh comes back as twice as many triangles, without a hierarchy
nf=$(sed -n 's/^element face \([0-9]*\).*/\1/p' q.ply | head -n 1)
"$SUBLIFT" decode q.slift -o q.glb || bad "decode quads to glb"
if "$SUBLIFT" info q.glb >out.txt 2>&1 && grep -qxF "file:         q.glb (glTF)" out.txt &&
   grep -qxF "faces:        $((2 * nf)) ($((6 * nf)) corners)" out.txt && grep -qxF "degrees:      3:$((2 * nf))" out.txt; then ok
else bad "info q.glb: $(head -4 out.txt)"; fi
WANT='no subdivision connectivity'
fails encode q.glb -o x.slift
# a progressive preview (floats) writes and reads back
if "$SUBLIFT" decode t.slift --level 2 -o p.glb && "$SUBLIFT" info p.glb | grep -q '^coordinates:  float'; then ok
else bad "preview to glb"; fi

# damaged and hostile files: one line, exit 1, nothing written. hostile SED WANT: t.gltf edited by SED.
nv=$(sed -n 's/^element vertex \([0-9]*\).*/\1/p' t.ply | head -n 1)
nt=$(sed -n 's/^element face \([0-9]*\).*/\1/p' t.ply | head -n 1)
hostile() {
  WANT=$2
  sed "$1" t.gltf > v.gltf
  if cmp -s t.gltf v.gltf; then bad "edit '$1' changed nothing"; return; fi
  fails encode v.gltf -o v.slift
  if [ -e v.slift ]; then bad "v.slift written for '$WANT'"; rm -f v.slift; else ok; fi
}
hostile "s/\"count\": $nv,/\"count\": 99999999,/" 'do not fit'
hostile 's/"componentType": 5126/"componentType": 5120/' 'component type'
hostile 's/"mode": 4/"mode": 1/' 'only triangles'
hostile 's/"POSITION"/"NORMAL"/' 'no POSITION'
hostile 's/"bufferView": 0,/"bufferView": 7,/' 'no buffer view'
hostile "s/\"count\": $nv,/\"count\": 100,/" 'beyond its 100 vertices'
hostile "s/\"byteLength\": $((12 * nv)),/\"byteLength\": 99999999,/" 'beyond its buffer'
hostile "s/\"count\": $((3 * nt)),/\"count\": $((3 * nt - 1)),/" 'not whole triangles'
hostile 's/"target": 34962/"byteStride": 256, "target": 34962/' '[sS]tride'
hostile 's/"componentType": 5126,/"byteOffset": 4294967296, "componentType": 5126,/' 'do not fit'
hostile 's/"count": [0-9]*,/"count": 0, "byteOffset": 9223372036854775808,/' 'beyond its 0 vertices\|no triangles'
# external buffer files: only regular files beside the .gltf (not a device, not outside its directory)
hostile 's|"uri": "data:[^"]*"|"uri": "/dev/zero"|' 'glTF: not readable'
# a buffer file beside the .gltf is read; one reached through ".." is not
python3 - <<'PY'
import base64, json
g = json.load(open("t.gltf"))
uri = g["buffers"][0]["uri"]
open("t.bin", "wb").write(base64.b64decode(uri.split(",", 1)[1]))
g["buffers"][0]["uri"] = "t.bin"
json.dump(g, open("ext.gltf", "w"))
PY
if "$SUBLIFT" encode ext.gltf -o ext.slift -q && cmp -s t.slift ext.slift; then ok; else bad "external buffer file"; fi
mkdir -p sub && sed 's|"uri": "t.bin"|"uri": "../t.bin"|' ext.gltf > sub/up.gltf
WANT='glTF: not readable'
fails encode sub/up.gltf -o x.slift
# one small accessor referenced by 3000 primitives: refused before it can ask for gigabytes
python3 - <<'PY'
import json
g = json.load(open("t.gltf"))
p = g["meshes"][0]["primitives"][0]
g["meshes"][0]["primitives"] = [dict(p) for _ in range(3000)]
json.dump(g, open("amp.gltf", "w"))
PY
WANT='referenced again and again'
fails encode amp.gltf -o x.slift
# two primitives sharing one POSITION accessor (submeshes of one vertex buffer) share their vertices
python3 - <<'PY'
import json
g = json.load(open("t.gltf"))
p = g["meshes"][0]["primitives"][0]
g["meshes"][0]["primitives"] = [dict(p), dict(p)]
json.dump(g, open("two.gltf", "w"))
PY
if "$SUBLIFT" info two.gltf >out.txt 2>&1 && grep -qxF "vertices:     $nv" out.txt && grep -qxF "faces:        $((2 * nt)) ($((6 * nt)) corners)" out.txt; then ok
else bad "two primitives on one accessor: $(head -3 out.txt)"; fi
WANT='glTF: not readable'
head -c 1000 t.glb > cut.glb; fails encode cut.glb -o x.slift
head -c 3000 t.ply > junk.glb; fails encode junk.glb -o x.slift
: > empty.gltf; fails encode empty.gltf -o x.slift
printf 'glTF\002\000\000\000\377\377\377\377' > hdr.glb; fails encode hdr.glb -o x.slift
WANT='cannot'
fails decode t.slift -o no/such/dir/t.glb

echo "sh_gltf: $pass passed, $fail failed"
[ $fail -eq 0 ]
