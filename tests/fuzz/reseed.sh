#!/bin/sh
# tests/fuzz/reseed.sh -- move the committed decode and frame-info fuzz seeds to the current format version
# (run after `make golden-update`, from the repository root, with the release build made).
# - golden-* (decode): the target's two option bytes, then a golden stream: the one of tests/golden/ whose
#   committed (previous) version the seed held, so run this before committing the new goldens;
# - shear-* and helper-tri5-normal: re-encoded with the CLI from the remeshes they were made of;
# - every other seed that starts with a stream of the previous version (after its option bytes, or at byte 0
#   in frameinfo/) gets the current version byte, and a new Header_CRC where its old one was valid: fuzzed inputs
#   keep their shape, and the fuzzer finds the rest (their coded level payloads now mean something else).
set -eu
S=build/release/sublift
[ -x "$S" ] || { echo "reseed: build the CLI first (make)" >&2; exit 1; }
ver=$(sed -n 's/^#define SL_FORMAT_VERSION \([0-9]*\).*/\1/p' codec/sublift.h)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
D=tests/fuzz/corpus/decode

# re-encoded seeds: option bytes kept, stream replaced
put() { # put SEED STREAM
  head -c 2 "$D/$1" >"$tmp/seed"
  cat "$2" >>"$tmp/seed"
  mv "$tmp/seed" "$D/$1"
}
for f in "$D"/golden-*; do # which golden it held: compared with the committed (previous) goldens
  for g in tests/golden/*.slft; do
    git show "HEAD:$g" >"$tmp/old" 2>/dev/null || continue
    if tail -c +3 "$f" | cmp -s - "$tmp/old"; then put "$(basename "$f")" "$g"; break; fi
  done
done
q() { "$S" remesh --preset two-blobs "$@" >/dev/null; }
q --levels 3 --normal auto -o "$tmp/q3.ply"
q --levels 3 --topology tri --normal auto -o "$tmp/t3.ply"
q --levels 5 --topology tri -o "$tmp/t5.ply"
enc() { "$S" encode "$1" -o "$tmp/a.slift" ${3:-} >/dev/null 2>"$tmp/err" || { cat "$tmp/err" >&2; exit 1; }; put "$2" "$tmp/a.slift"; }
enc "$tmp/q3.ply" shear-details-quad3
enc "$tmp/t3.ply" shear-details-tri3
enc "$tmp/q3.ply" shear-residuals-quad3 "--shear residual"
enc "$tmp/t5.ply" helper-tri5-normal

# the rest: the version byte
python3 - "$ver" "$D" tests/fuzz/corpus/frameinfo <<'EOF'
import os, sys, zlib
ver = int(sys.argv[1])

def header_end(b, at):
    """Offset of Header_CRC in the stream at b[at:], or None where the header does not parse (FORMAT.md Header)."""
    levels = b[at + 7] if len(b) > at + 7 else 0
    i = at + 8 + levels
    for _ in range(3 * (levels + 1)):  # the count varints
        while i < len(b) and b[i] & 128:
            i += 1
        i += 1
    if len(b) > at + 5 and b[at + 5] & 1:  # quantization
        i += 32
    return i if i + 4 <= len(b) else None

moved = fixed = 0
for d, at in ((sys.argv[2], 2), (sys.argv[3], 0)):
    for name in sorted(os.listdir(d)):
        p = os.path.join(d, name)
        b = bytearray(open(p, 'rb').read())
        if b[at:at + 4] != b'SLFT' or len(b) <= at + 4 or b[at + 4] != ver - 1:
            continue
        e = header_end(b, at)
        crc_ok = e is not None and zlib.crc32(b[at:e]) == int.from_bytes(b[e:e + 4], 'little')
        b[at + 4] = ver
        if crc_ok:  # keep a valid Header_CRC valid (it covers the version byte); a broken one stays broken
            b[e:e + 4] = zlib.crc32(b[at:e]).to_bytes(4, 'little')
            fixed += 1
        open(p, 'wb').write(b)
        moved += 1
print('reseed: %d seeds moved to version %d, %d with their Header_CRC rewritten' % (moved, ver, fixed))
EOF
