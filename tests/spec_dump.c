/* spec_dump.c -- prints what the C decoder makes of a stream in the line format of tests/spec/slift_spec.py
 * (the educational reader written from docs/FORMAT.md), for tests/sh_spec.sh to compare (not a t_ program).
 * Public API only (sublift.h):
 *   base V F / face i0 i1 ...   level 0 of the progressive decoder (sl_nextLevel): the hierarchy's base faces
 *   coef x y z                  level 0's true-scale preview (stored coefficient / sigma_0), printed %.17g
 *   order V F / vslot i s / fslot j f r
 *                               --keep-order streams: the order that maps the finest level in hierarchy order
 *                               (sl_nextLevel) to the one-shot decoder's output (sl_decompress), recovered
 *                               by matching positions (the finest level's positions must be distinct)
 *   end ok | error SL_ERR_...   the frame decoded completely (sl_endOfInput) or the first error
 * Usage: spec_dump [--max-vertices N] STREAM   (N: sl_dParams.maxVertices) */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "sublift.h"

static const char *err_id(int rc) {
  switch (rc) {
    case SL_ERR_PARAM: return "SL_ERR_PARAM";
    case SL_ERR_DST_SMALL: return "SL_ERR_DST_SMALL";
    case SL_ERR_TRUNCATED: return "SL_ERR_TRUNCATED";
    case SL_ERR_CORRUPT: return "SL_ERR_CORRUPT";
    case SL_ERR_VERSION: return "SL_ERR_VERSION";
    case SL_ERR_LIMIT: return "SL_ERR_LIMIT";
    case SL_ERR_MEMORY: return "SL_ERR_MEMORY";
    case SL_ERR_TOPOLOGY: return "SL_ERR_TOPOLOGY";
    case SL_ERR_RANGE: return "SL_ERR_RANGE";
    case SL_ERR_TRAILING: return "SL_ERR_TRAILING";
    case SL_ERR_INVALID_MESH: return "SL_ERR_INVALID_MESH";
    default: return "SL_ERR_UNKNOWN";
  }
}

static int fail(int rc) {
  printf("error %s\n# reason: %s\n", err_id(rc), sl_errorName(rc));
  return 1;
}

static sl_dParams g_dp; /* the decoder's parameters (--max-vertices) */

/* vertices sorted by position, for the order matching */
static const int32_t *g_pos;
static int cmp3(const int32_t *p, const int32_t *q) {
  for (int c = 0; c < 3; c++)
    if (p[c] != q[c]) return p[c] < q[c] ? -1 : 1;
  return 0;
}
static int cmp_vert(const void *a, const void *b) {
  return cmp3(g_pos + 3 * (size_t)*(const uint32_t *)a, g_pos + 3 * (size_t)*(const uint32_t *)b);
}

/* The order of a --keep-order stream: input vertex i is the finest slot s with the same position; input face j
 * is the finest face f whose corners, from corner r on, are the slots of its corners. */
static int print_order(const uint8_t *buf, size_t n, uint32_t nv, uint32_t nf, const int32_t *fpos,
                       const uint32_t *ffs, const uint32_t *ffi) {
  sl_Mesh m;
  int rc = sl_decompress(&m, buf, n, &g_dp);
  if (rc < 0) return fail(rc);
  size_t nc = ffs[nf];
  uint32_t *sorted = malloc(((size_t)nv + 1) * sizeof *sorted), *slot = malloc(((size_t)nv + 1) * sizeof *slot);
  uint32_t *vstart = calloc((size_t)nv + 2, sizeof *vstart), *vcorner = malloc((nc + 1) * sizeof *vcorner);
  uint32_t *cface = malloc((nc + 1) * sizeof *cface);
  int ok = sorted && slot && vstart && vcorner && cface;
  if (ok && (m.vertexCount != nv || m.faceCount != nf)) {
    printf("# spec_dump: sl_decompress gives %u vertices, %u faces\n", m.vertexCount, m.faceCount);
    ok = 0;
  }
  for (uint32_t i = 0; ok && i < nv; i++) sorted[i] = i;
  g_pos = fpos;
  if (ok) qsort(sorted, nv, sizeof *sorted, cmp_vert);
  for (uint32_t i = 1; ok && i < nv; i++)
    if (cmp_vert(&sorted[i - 1], &sorted[i]) == 0) {
      printf("# spec_dump: finest slots %u and %u share a position: order not recoverable\n", sorted[i - 1], sorted[i]);
      ok = 0;
    }
  for (uint32_t i = 0; ok && i < nv; i++) { /* binary search of input vertex i's position */
    size_t lo = 0, hi = nv;
    while (lo < hi) {
      size_t mid = (lo + hi) / 2;
      int c = cmp3(fpos + 3 * (size_t)sorted[mid], m.pos + 3 * (size_t)i);
      if (c == 0) { lo = mid; break; }
      if (c < 0) lo = mid + 1;
      else hi = mid;
    }
    if (lo < nv && cmp3(fpos + 3 * (size_t)sorted[lo], m.pos + 3 * (size_t)i) == 0) slot[i] = sorted[lo];
    else { printf("# spec_dump: input vertex %u matches no finest slot\n", i); ok = 0; }
  }
  /* finest corners by slot (CSR), and the face of each corner */
  for (size_t k = 0; ok && k < nc; k++) vstart[ffi[k] + 2]++;
  for (uint32_t v = 0; ok && v < nv; v++) vstart[v + 2] += vstart[v + 1];
  for (uint32_t f = 0; ok && f < nf; f++)
    for (uint32_t k = ffs[f]; k < ffs[f + 1]; k++) cface[k] = f, vcorner[vstart[ffi[k] + 1]++] = k;
  if (ok) printf("order %u %u\n", nv, nf);
  for (uint32_t i = 0; ok && i < nv; i++) printf("vslot %u %u\n", i, slot[i]);
  for (uint32_t j = 0; ok && j < nf; j++) {
    uint32_t a = m.faceStart[j], deg = m.faceStart[j + 1] - a, s0 = slot[m.faceIndex[a]];
    long found = -1, rot = -1;
    for (uint32_t c = vstart[s0]; c < vstart[s0 + 1] && found < 0; c++) {
      uint32_t k = vcorner[c], f = cface[k], fa = ffs[f], fd = ffs[f + 1] - fa, r = k - fa, t;
      if (fd != deg) continue;
      for (t = 0; t < deg && ffi[fa + (r + t) % deg] == slot[m.faceIndex[a + t]]; t++) {}
      if (t == deg) found = f, rot = r;
    }
    if (found < 0) { printf("# spec_dump: input face %u matches no finest face\n", j); ok = 0; break; }
    printf("fslot %u %ld %ld\n", j, found, rot);
  }
  free(sorted);
  free(slot);
  free(vstart);
  free(vcorner);
  free(cface);
  sl_freeMesh(&m);
  return ok ? 0 : 1;
}

int main(int argc, char **argv) {
  sl_defaultDParams(&g_dp);
  if (argc == 4 && !strcmp(argv[1], "--max-vertices")) {
    g_dp.maxVertices = strtoull(argv[2], NULL, 10);
    argv += 2, argc -= 2;
  }
  if (argc != 2) {
    fprintf(stderr, "usage: spec_dump [--max-vertices N] STREAM\n");
    return 2;
  }
  FILE *fp = fopen(argv[1], "rb");
  if (!fp) { perror(argv[1]); return 2; }
  size_t cap = 1 << 16, n = 0, got;
  uint8_t *buf = malloc(cap);
  while (buf && (got = fread(buf + n, 1, cap - n, fp)) > 0) {
    n += got;
    if (n == cap) {
      uint8_t *b = realloc(buf, cap *= 2);
      if (!b) free(buf);
      buf = b;
    }
  }
  fclose(fp);
  if (!buf) return 2;

  sl_frameInfo fi;
  int keepOrder = sl_getFrameInfo(&fi, buf, n) == SL_OK && fi.keepOrder;
  sl_DCtx *d = sl_createDCtx(&g_dp);
  if (!d) return 2;
  int rc = sl_feed(d, buf, n), status = 0;
  int32_t *fpos = NULL;
  uint32_t *ffs = NULL, *ffi = NULL, fnv = 0, fnf = 0;
  sl_Level lv;
  while (rc >= 0 && (rc = sl_nextLevel(d, &lv)) == SL_OK) {
    if (lv.level == 0) {
      printf("base %u %u\n", lv.vertexCount, lv.faceCount);
      for (uint32_t f = 0; f < lv.faceCount; f++) {
        printf("face");
        for (uint32_t k = lv.faceStart[f]; k < lv.faceStart[f + 1]; k++) printf(" %u", lv.faceIndex[k]);
        printf("\n");
      }
      for (uint32_t s = 0; s < lv.vertexCount; s++)
        printf("coef %.17g %.17g %.17g\n", lv.preview[3 * s], lv.preview[3 * s + 1], lv.preview[3 * s + 2]);
    }
    if (lv.level == lv.levels && keepOrder) { /* keep the finest level in hierarchy order */
      fnv = lv.vertexCount, fnf = lv.faceCount;
      fpos = malloc(3 * (size_t)fnv * sizeof *fpos);
      ffs = malloc(((size_t)fnf + 1) * sizeof *ffs);
      ffi = malloc(((size_t)lv.faceStart[fnf] + 1) * sizeof *ffi);
      if (!fpos || !ffs || !ffi) return 2;
      memcpy(fpos, lv.pos, 3 * (size_t)fnv * sizeof *fpos);
      memcpy(ffs, lv.faceStart, ((size_t)fnf + 1) * sizeof *ffs);
      memcpy(ffi, lv.faceIndex, (size_t)lv.faceStart[fnf] * sizeof *ffi);
    }
  }
  if (rc == SL_AGAIN || rc == SL_DONE) rc = sl_endOfInput(d);
  sl_freeDCtx(d);
  if (rc < 0) status = fail(rc);
  else if (keepOrder && fpos) status = print_order(buf, n, fnv, fnf, fpos, ffs, ffi);
  if (status == 0) printf("end ok\n");
  free(fpos);
  free(ffs);
  free(ffi);
  free(buf);
  return status;
}
