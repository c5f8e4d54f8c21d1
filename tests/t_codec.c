/* t_codec.c -- the codec end to end: lossless round trips for every scheme and topology, keep-order,
 * progressive decoding of every prefix, single-bit corruption, hostile headers, limits. */
#define _POSIX_C_SOURCE 200809L /* opendir: the decoder's threads, counted in /proc/self/task */
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "mesh_hier.h"
#include "remesh.h"
#include "sl_internal.h" /* sl_crc32, sl_readVarint, sl_writeVarint: damaged blocks, block sizes */
#include "sublift.h"
#include "test.h"
#include "t_slview.h"
#include "t_gen.h"

/* ---- helpers ------------------------------------------------------------------------------------------ */
/* Refine base L times (topology topo) and give the finest level coordinates: random within +-range, or a
 * fixed pattern of the slot with distinct positions when range == 0. Caller frees with mesh_free. */
static int refined(mesh_Mesh *out, const mesh_Mesh *base, lift_Topology topo, int L, int32_t range,
                   unsigned long long *seed) {
  mesh_Hier h;
  mesh_Err err;
  if (mesh_buildHier(&h, topo, L, base->nv, base->nf, base->faceStart, base->faceIdx, 0, &err) < 0) return -1;
  const lift_Csr *f = mesh_hierFaces(&h, L);
  memset(out, 0, sizeof *out);
  if (tg_alloc(out, h.nVerts[L], f->rows, f->start[f->rows]) < 0) {
    mesh_freeHier(&h);
    return -1;
  }
  memcpy(out->faceStart, f->start, ((size_t)f->rows + 1) * 4);
  memcpy(out->faceIdx, f->idx, (size_t)f->start[f->rows] * 4);
  for (size_t i = 0; i < 3 * (size_t)out->nv; i++) {
    if (range) out->ipos[i] = (int32_t)(t_rand(seed) % (2 * (uint64_t)range + 1)) - range;
    else out->ipos[i] = i % 3 == 0 ? (int32_t)(i / 3) - (int32_t)(out->nv / 2) /* distinct positions */
                                   : (int32_t)((i * 2654435761u) % 2001) - 1000;
  }
  mesh_freeHier(&h);
  return 0;
}

/* Exact comparison of decoded (hierarchy order) and input, via the permutation stored by keepOrder: the
 * arrays must be identical. */
static int sameArrays(const sl_Mesh *a, const sl_Mesh *b) {
  return a->vertexCount == b->vertexCount && a->faceCount == b->faceCount &&
         !memcmp(a->pos, b->pos, 12 * (size_t)a->vertexCount) &&
         !memcmp(a->faceStart, b->faceStart, 4 * ((size_t)a->faceCount + 1)) &&
         !memcmp(a->faceIndex, b->faceIndex, 4 * (size_t)a->faceStart[a->faceCount]);
}

/* Without keepOrder: every input face, mapped through the position of its corners, must appear in the
 * decoded mesh as the same oriented cycle; with distinct input positions this is exact. The test meshes
 * use random coordinates, so positions are distinct. Checked by hashing each face's rotation-normalized
 * position cycle, both sides, as sorted lists. */
static int cmp64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}
static uint64_t mix(uint64_t h, uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  return h * 0xff51afd7ed558ccdULL;
}
static uint64_t *faceKeys(const sl_Mesh *m) {
  uint64_t *k = malloc((size_t)m->faceCount * 8 + 8);
  for (uint32_t j = 0; j < m->faceCount; j++) {
    uint32_t a = m->faceStart[j], deg = m->faceStart[j + 1] - a, best = 0;
    for (uint32_t t = 1; t < deg; t++) {
      const int32_t *p = m->pos + 3 * (size_t)m->faceIndex[a + t], *q = m->pos + 3 * (size_t)m->faceIndex[a + best];
      if (memcmp(p, q, 12) < 0) best = t;
    }
    uint64_t h = deg;
    for (uint32_t t = 0; t < deg; t++) {
      const int32_t *p = m->pos + 3 * (size_t)m->faceIndex[a + (best + t) % deg];
      for (int c = 0; c < 3; c++) h = mix(h, (uint32_t)p[c]);
    }
    k[j] = h;
  }
  qsort(k, m->faceCount, 8, cmp64);
  return k;
}
static uint64_t *vertKeys(const sl_Mesh *m) {
  uint64_t *k = malloc((size_t)m->vertexCount * 8 + 8);
  for (uint32_t i = 0; i < m->vertexCount; i++) {
    uint64_t h = 7;
    for (int c = 0; c < 3; c++) h = mix(h, (uint32_t)m->pos[3 * (size_t)i + c]);
    k[i] = h;
  }
  qsort(k, m->vertexCount, 8, cmp64);
  return k;
}
static int sameUpToOrder(const sl_Mesh *a, const sl_Mesh *b) {
  if (a->vertexCount != b->vertexCount || a->faceCount != b->faceCount) return 0;
  uint64_t *fa = faceKeys(a), *fb = faceKeys(b), *va = vertKeys(a), *vb = vertKeys(b);
  int ok = !memcmp(fa, fb, 8 * (size_t)a->faceCount) && !memcmp(va, vb, 8 * (size_t)a->vertexCount);
  free(fa);
  free(fb);
  free(va);
  free(vb);
  return ok;
}

static uint8_t *encodeShear(const mesh_Mesh *m, int scheme, int keepOrder, int shear, size_t *n, sl_encodeInfo *info,
                            int *rc) {
  sl_Mesh s = t_slView(m);
  sl_cParams p;
  sl_defaultCParams(&p);
  p.scheme = scheme;
  p.keepOrder = keepOrder;
  p.shear = shear;
  void *buf = NULL;
  char why[256];
  *rc = sl_compressAlloc(&buf, n, &s, &p, info, why, sizeof why);
  if (*rc < 0) fprintf(stderr, "encode failed: %s\n", why);
  return buf;
}
static uint8_t *encode(const mesh_Mesh *m, int scheme, int keepOrder, size_t *n, sl_encodeInfo *info, int *rc) {
  return encodeShear(m, scheme, keepOrder, SL_SHEAR_AUTO, n, info, rc);
}

/* Encode (both order modes, and with shear frames of each form on every level) and decode; everything must come
 * back exactly. */
static void roundTrip(t_Counts *tc, const mesh_Mesh *m, int scheme, const char *what) {
  static const int k_shear[5] = {SL_SHEAR_AUTO, SL_SHEAR_AUTO, SL_SHEAR_RESIDUAL, SL_SHEAR_DETAIL, SL_SHEAR_ON};
  for (int mode = 0; mode < 5; mode++) {
    const int keep = mode == 1;
    size_t n;
    sl_encodeInfo info;
    int rc;
    uint8_t *buf = encodeShear(m, scheme, keep, k_shear[mode], &n, &info, &rc);
    CHECKF(tc, rc == SL_OK, "%s scheme %d mode %d: %s", what, scheme, mode, sl_errorName(rc));
    if (rc != SL_OK) continue;
    CHECK(tc, info.totalBytes == n);
    if (mode == 2 || mode == 3) /* every coded level in the form asked for; a level without is a stored block */
      for (int k = 0; k < info.levels; k++) {
        /* FORMAT.md#blocks: varint size, mode byte, the raw int32s, CRC; a coded payload is smaller than raw */
        const size_t raw = 12 * (size_t)(info.vertexCount[k + 1] - info.vertexCount[k]);
        uint8_t varint[5];
        const size_t stored = sl_writeVarint(varint, (uint32_t)raw) + 1 + raw + 4;
        CHECKF(tc, info.levelShear[k] == (mode == 2 ? SL_FORM_RESIDUAL : SL_FORM_DETAIL) ||
                       (info.levelShear[k] == 0 && info.levelBytes[k] == stored),
               "%s scheme %d mode %d: level %d shear %d, %zu bytes", what, scheme, mode, k + 1, info.levelShear[k],
               info.levelBytes[k]);
      }
    sl_Mesh d, s = t_slView(m);
    rc = sl_decompress(&d, buf, n, NULL);
    CHECKF(tc, rc == SL_OK, "%s scheme %d mode %d: decode %s", what, scheme, mode, sl_errorName(rc));
    if (rc == SL_OK) {
      if (keep) CHECKF(tc, sameArrays(&s, &d), "%s scheme %d: arrays differ", what, scheme);
      else CHECKF(tc, sameUpToOrder(&s, &d), "%s scheme %d mode %d: meshes differ", what, scheme, mode);
      CHECK(tc, d.hasQuant == m->hasQuant);
    }
    sl_freeMesh(&d);
    free(buf);
  }
}

/* Shuffle vertices and faces and rotate each face: the detection must undo it, keepOrder restore it. */
static void shuffle(mesh_Mesh *m, unsigned long long *seed) {
  uint32_t *perm = malloc((size_t)m->nv * 4), *inv = malloc((size_t)m->nv * 4);
  for (uint32_t i = 0; i < m->nv; i++) perm[i] = i;
  for (uint32_t i = m->nv - 1; i > 0; i--) {
    uint32_t j = (uint32_t)(t_rand(seed) % (i + 1)), t = perm[i];
    perm[i] = perm[j];
    perm[j] = t;
  }
  int32_t *pos = malloc(12 * (size_t)m->nv);
  for (uint32_t i = 0; i < m->nv; i++) {
    inv[perm[i]] = i;
    memcpy(pos + 3 * (size_t)i, m->ipos + 3 * (size_t)perm[i], 12);
  }
  memcpy(m->ipos, pos, 12 * (size_t)m->nv);
  uint32_t *fs = malloc(4 * ((size_t)m->nf + 1)), *fi = malloc(4 * (size_t)m->faceStart[m->nf]), *fo = malloc(4 * (size_t)m->nf);
  for (uint32_t j = 0; j < m->nf; j++) fo[j] = j;
  for (uint32_t j = m->nf - 1; j > 0; j--) {
    uint32_t k = (uint32_t)(t_rand(seed) % (j + 1)), t = fo[j];
    fo[j] = fo[k];
    fo[k] = t;
  }
  uint32_t c = 0;
  for (uint32_t j = 0; j < m->nf; j++) {
    uint32_t a = m->faceStart[fo[j]], deg = m->faceStart[fo[j] + 1] - a, r = (uint32_t)(t_rand(seed) % deg);
    fs[j] = c;
    for (uint32_t t = 0; t < deg; t++) fi[c++] = inv[m->faceIdx[a + (r + t) % deg]];
  }
  fs[m->nf] = c;
  memcpy(m->faceStart, fs, 4 * ((size_t)m->nf + 1));
  memcpy(m->faceIdx, fi, 4 * (size_t)c);
  free(perm); free(inv); free(pos); free(fs); free(fi); free(fo);
}

static const int k_quadSchemes[] = {SL_SCHEME_LINEAR, SL_SCHEME_CUBIC, SL_SCHEME_QUINTIC, SL_SCHEME_CATMULL_CLARK,
                                    SL_SCHEME_INTERP_QUAD, SL_SCHEME_AUTO};
static const int k_triSchemes[] = {SL_SCHEME_LOOP, SL_SCHEME_INTERP_TRI, SL_SCHEME_AUTO};
static const int k_dualSchemes[] = {SL_SCHEME_DOO_SABIN, SL_SCHEME_INTERP_DUAL, SL_SCHEME_AUTO};

/* A scheme this build does not implement must be refused cleanly; skip it then. */
static int available(const mesh_Mesh *m, int scheme) {
  size_t n;
  int rc;
  uint8_t *b = encode(m, scheme, 0, &n, NULL, &rc);
  free(b);
  return rc != SL_ERR_TOPOLOGY;
}

static void testRoundTrips(t_Counts *tc) {
  unsigned long long seed = 42;
  mesh_Mesh base[8];
  memset(base, 0, sizeof base);
  tg_cube(&base[0]);
  tg_prism(&base[1], 5);
  tg_grid(&base[2], 3, 2);
  tg_torus(&base[3], 3, 4);
  tg_genus2(&base[4]);
  tg_tetra(&base[5]);
  tg_icosa(&base[6]);
  tg_prism(&base[7], 7);
  for (int b = 0; b < 8; b++) {
    mesh_Mesh tri;
    memset(&tri, 0, sizeof tri);
    tg_triangulate(&tri, &base[b]);
    for (int L = 1; L <= 3; L++) {
      int32_t range = L == 2 ? (1 << 24) : (L == 3 ? 0 : 1000); /* extremes, smooth, small noise */
      mesh_Mesh q, t, dmesh;
      char what[96];
      snprintf(what, sizeof what, "base %d L=%d range %d", b, L, range);
      if (refined(&q, &base[b], LIFT_TOPO_QUAD, L, range, &seed) == 0) {
        if (L == 2) shuffle(&q, &seed); /* arbitrary input order */
        for (size_t i = 0; i < sizeof k_quadSchemes / sizeof k_quadSchemes[0]; i++)
          if (available(&q, k_quadSchemes[i])) roundTrip(tc, &q, k_quadSchemes[i], what);
        mesh_free(&q);
      }
      if (refined(&t, &tri, LIFT_TOPO_TRI, L, range, &seed) == 0) {
        if (L != 2) shuffle(&t, &seed);
        for (size_t i = 0; i < sizeof k_triSchemes / sizeof k_triSchemes[0]; i++)
          if (available(&t, k_triSchemes[i])) roundTrip(tc, &t, k_triSchemes[i], what);
        mesh_free(&t);
      }
      if (b != 2 && refined(&dmesh, &base[b], LIFT_TOPO_DUAL, L, range, &seed) == 0) {
        if (L == 3) shuffle(&dmesh, &seed);
        for (size_t i = 0; i < sizeof k_dualSchemes / sizeof k_dualSchemes[0]; i++)
          if (available(&dmesh, k_dualSchemes[i])) roundTrip(tc, &dmesh, k_dualSchemes[i], what);
        mesh_free(&dmesh);
      }
    }
    mesh_free(&tri);
    mesh_free(&base[b]);
  }
}

/* The presets (real remeshed isosurfaces) at 4 levels in each topology. */
static void testPresets(t_Counts *tc) {
  static const char *names[] = {"two-blobs", "five-blobs"};
  static const lift_Topology topos[] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  for (int i = 0; i < 2; i++)
    for (int t = 0; t < 3; t++) {
      mesh_Mesh m;
      mesh_Err err;
      memset(&m, 0, sizeof m);
      int rc = rm_presetMesh(names[i], topos[t], 4, &m, NULL, &err);
      CHECKF(tc, rc == 0, "preset %s: %s", names[i], err.msg);
      if (rc) continue;
      roundTrip(tc, &m, SL_SCHEME_AUTO, names[i]);
      mesh_free(&m);
    }
}

/* Normal shear frames pay where details point along the normal: the presets with noise along the vertex normals
 * (+-200, against edges of about 500) code smaller with them, auto takes them on the finest level, and every
 * mode round trips. */
static void testShear(t_Counts *tc) {
  static const lift_Topology topos[] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  unsigned long long seed = 7;
  for (int t = 0; t < 3; t++) {
    mesh_Mesh m;
    mesh_Err err;
    memset(&m, 0, sizeof m);
    int rc = rm_presetMesh("two-blobs", topos[t], 3, &m, NULL, &err);
    CHECKF(tc, rc == 0, "preset: %s", err.msg);
    if (rc) continue;
    double *vn = calloc(3 * (size_t)m.nv, sizeof *vn);
    for (uint32_t f = 0; f < m.nf; f++)
      for (uint32_t i = m.faceStart[f]; i < m.faceStart[f + 1]; i++) {
        uint32_t a = m.faceIdx[i], b = m.faceIdx[i + 1 < m.faceStart[f + 1] ? i + 1 : m.faceStart[f]];
        const int32_t *p = m.ipos + 3 * (size_t)a, *q = m.ipos + 3 * (size_t)b;
        double nn[3] = {(double)(p[1] - q[1]) * (p[2] + q[2]), (double)(p[2] - q[2]) * (p[0] + q[0]),
                        (double)(p[0] - q[0]) * (p[1] + q[1])};
        for (uint32_t k = m.faceStart[f]; k < m.faceStart[f + 1]; k++)
          for (int c = 0; c < 3; c++) vn[3 * (size_t)m.faceIdx[k] + c] += nn[c];
      }
    for (uint32_t v = 0; v < m.nv; v++) {
      double *n = vn + 3 * (size_t)v, l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      double u = (double)(t_rand(&seed) % 401) - 200;
      for (int c = 0; c < 3; c++) m.ipos[3 * (size_t)v + c] += (int32_t)lround(l > 0 ? u * n[c] / l : 0);
    }
    free(vn);
    size_t nAuto, nOff, nOn;
    sl_encodeInfo info, infoOff;
    int r1, r2, r3;
    uint8_t *a = encodeShear(&m, SL_SCHEME_AUTO, 0, SL_SHEAR_AUTO, &nAuto, &info, &r1);
    uint8_t *b = encodeShear(&m, SL_SCHEME_AUTO, 0, SL_SHEAR_OFF, &nOff, &infoOff, &r2);
    uint8_t *c = encodeShear(&m, SL_SCHEME_AUTO, 0, SL_SHEAR_ON, &nOn, NULL, &r3);
    CHECK(tc, r1 == SL_OK && r2 == SL_OK && r3 == SL_OK);
    if (r1 == SL_OK && r2 == SL_OK && r3 == SL_OK) {
      CHECKF(tc, nAuto < 0.95 * (double)nOff && nOn < 0.95 * (double)nOff, "topology %d: auto %zu, on %zu, off %zu B",
             (int)topos[t], nAuto, nOn, nOff);
      CHECK(tc, info.levelShear[info.levels - 1] != 0);
      for (int k = 0; k < infoOff.levels; k++) CHECK(tc, infoOff.levelShear[k] == 0);
    }
    const uint8_t *streams[3] = {a, b, c};
    const size_t sizes[3] = {nAuto, nOff, nOn};
    for (int i = 0; i < 3 && r1 == SL_OK && r2 == SL_OK && r3 == SL_OK; i++) {
      sl_Mesh d, s = t_slView(&m);
      rc = sl_decompress(&d, streams[i], sizes[i], NULL);
      CHECKF(tc, rc == SL_OK && sameUpToOrder(&s, &d), "topology %d, shear mode %d: %s", (int)topos[t], i,
             sl_errorName(rc));
      if (rc == SL_OK) sl_freeMesh(&d);
    }
    free(a), free(b), free(c);
    roundTrip(tc, &m, SL_SCHEME_AUTO, "noisy along normals");
    mesh_free(&m);
  }
}

/* Rounding-offset models pay on smooth dense levels: interp-quad and interp-tri on the two-blobs preset (shear
 * frames off, so that every level uses the offsets) code their details well below the order-0 entropy: 0.59 and
 * 0.70 of it; without the offsets (session 3) 0.72 and 0.78. And they round trip. */
static void testRoundingOffsets(t_Counts *tc) {
  static const struct { lift_Topology topo; int levels, scheme; double atMost; } k_case[] = {
    {LIFT_TOPO_QUAD, 4, SL_SCHEME_INTERP_QUAD, 0.65}, {LIFT_TOPO_TRI, 5, SL_SCHEME_INTERP_TRI, 0.75}};
  for (size_t i = 0; i < sizeof k_case / sizeof k_case[0]; i++) {
    mesh_Mesh m;
    mesh_Err err;
    memset(&m, 0, sizeof m);
    int rc = rm_presetMesh("two-blobs", k_case[i].topo, k_case[i].levels, &m, NULL, &err);
    CHECKF(tc, rc == 0, "preset: %s", err.msg);
    if (rc) continue;
    size_t n;
    sl_encodeInfo info;
    uint8_t *buf = encodeShear(&m, k_case[i].scheme, 0, SL_SHEAR_OFF, &n, &info, &rc);
    CHECK(tc, rc == SL_OK);
    if (rc == SL_OK) {
      sl_Mesh d, s = t_slView(&m);
      rc = sl_decompress(&d, buf, n, NULL);
      CHECK(tc, rc == SL_OK && sameUpToOrder(&s, &d));
      if (rc == SL_OK) sl_freeMesh(&d);
      size_t levels = 0;
      for (int k = 0; k < info.levels; k++) levels += info.levelBytes[k];
      CHECKF(tc, levels <= k_case[i].atMost * info.order0DetailBytes, "%s: levels %zu B, order-0 %.0f B",
             sl_schemeName(k_case[i].scheme), levels, info.order0DetailBytes);
    }
    free(buf);
    roundTrip(tc, &m, k_case[i].scheme, "rounding offsets");
    mesh_free(&m);
  }
}

/* Every prefix: the one-shot decoder fails cleanly, the progressive decoder yields exactly the levels
 * whose blocks are complete, in order, and the last level equals the one-shot result. */
static void testPrefixes(t_Counts *tc) {
  mesh_Mesh m;
  mesh_Err err;
  memset(&m, 0, sizeof m);
  CHECK(tc, rm_presetMesh("two-blobs", LIFT_TOPO_QUAD, 3, &m, NULL, &err) == 0);
  size_t n;
  sl_encodeInfo info;
  int rc;
  uint8_t *buf = encode(&m, SL_SCHEME_AUTO, 1, &n, &info, &rc);
  CHECK(tc, rc == SL_OK);
  if (rc != SL_OK) return;
  size_t ends[SL_MAX_LEVELS + 2];
  ends[0] = info.headerBytes + info.baseBytes;
  for (int k = 1; k <= info.levels; k++) ends[k] = ends[k - 1] + info.levelBytes[k - 1];
  CHECK(tc, ends[info.levels] + info.orderBytes == n);
  int okOneShot = 1, okLevels = 1;
  for (size_t len = 0; len < n; len++) {
    uint8_t *p = malloc(len ? len : 1); /* exact size: ASan catches any over-read */
    memcpy(p, buf, len);
    sl_Mesh d;
    okOneShot &= sl_decompress(&d, p, len, NULL) < 0;
    sl_DCtx *dc = sl_createDCtx(NULL);
    sl_Level lv;
    int expect = 0;
    for (int k = 0; k <= info.levels; k++) expect += ends[k] <= len;
    int got = 0;
    /* feed in two pieces to exercise buffering */
    rc = sl_feed(dc, p, len / 2);
    while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) okLevels &= lv.level == got++;
    if (rc >= 0) rc = sl_feed(dc, p + len / 2, len - len / 2);
    while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) okLevels &= lv.level == got++;
    okLevels &= rc == SL_AGAIN && got == expect && sl_endOfInput(dc) == SL_ERR_TRUNCATED;
    sl_freeDCtx(dc);
    free(p);
  }
  CHECK(tc, okOneShot);
  CHECK(tc, okLevels);
  /* the full stream, fed byte by byte */
  sl_DCtx *dc = sl_createDCtx(NULL);
  sl_Level lv;
  int got = 0, final = 0;
  for (size_t i = 0; i < n; i++) {
    CHECK(tc, sl_feed(dc, buf + i, 1) == SL_OK);
    while ((rc = sl_nextLevel(dc, &lv)) == SL_OK) {
      got++;
      if (lv.level == lv.levels) final = lv.pos != NULL && lv.vertexCount == m.nv;
      else CHECK(tc, lv.pos == NULL && lv.preview != NULL);
    }
  }
  CHECK(tc, rc == SL_DONE && got == info.levels + 1 && final);
  CHECK(tc, sl_endOfInput(dc) == SL_OK);
  sl_freeDCtx(dc);
  /* the coarse preview is at true scale: its bounding box is close to the fine mesh's */
  free(buf);
  mesh_free(&m);
}

/* A one-thread and a two-thread decoding context, each fed the whole stream; 1 if both took it. */
static int feedBoth(sl_DCtx *dc[2], const uint8_t *buf, size_t n) {
  int ok = 1;
  for (int t = 0; t < 2; t++) {
    sl_dParams dp;
    sl_defaultDParams(&dp);
    dp.threads = t + 1;
    dc[t] = sl_createDCtx(&dp);
    ok &= dc[t] && sl_feed(dc[t], buf, n) == SL_OK;
  }
  return ok;
}

/* Loop streams decode the same with one thread and with two (a second thread builds the update weights,
 * sl_dParams.threads); progressively too, where contexts freed mid-stream stop that thread. */
static void testThreads(t_Counts *tc) {
  unsigned long long seed = 7;
  mesh_Mesh m[2], g, tri;
  mesh_Err err;
  memset(m, 0, sizeof m);
  memset(&g, 0, sizeof g);
  memset(&tri, 0, sizeof tri);
  CHECK(tc, rm_presetMesh("two-blobs", LIFT_TOPO_TRI, 3, &m[0], NULL, &err) == 0);
  tg_genus2(&g);
  tg_triangulate(&tri, &g);
  CHECK(tc, refined(&m[1], &tri, LIFT_TOPO_TRI, 3, 1000, &seed) == 0);
  for (int i = 0; i < 2; i++) {
    size_t n;
    sl_encodeInfo info;
    int rc;
    uint8_t *buf = encode(&m[i], SL_SCHEME_LOOP, 1, &n, &info, &rc);
    CHECKF(tc, rc == SL_OK, "mesh %d: %s", i, sl_errorName(rc));
    if (rc != SL_OK) continue;
    sl_Mesh s = t_slView(&m[i]);
    for (int threads = 1; threads <= 2; threads++) {
      sl_dParams dp;
      sl_defaultDParams(&dp);
      dp.threads = threads;
      sl_Mesh d;
      rc = sl_decompress(&d, buf, n, &dp);
      CHECKF(tc, rc == SL_OK && sameArrays(&s, &d), "mesh %d, %d threads: %s", i, threads, sl_errorName(rc));
      sl_freeMesh(&d);
    }
    /* every level's preview (and the finest positions) the same with one thread and with two */
    {
      sl_DCtx *dc[2];
      int same = feedBoth(dc, buf, n), levels = 0;
      for (;;) {
        sl_Level a, b;
        int ra = same ? sl_nextLevel(dc[0], &a) : SL_ERR_PARAM, rb = same ? sl_nextLevel(dc[1], &b) : SL_ERR_PARAM;
        if (ra != SL_OK || rb != SL_OK) { same &= ra == SL_DONE && rb == SL_DONE; break; }
        same &= a.level == b.level && a.vertexCount == b.vertexCount &&
                !memcmp(a.preview, b.preview, 3 * (size_t)a.vertexCount * sizeof *a.preview) &&
                (a.pos == NULL) == (b.pos == NULL) &&
                (!a.pos || !memcmp(a.pos, b.pos, 3 * (size_t)a.vertexCount * sizeof *a.pos));
        levels++;
      }
      CHECKF(tc, same && levels == info.levels + 1, "mesh %d: previews differ between one and two threads", i);
      sl_freeDCtx(dc[0]);
      sl_freeDCtx(dc[1]);
    }
    /* prefixes: every block end and its neighbours, and 200 more spread over the stream */
    size_t ends[SL_MAX_LEVELS + 1], cuts[3 * (SL_MAX_LEVELS + 1) + 201];
    int nc = 0;
    ends[0] = info.headerBytes + info.baseBytes;
    for (int k = 1; k <= info.levels; k++) ends[k] = ends[k - 1] + info.levelBytes[k - 1];
    for (int k = 0; k <= info.levels; k++)
      for (int b = -1; b <= 1; b++)
        if (ends[k] + b <= n) cuts[nc++] = ends[k] + b;
    for (int j = 0; j <= 200; j++) cuts[nc++] = n * (size_t)j / 200;
    int ok = 1;
    for (int c = 0; c < nc; c++) {
      const size_t cut = cuts[c];
      sl_dParams dp;
      sl_defaultDParams(&dp);
      dp.threads = 2;
      sl_DCtx *dc = sl_createDCtx(&dp);
      sl_Level lv;
      int expect = 0, got = 0;
      for (int k = 0; k <= info.levels; k++) expect += ends[k] <= cut;
      rc = sl_feed(dc, buf, cut);
      while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) {
        ok &= lv.level == got++;
        if (lv.level == lv.levels) ok &= lv.vertexCount == m[i].nv && lv.pos != NULL;
      }
      ok &= got == expect && (cut == n ? rc == SL_DONE : rc == SL_AGAIN);
      sl_freeDCtx(dc); /* mid-stream: the second thread may still be working */
    }
    CHECKF(tc, ok, "mesh %d: progressive decoding with two threads", i);
    printf("t_codec: Loop mesh %d (%u vertices): one and two threads agree; %d prefixes with two threads\n", i,
           m[i].nv, nc);
    free(buf);
  }
  mesh_free(&m[0]);
  mesh_free(&m[1]);
  mesh_free(&g);
  mesh_free(&tri);
}

/* The level helper (a second thread computing a large predict-only sheared level's frames ahead of the decoding
 * and its final values behind it): normal quad and tri remeshes whose finest levels it takes (the tri one also
 * forced to frames of the residuals), and, as controls
 * it does not take, a dual normal remesh and a cubic stream sheared on every level, decode to the same arrays
 * with one thread and with two, one-shot and progressively (contexts freed mid-stream), and a finest level
 * whose payload is damaged behind a valid CRC gives the same result (error or mesh) with one thread and two,
 * for every damaged byte tried. */
static int decodeWith(const uint8_t *buf, size_t n, int threads, sl_Mesh *out) {
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.threads = threads;
  return sl_decompress(out, buf, n, &dp);
}
static void testHelper(t_Counts *tc) {
  static const struct { int topo, levels, normal, scheme, shear; } cases[] = { /* finest levels the helper takes */
    {LIFT_TOPO_QUAD, 6, 2, SL_SCHEME_AUTO, SL_SHEAR_AUTO},  /* 43 008 detail slots */
    {LIFT_TOPO_TRI, 5, 2, SL_SCHEME_AUTO, SL_SHEAR_AUTO},   /* 10 752 */
    {LIFT_TOPO_TRI, 5, 2, SL_SCHEME_AUTO, SL_SHEAR_RESIDUAL}, /* the helper on frames of the residuals */
    {LIFT_TOPO_DUAL, 6, 1, SL_SCHEME_AUTO, SL_SHEAR_AUTO},  /* 43 008 */
    {LIFT_TOPO_QUAD, 6, 0, SL_SCHEME_CUBIC, SL_SHEAR_ON},
  };
  for (size_t ci = 0; ci < sizeof cases / sizeof cases[0]; ci++) {
    mesh_Mesh m;
    mesh_Err err;
    memset(&m, 0, sizeof m);
    if (rm_presetMeshNormal("two-blobs", (lift_Topology)cases[ci].topo, cases[ci].levels, cases[ci].normal, &m, NULL,
                            &err) != 0) {
      CHECKF(tc, 0, "case %zu: remesh: %s", ci, err.msg);
      continue;
    }
    size_t n;
    sl_encodeInfo info;
    int rc;
    uint8_t *buf = encodeShear(&m, cases[ci].scheme, 1, cases[ci].shear, &n, &info, &rc);
    CHECKF(tc, rc == SL_OK, "case %zu: %s", ci, sl_errorName(rc));
    const int L = info.levels;
    /* the finest level is sheared, and for the quad and tri cases large enough for the helper (help_worth) */
    const uint32_t slots = info.vertexCount[L] - info.vertexCount[L - 1];
    CHECKF(tc, rc == SL_OK && info.levelShear[L - 1] && slots >= (cases[ci].topo == LIFT_TOPO_TRI ? 4096u : 12288u),
           "case %zu: finest level not sheared or small", ci);
    if (cases[ci].shear == SL_SHEAR_RESIDUAL) CHECK(tc, rc != SL_OK || info.levelShear[L - 1] == SL_FORM_RESIDUAL);
    if (rc != SL_OK) {
      mesh_free(&m);
      continue;
    }
    sl_Mesh s = t_slView(&m), d1, d2;
    int r1 = decodeWith(buf, n, 1, &d1), r2 = decodeWith(buf, n, 2, &d2);
    CHECKF(tc, r1 == SL_OK && r2 == SL_OK && sameArrays(&s, &d1) && sameArrays(&s, &d2),
           "case %zu: one thread %s, two %s, or the meshes differ", ci, sl_errorName(r1), sl_errorName(r2));
    sl_freeMesh(&d1);
    sl_freeMesh(&d2);
    /* progressively with two threads: every level's preview as with one; freed after each level */
    for (int stopAt = 0; stopAt <= L; stopAt++) {
      sl_DCtx *dc[2];
      int same = feedBoth(dc, buf, n);
      for (int k = 0; same && k <= stopAt; k++) {
        sl_Level a, b;
        same &= sl_nextLevel(dc[0], &a) == SL_OK && sl_nextLevel(dc[1], &b) == SL_OK && a.level == k && b.level == k &&
                !memcmp(a.preview, b.preview, 3 * (size_t)a.vertexCount * sizeof *a.preview);
      }
      CHECKF(tc, same, "case %zu: progressive, two threads, to level %d", ci, stopAt);
      sl_freeDCtx(dc[0]);
      sl_freeDCtx(dc[1]);
    }
    /* damaged finest-level payloads, re-sealed with a valid CRC: one thread and two agree */
    size_t at = info.headerBytes + info.baseBytes;
    for (int k = 0; k + 1 < L; k++) at += info.levelBytes[k];
    uint32_t len = 0;
    const int r = sl_readVarint(buf + at, n - at, &len);
    int agree = r > 0, tried = 0, failed = 0;
    uint8_t *bad = malloc(n);
    for (int t = 0; agree && bad && t <= 40; t++) {
      memcpy(bad, buf, n);
      const size_t body = at + (size_t)r + 2; /* past the mode byte and the predictor byte */
      const size_t pos = body + (size_t)(t - 1) * (len - 2) / 40;
      if (t > 0) bad[pos] ^= (uint8_t)(0x5b + t); /* t = 0: re-sealed as it was, which must decode */
      const uint8_t *b = bad + at + r;
      const uint32_t crc = sl_crc32(b, (size_t)len + 1);
      for (int i = 0; i < 4; i++) bad[at + r + 1 + len + i] = (uint8_t)(crc >> (8 * i)); /* little-endian */
      int q1 = decodeWith(bad, n, 1, &d1), q2 = decodeWith(bad, n, 2, &d2);
      agree &= q1 == q2 && (q1 != SL_OK || sameArrays(&d1, &d2)) && (t > 0 || q1 == SL_OK);
      failed += q1 != SL_OK;
      tried += t > 0;
      if (q1 == SL_OK) sl_freeMesh(&d1);
      if (q2 == SL_OK) sl_freeMesh(&d2);
    }
    CHECKF(tc, agree && tried == 40 && failed > 0, "case %zu: damaged level: threads disagree (%d tried, %d failed)",
           ci, tried, failed);
    printf("t_codec: helper case %zu (%u vertices, finest level %s): one and two threads agree, %d damaged payloads "
           "(%d rejected)\n", ci, m.nv, info.levelShear[L - 1] ? "sheared" : "plain", tried, failed);
    free(bad);
    free(buf);
    mesh_free(&m);
  }
}

/* Previews at true scale: the base preview's extent is within 30% of the finest level's. */
static void testPreviewScale(t_Counts *tc) {
  mesh_Mesh m;
  mesh_Err err;
  memset(&m, 0, sizeof m);
  CHECK(tc, rm_presetMesh("two-blobs", LIFT_TOPO_QUAD, 4, &m, NULL, &err) == 0);
  static const int schemes[] = {SL_SCHEME_CUBIC, SL_SCHEME_LINEAR, SL_SCHEME_QUINTIC, SL_SCHEME_CATMULL_CLARK, SL_SCHEME_LOOP, SL_SCHEME_AUTO};
  for (size_t si = 0; si < sizeof schemes / sizeof schemes[0]; si++) {
    if (!available(&m, schemes[si])) continue;
    size_t n;
    int rc;
    uint8_t *buf = encode(&m, schemes[si], 0, &n, NULL, &rc);
    sl_DCtx *dc = sl_createDCtx(NULL);
    sl_feed(dc, buf, n);
    sl_Level lv;
    double ext[SL_MAX_LEVELS + 1];
    int L = 0;
    while (sl_nextLevel(dc, &lv) == SL_OK) {
      double lo = 1e300, hi = -1e300;
      for (uint32_t i = 0; i < lv.vertexCount; i++) {
        lo = lv.preview[3 * i] < lo ? lv.preview[3 * i] : lo;
        hi = lv.preview[3 * i] > hi ? lv.preview[3 * i] : hi;
      }
      ext[lv.level] = hi - lo;
      L = lv.levels;
    }
    for (int k = 1; k < L; k++)
      CHECKF(tc, ext[k] > 0.7 * ext[L] && ext[k] < 1.3 * ext[L], "scheme %d level %d extent %g vs %g", schemes[si], k,
             ext[k], ext[L]);
    sl_freeDCtx(dc);
    free(buf);
  }
  mesh_free(&m);
}

/* Every single-bit flip anywhere in a stream is detected. */
static void testBitFlips(t_Counts *tc) {
  mesh_Mesh base, m;
  unsigned long long seed = 7;
  memset(&base, 0, sizeof base);
  tg_cube(&base);
  refined(&m, &base, LIFT_TOPO_QUAD, 2, 500, &seed);
  size_t n;
  int rc;
  uint8_t *buf = encode(&m, SL_SCHEME_CUBIC, 1, &n, NULL, &rc);
  CHECK(tc, rc == SL_OK);
  int undetected = 0;
  for (size_t i = 0; i < 8 * n; i++) {
    buf[i / 8] ^= (uint8_t)(1u << (i % 8));
    sl_Mesh d;
    rc = sl_decompress(&d, buf, n, NULL);
    if (rc >= 0) {
      undetected++;
      sl_freeMesh(&d);
    }
    buf[i / 8] ^= (uint8_t)(1u << (i % 8));
  }
  CHECKF(tc, undetected == 0, "%d of %zu bit flips undetected", undetected, 8 * n);
  /* trailing bytes */
  uint8_t *longer = malloc(n + 1);
  memcpy(longer, buf, n);
  longer[n] = 0;
  sl_Mesh d;
  CHECK(tc, sl_decompress(&d, longer, n + 1, NULL) == SL_ERR_TRAILING);
  /* decoder limit */
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.maxVertices = m.nv - 1;
  CHECK(tc, sl_decompress(&d, buf, n, &dp) == SL_ERR_LIMIT);
  dp.maxVertices = m.nv; /* the limit is inclusive, and "no limit" (the largest value) does not wrap around */
  CHECK(tc, sl_decompress(&d, buf, n, &dp) == SL_OK);
  sl_freeMesh(&d);
  dp.maxVertices = UINT64_MAX;
  CHECK(tc, sl_decompress(&d, buf, n, &dp) == SL_OK);
  sl_freeMesh(&d);
  free(longer);
  free(buf);
  mesh_free(&m);
  mesh_free(&base);
}

/* Hand-made headers: magic, version, reserved bits, scheme/topology mismatch, huge counts. */
static size_t header(uint8_t *p, int version, int flags, int topo, int levels, const int *scheme,
                     const uint32_t *counts) {
  size_t n = 0;
  memcpy(p, "SLFT", 4);
  n = 4;
  p[n++] = (uint8_t)version;
  p[n++] = (uint8_t)flags;
  p[n++] = (uint8_t)topo;
  p[n++] = (uint8_t)levels;
  for (int k = 0; k < levels; k++) p[n++] = (uint8_t)scheme[k];
  for (int k = 0; k < 3 * (levels + 1); k++) {
    uint32_t v = counts[k];
    while (v >= 0x80) { p[n++] = (uint8_t)(v | 0x80); v >>= 7; }
    p[n++] = (uint8_t)v;
  }
  /* CRC-32 computed bitwise here, independently of the codec's table */
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; i++) {
    c ^= p[i];
    for (int b = 0; b < 8; b++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1)));
  }
  c ^= 0xffffffffu;
  for (int b = 0; b < 4; b++) p[n++] = (uint8_t)(c >> (8 * b));
  return n;
}

static void testHostile(t_Counts *tc) {
  uint8_t p[256];
  sl_frameInfo fi;
  sl_Mesh d;
  int cubic[16] = {SL_SCHEME_CUBIC, SL_SCHEME_CUBIC}; /* 13 entries are read for the 13-level header */
  for (int k = 2; k < 16; k++) cubic[k] = SL_SCHEME_CUBIC;
  uint32_t ok[9] = {8, 6, 24, 26, 24, 96, 98, 96, 384};
  size_t n = header(p, SL_FORMAT_VERSION, 0, 1, 2, cubic, ok);
  CHECK(tc, sl_getFrameInfo(&fi, p, n) == SL_OK && fi.levels == 2 && fi.vertexCount[2] == 98);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_TRUNCATED);
  CHECK(tc, sl_getFrameInfo(&fi, p, n - 1) == SL_AGAIN);
  n = header(p, SL_FORMAT_VERSION + 1, 0, 1, 2, cubic, ok);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_VERSION);
  n = header(p, SL_FORMAT_VERSION, 4, 1, 2, cubic, ok);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_CORRUPT);
  n = header(p, SL_FORMAT_VERSION, 0, 2, 2, cubic, ok); /* cubic on triangles */
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_CORRUPT);
  int bad[2] = {99, 2};
  n = header(p, SL_FORMAT_VERSION, 0, 1, 2, bad, ok);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_CORRUPT);
  uint32_t many[42] = {0};
  n = header(p, SL_FORMAT_VERSION, 0, 1, 13, cubic, many);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_CORRUPT);
  uint32_t huge[9] = {8, 6, 24, 26, 24, 96, 4000000000u, 96, 384};
  n = header(p, SL_FORMAT_VERSION, 0, 1, 2, cubic, huge);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_LIMIT);
  uint32_t zero[3] = {0, 0, 0};
  n = header(p, SL_FORMAT_VERSION, 0, 1, 0, cubic, zero);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_CORRUPT);
  uint32_t shrink[9] = {8, 6, 24, 6, 24, 96, 98, 96, 384}; /* V_1 < V_0 */
  n = header(p, SL_FORMAT_VERSION, 0, 1, 2, cubic, shrink);
  CHECK(tc, sl_decompress(&d, p, n, NULL) == SL_ERR_CORRUPT);
  CHECK(tc, sl_decompress(&d, "NOPE", 4, NULL) == SL_ERR_VERSION);
  CHECK(tc, sl_decompress(&d, "", 0, NULL) == SL_ERR_TRUNCATED);
  /* a progressive decoder fed garbage beyond any header */
  sl_DCtx *dc = sl_createDCtx(NULL);
  uint8_t junk[2048];
  memset(junk, 0x80, sizeof junk);
  memcpy(junk, "SLFT\x01\x00\x01\x01\x02", 9);
  CHECK(tc, sl_feed(dc, junk, sizeof junk) < 0);
  sl_freeDCtx(dc);
}

/* Meshes without subdivision connectivity, and out-of-range coordinates, are refused with a reason. */
static void testRefusals(t_Counts *tc) {
  mesh_Mesh m;
  memset(&m, 0, sizeof m);
  tg_icosa(&m); /* an icosahedron is no refinement of anything */
  size_t n;
  int rc;
  uint8_t *b = encode(&m, SL_SCHEME_AUTO, 0, &n, NULL, &rc);
  CHECK(tc, rc == SL_ERR_TOPOLOGY && b == NULL);
  mesh_free(&m);
  mesh_Mesh base;
  unsigned long long seed = 1;
  memset(&base, 0, sizeof base);
  tg_cube(&base);
  refined(&m, &base, LIFT_TOPO_QUAD, 1, 10, &seed);
  m.ipos[4] = (1 << 24) + 1;
  b = encode(&m, SL_SCHEME_AUTO, 0, &n, NULL, &rc);
  CHECK(tc, rc == SL_ERR_RANGE);
  m.ipos[4] = 0;
  b = encode(&m, SL_SCHEME_LOOP, 0, &n, NULL, &rc); /* loop on a quad hierarchy */
  CHECK(tc, rc < 0 && b == NULL);
  /* caller buffer too small */
  sl_Mesh s = t_slView(&m);
  uint8_t small[16];
  size_t got;
  CHECK(tc, sl_compress(small, sizeof small, &got, &s, NULL, NULL, NULL, 0) == SL_ERR_DST_SMALL);
  mesh_free(&m);
  mesh_free(&base);
}

/* Threads of this process (Linux: /proc/self/task), or -1 where that cannot be read. */
static int threadCount(void) {
  DIR *dir = opendir("/proc/self/task");
  if (!dir) return -1;
  int n = 0;
  for (struct dirent *e; (e = readdir(dir));) n += e->d_name[0] != '.';
  closedir(dir);
  return n;
}

/* Exactly the same decoded mesh: counts, quantization, every coordinate and every face array. */
static int sameDecoded(const sl_Mesh *a, const sl_Mesh *b) {
  return sameArrays(a, b) && a->hasQuant == b->hasQuant && !memcmp(a->origin, b->origin, sizeof a->origin) &&
         a->step == b->step;
}

/* One decoding context for stream after stream (sl_decompressDCtx, sl_resetDCtx): streams of every topology,
 * of growing and shrinking sizes, Loop levels (the finisher thread), the vertex order stored, quantized
 * presets, corrupt and truncated streams between them; into library arrays and into caller arrays of exactly
 * the sizes the header gives. Every result must equal a fresh context's, and an error must neither leak into
 * the next stream nor differ from a fresh context's. */
static void testReuse(t_Counts *tc) {
  enum { NS = 8 };
  uint8_t *buf[NS] = {NULL};
  size_t len[NS] = {0};
  unsigned long long seed = 11;
  mesh_Mesh m, cube, tri;
  mesh_Err err;
  int rc;
  memset(&cube, 0, sizeof cube);
  memset(&tri, 0, sizeof tri);
  tg_cube(&cube);
  tg_triangulate(&tri, &cube);
  const lift_Topology topos[3] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  for (int t = 0; t < 3; t++) { /* quantized remeshes, 4 levels and 2 */
    memset(&m, 0, sizeof m);
    CHECK(tc, rm_presetMesh(t == 1 ? "five-blobs" : "two-blobs", topos[t], t == 2 ? 2 : 4, &m, NULL, &err) == 0);
    buf[t] = encode(&m, SL_SCHEME_AUTO, 0, &len[t], NULL, &rc);
    mesh_free(&m);
  }
  if (refined(&m, &tri, LIFT_TOPO_TRI, 4, 1000, &seed) == 0) { /* Loop: its weights on the finisher thread */
    buf[3] = encode(&m, SL_SCHEME_LOOP, 0, &len[3], NULL, &rc);
    mesh_free(&m);
  }
  if (refined(&m, &cube, LIFT_TOPO_QUAD, 2, 1 << 20, &seed) == 0) { /* the order stored */
    shuffle(&m, &seed);
    buf[4] = encode(&m, SL_SCHEME_CUBIC, 1, &len[4], NULL, &rc);
    mesh_free(&m);
  }
  memset(&m, 0, sizeof m); /* a finest level large enough for the shear helper (testHelper's case 1) */
  CHECK(tc, rm_presetMeshNormal("two-blobs", LIFT_TOPO_TRI, 5, 2, &m, NULL, &err) == 0);
  buf[7] = encode(&m, SL_SCHEME_AUTO, 0, &len[7], NULL, &rc);
  mesh_free(&m);
  if (buf[0]) { /* stream 0 with a bit flipped in its last level, and cut short */
    buf[5] = malloc(len[0]);
    memcpy(buf[5], buf[0], len[0]);
    buf[5][len[0] - 9] ^= 0x10;
    len[5] = len[0];
    buf[6] = malloc(len[0]);
    memcpy(buf[6], buf[0], len[0]);
    len[6] = len[0] / 2;
  }
  mesh_free(&cube);
  mesh_free(&tri);
  int ok = 1;
  for (int i = 0; i < NS; i++) ok &= buf[i] != NULL;
  CHECK(tc, ok);
  if (!ok) goto done;
  sl_Mesh ref[NS];
  int refRc[NS];
  for (int i = 0; i < NS; i++) refRc[i] = sl_decompress(&ref[i], buf[i], len[i], NULL);
  CHECK(tc, refRc[0] == SL_OK && refRc[1] == SL_OK && refRc[2] == SL_OK && refRc[3] == SL_OK && refRc[4] == SL_OK &&
                refRc[7] == SL_OK);
  CHECK(tc, refRc[5] == SL_ERR_CORRUPT && refRc[6] == SL_ERR_TRUNCATED);
  static const int order[] = {0, 3, 1, 7, 3, 5, 2, 4, 0, 6, 1, 2, 3, 7, 7, 3, 4, 0, 5, 5, 2, 1, 6, 0};
  for (int threads = 1; threads <= 2; threads++) {
    sl_dParams dp;
    sl_defaultDParams(&dp);
    dp.threads = threads;
    sl_DCtx *dc = sl_createDCtx(&dp);
    CHECK(tc, dc != NULL);
    if (!dc) continue;
    for (size_t o = 0; o < sizeof order / sizeof order[0]; o++) {
      const int i = order[o];
      for (int into = 0; into < 2; into++) {
        sl_Mesh got;
        sl_frameInfo fi;
        sl_Buffers dst = {NULL, 0, NULL, 0, NULL, 0};
        if (into && sl_getFrameInfo(&fi, buf[i], len[i]) == SL_OK) { /* exactly what the header asks for */
          dst = sl_buffersFor(&fi);
          dst.pos = malloc(dst.posCap * sizeof *dst.pos);
          dst.faceStart = malloc(dst.faceStartCap * sizeof *dst.faceStart);
          dst.faceIndex = malloc(dst.faceIndexCap * sizeof *dst.faceIndex);
        }
        rc = sl_decompressDCtx(dc, &got, into ? &dst : NULL, buf[i], len[i]);
        CHECKF(tc, rc == refRc[i], "threads %d, stream %d, into %d: %s, not %s", threads, i, into, sl_errorName(rc),
               sl_errorName(refRc[i]));
        if (rc == SL_OK && refRc[i] == SL_OK) {
          CHECKF(tc, sameDecoded(&got, &ref[i]), "threads %d, stream %d, into %d: decoded mesh differs", threads, i,
                 into);
          CHECK(tc, !into || (got.pos == dst.pos && got.faceStart == dst.faceStart && got.faceIndex == dst.faceIndex));
        } else {
          CHECK(tc, got.pos == NULL && got.vertexCount == 0 && got.faceCount == 0);
        }
        if (!into) sl_freeMesh(&got);
        free(dst.pos);
        free(dst.faceStart);
        free(dst.faceIndex);
      }
    }
    /* arrays one element short, each in turn: refused before decoding; then the same context decodes on */
    sl_frameInfo fi;
    CHECK(tc, sl_getFrameInfo(&fi, buf[2], len[2]) == SL_OK);
    const sl_Buffers need = sl_buffersFor(&fi);
    const size_t caps[3] = {need.posCap, need.faceStartCap, need.faceIndexCap};
    CHECK(tc, caps[0] == 3 * (size_t)fi.vertexCount[fi.levels] && caps[1] == fi.faceCount[fi.levels] + (size_t)1 &&
                  caps[2] == fi.cornerCount[fi.levels]);
    int32_t *pos = malloc(caps[0] * sizeof *pos);
    uint32_t *fs = malloc(caps[1] * sizeof *fs), *fx = malloc(caps[2] * sizeof *fx);
    for (int a = 0; a < 4; a++) {
      sl_Buffers dst = {pos, caps[0] - (a == 0), fs, caps[1] - (a == 1), fx, caps[2] - (a == 2)};
      sl_Mesh got;
      rc = sl_decompressDCtx(dc, &got, &dst, buf[2], len[2]);
      CHECKF(tc, rc == (a < 3 ? SL_ERR_DST_SMALL : SL_OK), "short array %d: %s", a, sl_errorName(rc));
      if (a == 3) CHECK(tc, rc == SL_OK && sameDecoded(&got, &ref[2]));
      else CHECK(tc, got.pos == NULL && got.vertexCount == 0);
    }
    free(pos);
    free(fs);
    free(fx);
    /* progressive decoding on the same context after sl_resetDCtx: every level, and the finest positions (in
     * hierarchy order) and faces those of a fresh context */
    for (size_t o = 0; o < 6; o++) {
      const int i = order[o] == 5 ? 1 : order[o];
      sl_DCtx *fresh = sl_createDCtx(&dp);
      sl_Level lv, lf;
      int freshRc = fresh ? sl_feed(fresh, buf[i], len[i]) : SL_ERR_MEMORY;
      while (freshRc >= 0 && (freshRc = sl_nextLevel(fresh, &lf)) == SL_OK && !lf.pos) {}
      CHECK(tc, freshRc == SL_OK && lf.pos);
      sl_resetDCtx(dc);
      int levels = 0, final = 0;
      for (size_t at = 0; at < len[i]; at += 997) {
        rc = sl_feed(dc, buf[i] + at, len[i] - at < 997 ? len[i] - at : 997);
        while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) {
          levels++;
          if (lv.pos && freshRc == SL_OK)
            final = lv.vertexCount == lf.vertexCount && lv.faceCount == lf.faceCount &&
                    !memcmp(lv.pos, lf.pos, 12 * (size_t)lv.vertexCount) &&
                    !memcmp(lv.faceStart, lf.faceStart, 4 * ((size_t)lv.faceCount + 1)) &&
                    !memcmp(lv.faceIndex, lf.faceIndex, 4 * (size_t)lv.faceStart[lv.faceCount]);
        }
      }
      CHECKF(tc, rc == SL_DONE && sl_endOfInput(dc) == SL_OK && final, "progressive, stream %d: %s", i,
             sl_errorName(rc));
      CHECK(tc, levels >= 3);
      sl_freeDCtx(fresh);
    }
    /* the threads stay within sl_dParams.threads while streams come and go, and a reset joins them */
    sl_resetDCtx(dc);
    const int before = threadCount(); /* this thread alone: every context so far has been reset or freed */
    CHECK(tc, before == 1 || before == -1);
    for (int k = 0; k < 2 && before > 0; k++) {
      sl_Mesh got;
      rc = sl_decompressDCtx(dc, &got, NULL, buf[k ? 3 : 7], len[k ? 3 : 7]); /* the helper, then Loop's finisher */
      CHECK(tc, rc == SL_OK && threadCount() <= before + threads - 1);
      if (rc == SL_OK) sl_freeMesh(&got);
      sl_resetDCtx(dc);
      CHECKF(tc, threadCount() == before, "threads %d: %d threads after a reset, %d before", threads, threadCount(),
             before);
    }
    sl_freeDCtx(dc);
  }
  for (int i = 0; i < NS; i++)
    if (refRc[i] == SL_OK) sl_freeMesh(&ref[i]);
done:
  for (int i = 0; i < NS; i++) free(buf[i]);
}

int main(void) {
  t_Counts tc = {0, 0};
  testRoundTrips(&tc);
  testPresets(&tc);
  testShear(&tc);
  testRoundingOffsets(&tc);
  testPrefixes(&tc);
  testThreads(&tc);
  testHelper(&tc);
  testPreviewScale(&tc);
  testBitFlips(&tc);
  testHostile(&tc);
  testRefusals(&tc);
  testReuse(&tc);
  return t_report("t_codec", &tc);
}
