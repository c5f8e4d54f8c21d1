#!/bin/sh
# get_cgal.sh -- extract CGAL's sample data (Debian package libcgal-demo) into corpus/data/.
# Usage: corpus/get_cgal.sh [DEST]   (default: corpus/data next to this script; git-ignored)
# Extracts data/images/liver.inr.gz and every data/meshes/*.off. Idempotent; exit 1 if the
# archive is missing (install it with: apt-get install libcgal-demo).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
dest=${1:-$here/data}
tarball=${CGAL_DATA_TAR:-/usr/share/doc/libcgal-dev/data.tar.gz}
if [ ! -f "$tarball" ]; then
  echo "get_cgal.sh: $tarball not found (apt-get install libcgal-demo)" >&2
  exit 1
fi
mkdir -p "$dest"
if [ -f "$dest/images/liver.inr.gz" ] && [ -f "$dest/meshes/bunny00.off" ]; then
  exit 0
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/slcgal.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
# --wildcards is GNU tar; the archive paths all start with data/.
tar -xzf "$tarball" -C "$tmp" --wildcards 'data/images/liver.inr.gz' 'data/meshes/*.off'
mkdir -p "$dest/images" "$dest/meshes"
mv "$tmp/data/images/liver.inr.gz" "$dest/images/"
mv "$tmp"/data/meshes/*.off "$dest/meshes/"
n=$(ls "$dest/meshes" | wc -l)
echo "get_cgal.sh: extracted liver.inr.gz and $n meshes into $dest"
