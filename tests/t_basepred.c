/* t_basepred.c -- the base block's predictors (FORMAT.md#base_block):
 *  - boundary lists (codec/sl_common.c): after every face of a mesh, sl_openFind / sl_openAt agree with the
 *    definition (open pred entry x of v: x -> v coded, v -> x not; open succ likewise), through table growth;
 * the base coefficient predictor (codec/sl_base.c):
 *  - without scales, and with all scales equal, it is the plain neighbour predictor (bit for bit);
 *  - with scales, it predicts in true units: coefficients sigma_v * X_v are predicted as sigma_s times the
 *    unscaled prediction of X, up to rounding, where the unscaled predictor is off by the scale differences;
 *  - extreme values (parallelograms past 2^30, scale ratios past 2^8) are clamped, not overflowed. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "sl_internal.h"
#include "test.h"
#include "t_gen.h"

static void predictAll(const mesh_Mesh *m, const int32_t *coef, const double *scale, int32_t *out) {
  sl_BasePred bp;
  if (sl_buildBasePred(&bp, m->nv, m->nf, m->faceStart, m->faceIdx) != SL_OK) {
    memset(out, 0, 3 * (size_t)m->nv * sizeof *out);
    return;
  }
  for (uint32_t s = 0; s < m->nv; s++) sl_basePredict(&bp, s, coef, scale, out + 3 * (size_t)s);
  sl_freeBasePred(&bp);
}

static void testMesh(t_Counts *tc, const char *name, const mesh_Mesh *m, unsigned long long seed) {
  size_t n3 = 3 * (size_t)m->nv;
  int32_t *X = calloc(n3, sizeof *X), *coef = malloc(n3 * sizeof *coef), *a = malloc(n3 * sizeof *a),
          *b = malloc(n3 * sizeof *b), *px = malloc(n3 * sizeof *px);
  double *ones = malloc(m->nv * sizeof *ones), *sc = malloc(m->nv * sizeof *sc);
  for (size_t i = 0; i < n3; i++) X[i] = (int32_t)(t_rand(&seed) % 2000001) - 1000000;
  for (uint32_t v = 0; v < m->nv; v++) ones[v] = 1.0, sc[v] = 0.4 + 0.1 * (double)(t_rand(&seed) % 9);
  /* equal scales: the plain predictor */
  predictAll(m, X, NULL, a);
  predictAll(m, X, ones, b);
  CHECKF(tc, memcmp(a, b, n3 * sizeof *a) == 0, "%s: unit scales change the prediction", name);
  /* scaled coefficients: prediction in true units */
  for (uint32_t v = 0; v < m->nv; v++)
    for (int c = 0; c < 3; c++) coef[3 * v + c] = (int32_t)floor(sc[v] * X[3 * v + c] + 0.5);
  predictAll(m, X, NULL, px);
  predictAll(m, coef, sc, a);
  predictAll(m, coef, NULL, b);
  double errScaled = 0, errPlain = 0;
  int far = 0;
  for (uint32_t v = 1; v < m->nv; v++) /* vertex 0 has no neighbour below it: prediction 0 either way */
    for (int c = 0; c < 3; c++) {
      double want = sc[v] * px[3 * v + c];
      double es = fabs(a[3 * v + c] - want), ep = fabs(b[3 * v + c] - want);
      errScaled = fmax(errScaled, es);
      errPlain += ep;
      far += es > 6.0; /* roundings: coefficients (1/2 each, times ratios up to 3, 3 terms), X's prediction
                          (1/2 times sigma_s <= 1.2), the mean (1/2), the Q24 ratios (1e6 * 2^-25 each) */
    }
  CHECKF(tc, far == 0, "%s: %d scaled predictions off the true-unit prediction (max %.1f)", name, far, errScaled);
  CHECKF(tc, errPlain / (3.0 * (m->nv - 1)) > 1000, "%s: the unscaled predictor is not fooled by the scales (%.1f)",
         name, errPlain / (3.0 * (m->nv - 1)));
  printf("%s: %u vertices; scaled prediction within %.1f of sigma_s * the true-unit one; unscaled off by %.0f on "
         "average\n", name, m->nv, errScaled, errPlain / (3.0 * (m->nv - 1)));
  /* extremes: huge parallelograms and scale ratios are clamped */
  for (size_t i = 0; i < n3; i++) coef[i] = (i / 3) % 2 ? -(1 << 30) : (1 << 30);
  for (uint32_t v = 0; v < m->nv; v++) sc[v] = v % 3 ? 1e-9 : 1e9;
  predictAll(m, coef, sc, a);
  int in = 1;
  for (size_t i = 0; i < n3; i++) in &= a[i] >= -(1 << 30) && a[i] <= (1 << 30);
  CHECKF(tc, in, "%s: an extreme prediction left +-2^30", name);
  free(X), free(coef), free(a), free(b), free(px), free(ones), free(sc);
}

/* Brute force over the half-edges coded so far (faces [0, f)): the open entries of list dir of v, newest
 * first, among its 64 newest entries. */
static int openRef(const mesh_Mesh *m, uint32_t f, int dir, uint32_t v, uint32_t *out) {
  int n = 0, scanned = 0;
  for (uint32_t g = f; g-- > 0 && scanned < SL_PRED_SEARCH;) {
    uint32_t b = m->faceStart[g], d = m->faceStart[g + 1] - b;
    for (uint32_t j = d; j-- > 0 && scanned < SL_PRED_SEARCH;) { /* newest first: later corners first */
      uint32_t x = m->faceIdx[b + j], y = m->faceIdx[b + (j + 1) % d];
      if ((dir == 0 ? y : x) != v) continue;
      scanned++;
      uint32_t o = dir == 0 ? x : y;
      int twin = 0; /* v -> x (pred) or y -> v (succ) coded already? */
      for (uint32_t h = 0; h < f && !twin; h++)
        for (uint32_t k = m->faceStart[h]; k < m->faceStart[h + 1]; k++) {
          uint32_t a = m->faceIdx[k], c = m->faceIdx[k + 1 < m->faceStart[h + 1] ? k + 1 : m->faceStart[h]];
          twin |= dir == 0 ? (a == v && c == o) : (a == o && c == v);
        }
      if (!twin) out[n++] = o;
    }
  }
  return n;
}

static void testOpenLists(t_Counts *tc, const char *name, const mesh_Mesh *m) {
  sl_PredLists pl;
  if (sl_predInit(&pl, m->nv) != SL_OK) {
    CHECK(tc, 0);
    return;
  }
  int bad = 0, checks = 0, opens = 0;
  for (uint32_t f = 0; f < m->nf; f++) {
    for (uint32_t v = 0; v < m->nv; v++)
      for (int dir = 0; dir < 2; dir++) {
        uint32_t ref[SL_PRED_SEARCH];
        int n = openRef(m, f, dir, v, ref);
        for (int u = 0; u < n; u++) bad += sl_openAt(&pl, dir, v, (uint32_t)u) != ref[u] ||
                                           sl_openFind(&pl, dir, v, ref[u]) != u;
        bad += sl_openAt(&pl, dir, v, (uint32_t)n) != LIFT_NONE;
        checks++, opens += n;
      }
    if (sl_predAddFace(&pl, m->faceIdx + m->faceStart[f], m->faceStart[f + 1] - m->faceStart[f]) != SL_OK) bad++;
  }
  /* all faces coded: a closed mesh has no open entry left */
  int left = 0;
  for (uint32_t v = 0; v < m->nv; v++) left += sl_openAt(&pl, 0, v, 0) != LIFT_NONE || sl_openAt(&pl, 1, v, 0) != LIFT_NONE;
  CHECKF(tc, bad == 0, "%s: %d of %d open-list lookups differ from the definition", name, bad, checks);
  CHECKF(tc, left == 0, "%s: %d vertices keep open entries after the last face", name, left);
  printf("%s: %u faces, %d open-list lookups (%d open entries) match the definition\n", name, m->nf, checks, opens);
  sl_predFree(&pl);
}

int main(void) {
  t_Counts tc = {0, 0};
  mesh_Mesh m;
  if (!tg_genus2(&m)) { testOpenLists(&tc, "genus 2 (open lists)", &m); mesh_free(&m); } else CHECK(&tc, 0);
  if (!tg_icosa(&m)) { testOpenLists(&tc, "icosahedron (open lists)", &m); mesh_free(&m); } else CHECK(&tc, 0);
  /* 1024 half-edges: the entry arrays and the half-edge set grow several times */
  if (!tg_torus(&m, 16, 16)) { testOpenLists(&tc, "torus 16x16 (open lists)", &m); mesh_free(&m); } else CHECK(&tc, 0);
  if (!tg_cube(&m)) { testMesh(&tc, "cube (quads: parallelograms)", &m, 3); mesh_free(&m); } else CHECK(&tc, 0);
  if (!tg_icosa(&m)) { testMesh(&tc, "icosahedron (triangle parallelograms)", &m, 5); mesh_free(&m); } else CHECK(&tc, 0);
  if (!tg_genus2(&m)) { testMesh(&tc, "genus 2", &m, 7); mesh_free(&m); } else CHECK(&tc, 0);
  return t_report("t_basepred", &tc);
}
