/* fuzz_roundtrip.c -- libFuzzer target: data -> a small refined mesh -> encode -> decode -> must be equal.
 * Input bytes: 0 base shape, 1 topology (bits 0-1), levels (bits 2-3, 1..4), keep-order (bit 4), shuffled
 * vertex/face order and face rotations (bit 5), exhaustive scheme search (bit 6); 2 scheme (auto or one of
 * the topology's schemes); 3 coordinate mode (bits 0-1: uniform, smooth + noise, extremes, raw bytes) and
 * range (bits 2-6: up to 2^24); the rest seeds the coordinates.
 * Properties: the encoder accepts every such mesh; its size is within sl_compressBound; sl_compress into an
 * exact buffer gives the same bytes and one byte less is SL_ERR_DST_SMALL (up to 800 vertices); the frame
 * info matches what the encoder reports; decoding gives every coordinate and face back (exact arrays with
 * keep-order, the same mesh up to order otherwise); the progressive decoder's finest level is the one-shot
 * result. */
#include <stdint.h>
#include <string.h>
#include "../t_gen.h"
#include "fuzz_util.h"
#include "mesh_hier.h"
#include "sublift.h"

static uint64_t fzr_rand(uint64_t *s) { /* splitmix64 */
  uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

static int fzr_base(mesh_Mesh *b, int shape, int param) {
  switch (shape % 9) {
    case 0: return tg_tetra(b);
    case 1: return tg_cube(b);
    case 2: return tg_octa(b);
    case 3: return tg_icosa(b);
    case 4: return tg_prism(b, 3 + (uint32_t)(param % 6));
    case 5: return tg_grid(b, 1 + (uint32_t)(param % 3), 1 + (uint32_t)(param / 3 % 3));
    case 6: return tg_torus(b, 3 + (uint32_t)(param % 2), 3 + (uint32_t)(param / 2 % 2));
    case 7: return tg_voxelRing(b);
    default: return tg_genus2(b);
  }
}

static const int k_fzrQuad[] = {SL_SCHEME_AUTO, SL_SCHEME_LINEAR, SL_SCHEME_CUBIC, SL_SCHEME_QUINTIC,
                                SL_SCHEME_CATMULL_CLARK, SL_SCHEME_INTERP_QUAD};
static const int k_fzrTri[] = {SL_SCHEME_AUTO, SL_SCHEME_LOOP, SL_SCHEME_INTERP_TRI};
static const int k_fzrDual[] = {SL_SCHEME_AUTO, SL_SCHEME_DOO_SABIN, SL_SCHEME_INTERP_DUAL};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 4) return 0;
  uint64_t seed = 0x5eed;
  for (size_t i = 0; i < size; i++) seed = fz_mix(seed, data[i]);
  int shape = data[0] % 9, topo = 1 + (data[1] & 3) % 3, L = 1 + ((data[1] >> 2) & 3);
  int keep = (data[1] >> 4) & 1, shuffle = (data[1] >> 5) & 1, best = (data[1] >> 6) & 1;
  int mode = data[3] & 3, bits = ((data[3] >> 2) & 31) % 25;
  int32_t range = (int32_t)1 << bits;
  const uint8_t *raw = data + 4;
  size_t nraw = size - 4;
  if (topo == LIFT_TOPO_DUAL && shape == 5) topo = LIFT_TOPO_QUAD; /* Doo-Sabin needs a closed base */
  const int *list = topo == LIFT_TOPO_QUAD ? k_fzrQuad : topo == LIFT_TOPO_TRI ? k_fzrTri : k_fzrDual;
  int nlist = topo == LIFT_TOPO_QUAD ? 6 : topo == LIFT_TOPO_TRI ? 3 : 3;
  int scheme = list[data[2] % nlist];

  mesh_Mesh b0, base;
  memset(&b0, 0, sizeof b0);
  memset(&base, 0, sizeof base);
  FZ_REQUIRE(fzr_base(&b0, shape, data[0] / 9) == 0, "base");
  if (topo == LIFT_TOPO_TRI) {
    FZ_REQUIRE(tg_triangulate(&base, &b0) == 0, "triangulate");
    mesh_free(&b0);
  } else {
    base = b0;
  }
  mesh_Hier h;
  mesh_Err err;
  for (;; L--) { /* at most ~3k vertices: keeps the target fast */
    FZ_REQUIRE(mesh_buildHier(&h, (lift_Topology)topo, L, base.nv, base.nf, base.faceStart, base.faceIdx, 0, &err) == 0,
               "hierarchy: %s", err.msg);
    if (L == 1 || h.nVerts[L] <= 3000) break;
    mesh_freeHier(&h);
  }
  const lift_Csr *f = mesh_hierFaces(&h, L);
  uint32_t nv = h.nVerts[L], nf = f->rows, nc = f->start[nf];
  int32_t *pos = malloc(12 * (size_t)nv);
  uint32_t *fs = malloc(4 * ((size_t)nf + 1)), *fx = malloc(4 * (size_t)nc), *perm = malloc(4 * (size_t)nv);
  uint32_t *forder = malloc(4 * (size_t)nf);
  FZ_REQUIRE(pos && fs && fx && perm && forder, "malloc");
  for (size_t i = 0; i < 3 * (size_t)nv; i++) {
    int64_t v;
    uint64_t r = fzr_rand(&seed);
    if (mode == 0) v = (int64_t)(r % (2 * (uint64_t)range + 1)) - range;
    else if (mode == 1) v = (int64_t)((i * 2654435761u) % 2001) - 1000 + (int64_t)(r % 7) - 3;
    else if (mode == 2) v = r & 1 ? range : -(int64_t)range;
    else v = nraw ? (int64_t)(int8_t)raw[i % nraw] * ((int64_t)range >> 7 > 0 ? (int64_t)range >> 7 : 1) : 0;
    if (v > SL_MAX_COORD) v = SL_MAX_COORD;
    if (v < -SL_MAX_COORD) v = -SL_MAX_COORD;
    pos[i] = (int32_t)v;
  }
  /* input vertex i is hierarchy slot perm[i]; input face j is hierarchy face forder[j], rotated */
  for (uint32_t i = 0; i < nv; i++) perm[i] = i;
  for (uint32_t j = 0; j < nf; j++) forder[j] = j;
  if (shuffle) {
    for (uint32_t i = nv; i > 1; i--) {
      uint32_t k = (uint32_t)(fzr_rand(&seed) % i), t = perm[i - 1];
      perm[i - 1] = perm[k], perm[k] = t;
    }
    for (uint32_t j = nf; j > 1; j--) {
      uint32_t k = (uint32_t)(fzr_rand(&seed) % j), t = forder[j - 1];
      forder[j - 1] = forder[k], forder[k] = t;
    }
  }
  uint32_t *inv = malloc(4 * (size_t)nv + 4);
  FZ_REQUIRE(inv != NULL, "malloc");
  for (uint32_t i = 0; i < nv; i++) inv[perm[i]] = i;
  int32_t *ipos = malloc(12 * (size_t)nv);
  FZ_REQUIRE(ipos != NULL, "malloc");
  for (uint32_t i = 0; i < nv; i++) memcpy(ipos + 3 * (size_t)i, pos + 3 * (size_t)perm[i], 12);
  uint32_t c = 0;
  for (uint32_t j = 0; j < nf; j++) {
    uint32_t g = forder[j], a = f->start[g], deg = f->start[g + 1] - a;
    uint32_t rot = shuffle ? (uint32_t)(fzr_rand(&seed) % deg) : 0;
    fs[j] = c;
    for (uint32_t t = 0; t < deg; t++) fx[c++] = inv[f->idx[a + (rot + t) % deg]];
  }
  fs[nf] = c;
  mesh_freeHier(&h);
  mesh_free(&base);
  free(inv);
  free(pos);
  free(perm);
  free(forder);

  sl_Mesh m;
  memset(&m, 0, sizeof m);
  m.vertexCount = nv;
  m.pos = ipos;
  m.faceCount = nf;
  m.faceStart = fs;
  m.faceIndex = fx;
  sl_cParams p;
  sl_defaultCParams(&p);
  p.scheme = scheme;
  p.topology = topo;
  p.keepOrder = keep;
  p.best = best && nv <= 1500; /* the exhaustive search is slow; small meshes cover its code */
  void *buf = NULL;
  size_t n = 0;
  char why[256] = "";
  sl_encodeInfo info;
  int rc = sl_compressAlloc(&buf, &n, &m, &p, &info, why, sizeof why);
  FZ_REQUIRE(rc == SL_OK, "encode (shape %d topo %d L %d scheme %d mode %d bits %d): %s: %s", shape, topo, L, scheme,
             mode, bits, sl_errorName(rc), why);
  FZ_REQUIRE(n == info.totalBytes && n <= sl_compressBound(&m), "size %zu, info %zu, bound %zu", n, info.totalBytes,
             sl_compressBound(&m));
  if (nv <= 800) { /* two more encodes: small meshes only (time) */
    uint8_t *exact = malloc(n);
    size_t n2 = 0;
    FZ_REQUIRE(exact && sl_compress(exact, n, &n2, &m, &p, NULL, why, sizeof why) == SL_OK && n2 == n &&
                   !memcmp(exact, buf, n),
               "sl_compress into an exact buffer differs");
    FZ_REQUIRE(sl_compress(exact, n - 1, &n2, &m, &p, NULL, why, sizeof why) == SL_ERR_DST_SMALL, "short buffer");
    free(exact);
  }

  sl_frameInfo fi;
  FZ_REQUIRE(sl_getFrameInfo(&fi, buf, n) == SL_OK, "frame info");
  FZ_REQUIRE((int)fi.levels == info.levels && (int)fi.topology == info.topology && fi.keepOrder == keep &&
                 fi.vertexCount[fi.levels] == nv && fi.faceCount[fi.levels] == nf,
             "frame info differs from the encoder's report");
  for (uint32_t k = 0; k < fi.levels; k++)
    FZ_REQUIRE(fi.scheme[k] == info.scheme[k] && (scheme == SL_SCHEME_AUTO || fi.scheme[k] == scheme),
               "scheme of step %u: %d", k, fi.scheme[k]);

  sl_Mesh d;
  rc = sl_decompress(&d, buf, n, NULL);
  FZ_REQUIRE(rc == SL_OK, "decode: %s", sl_errorName(rc));
  if (keep)
    FZ_REQUIRE(d.vertexCount == nv && d.faceCount == nf && !memcmp(d.pos, ipos, 12 * (size_t)nv) &&
                   !memcmp(d.faceStart, fs, 4 * ((size_t)nf + 1)) && !memcmp(d.faceIndex, fx, 4 * (size_t)nc),
               "keep-order decode differs from the input arrays");
  else
    FZ_REQUIRE(fz_sameUpToOrder(d.vertexCount, d.pos, d.faceCount, d.faceStart, d.faceIndex, nv, ipos, nf, fs, fx),
               "decoded mesh differs from the input");
  sl_DCtx *dc = sl_createDCtx(NULL);
  FZ_REQUIRE(dc && sl_feed(dc, buf, n) == SL_OK, "feed");
  sl_Level lv;
  int levels = 0, fin = 0;
  while ((rc = sl_nextLevel(dc, &lv)) == SL_OK) {
    levels++;
    if (lv.level == lv.levels)
      fin = fz_sameUpToOrder(lv.vertexCount, lv.pos, lv.faceCount, lv.faceStart, lv.faceIndex, d.vertexCount, d.pos,
                             d.faceCount, d.faceStart, d.faceIndex);
  }
  FZ_REQUIRE(rc == SL_DONE && levels == info.levels + 1 && fin && sl_endOfInput(dc) == SL_OK,
             "progressive decode (%s, %d levels, final %d)", sl_errorName(rc), levels, fin);
  sl_freeDCtx(dc);
  sl_freeMesh(&d);
  free(buf);
  free(ipos);
  free(fs);
  free(fx);
  return 0;
}
