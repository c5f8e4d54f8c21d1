/* t_liftcase.h -- the shared harness of the lift scheme tests: a hierarchy with a one-scheme plan,
 * smooth test data, exact round trips, order-0 entropy. Include after t_polygen.h. */
#ifndef T_LIFTCASE_H
#define T_LIFTCASE_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "lift.h"
#include "mesh_hier.h"

typedef struct {
  mesh_Hier h;
  lift_Plan *plan;
  uint32_t nFine;
} t_Setup;

static inline int lt_setup(t_Setup *s, const g_Mesh *m, int L, lift_Topology topo, lift_Scheme scheme) {
  mesh_Err err = {{0}};
  memset(s, 0, sizeof *s);
  if (mesh_buildHier(&s->h, topo, L, m->nv, m->nf, m->start, m->idx, 1u << 22, &err)) {
    fprintf(stderr, "%s L=%d: %s\n", m->name, L, err.msg);
    return -1;
  }
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) sch[k] = scheme;
  int rc = lift_planCreate(&s->plan, s->h.lev, L, sch);
  if (rc) {
    fprintf(stderr, "%s L=%d: planCreate %d\n", m->name, L, rc);
    mesh_freeHier(&s->h);
    return rc;
  }
  s->nFine = s->h.nVerts[L];
  return 0;
}
static inline void teardown(t_Setup *s) {
  lift_planFree(s->plan);
  mesh_freeHier(&s->h);
}

/* smooth closed-ish data: positions pushed to a bumpy sphere around the centroid, scaled, quantized */
static inline void smoothData(const double *X, uint32_t n, double scale, int32_t *out) {
  double cen[3] = {0, 0, 0};
  for (uint32_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) cen[c] += X[3 * i + c] / n;
  for (uint32_t i = 0; i < n; i++) {
    double d[3], r = 0;
    for (int c = 0; c < 3; c++) d[c] = X[3 * i + c] - cen[c], r += d[c] * d[c];
    r = sqrt(r);
    double u[3] = {d[0] / r, d[1] / r, d[2] / r};
    double rr = 1 + 0.2 * sin(3 * u[0]) * cos(2 * u[1]) + 0.1 * sin(5 * u[2]);
    for (int c = 0; c < 3; c++) out[3 * i + c] = (int32_t)floor(scale * rr * u[c] + 0.5);
  }
}

static inline int roundTrip(const t_Setup *s, const int32_t *in, int32_t *maxAbs) {
  size_t n = 3 * (size_t)s->nFine;
  int32_t *x = malloc(n * sizeof *x);
  memcpy(x, in, n * sizeof *x);
  int rc = lift_analyze(s->plan, x);
  if (rc) {
    free(x);
    return rc;
  }
  for (size_t i = 0; i < n; i++) {
    int32_t a = x[i] < 0 ? -x[i] : x[i];
    if (a > *maxAbs) *maxAbs = a;
  }
  lift_synthesize(s->plan, x, s->h.levels);
  int same = memcmp(x, in, n * sizeof *x) == 0;
  free(x);
  return same ? 0 : 1;
}

/* order-0 entropy in bits of a band of integers (per axis, adaptive-free ideal) */
static inline double entropy0(const int32_t *v, size_t n, size_t stride) {
  if (!n) return 0;
  int32_t lo = v[0], hi = v[0];
  for (size_t i = 0; i < n; i++) lo = v[i * stride] < lo ? v[i * stride] : lo, hi = v[i * stride] > hi ? v[i * stride] : hi;
  size_t span = (size_t)((int64_t)hi - lo + 1);
  uint32_t *h = calloc(span, sizeof *h);
  for (size_t i = 0; i < n; i++) h[v[i * stride] - lo]++;
  double bits = 0;
  for (size_t i = 0; i < span; i++)
    if (h[i]) bits -= h[i] * log2((double)h[i] / (double)n);
  free(h);
  return bits;
}

/* bits/vertex: order-0 entropy per level band (base, then each level's details) and axis */
static inline double bitsPerVertex(const t_Setup *s, const int32_t *coef) {
  double bits = 0;
  for (int k = 0; k <= s->h.levels; k++) {
    uint32_t a = k ? s->h.nVerts[k - 1] : 0, b = s->h.nVerts[k];
    for (int c = 0; c < 3; c++) bits += entropy0(coef + 3 * (size_t)a + c, b - a, 3);
  }
  return bits / s->nFine;
}

#ifndef T_NO_REMESH /* needs remesh.h and test.h, included before */
/* The two-blobs preset (remesh/, CORPUS.md) at 5 levels in topology topo: exact round trip with each scheme
 * and the order-0 entropy of all coefficients in one histogram (t_lift_entropy's measure). */
static inline double lt_entropyKB(const int32_t *x, size_t n) {
  int32_t lo = x[0], hi = x[0];
  for (size_t i = 0; i < n; i++) lo = x[i] < lo ? x[i] : lo, hi = x[i] > hi ? x[i] : hi;
  size_t range = (size_t)((int64_t)hi - lo + 1);
  if (range > (1u << 26)) return -1;
  uint32_t *cnt = calloc(range, sizeof *cnt);
  for (size_t i = 0; i < n; i++) cnt[x[i] - lo]++;
  double bits = 0;
  for (size_t i = 0; i < range; i++)
    if (cnt[i]) bits -= cnt[i] * log2((double)cnt[i] / (double)n);
  free(cnt);
  return bits / 8 / 1024;
}
static inline void lt_testPreset(t_Counts *tc, lift_Topology topo, const char *topoName, const lift_Scheme *schemes,
                                 int nSchemes) {
  const int L = 5;
  mesh_Err err = {{0}};
  rm_Preset pre;
  mesh_Mesh m;
  memset(&m, 0, sizeof m);
  if (rm_preset(&pre, "two-blobs", &err)) {
    CHECKF(tc, 0, "preset: %s", err.msg);
    return;
  }
  int rc = rm_presetMesh("two-blobs", topo, L, &m, NULL, &err);
  CHECKF(tc, rc == 0 && m.ipos, "preset mesh: %s", err.msg);
  mesh_Hier h;
  int hrc = mesh_buildHier(&h, topo, L, pre.base.nv, pre.base.nf, pre.base.faceStart, pre.base.faceIdx, 0, &err);
  CHECKF(tc, hrc == 0, "hierarchy: %s", err.msg);
  if (rc == 0 && hrc == 0 && m.ipos && m.nv == h.nVerts[L]) {
    int32_t *x = malloc(3 * (size_t)m.nv * sizeof *x);
    for (int si = 0; si < nSchemes; si++) {
      lift_Scheme sch[MESH_MAX_LEVELS];
      for (int k = 0; k < L; k++) sch[k] = schemes[si];
      lift_Plan *plan = NULL;
      CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
      memcpy(x, m.ipos, 3 * (size_t)m.nv * sizeof *x);
      CHECK(tc, lift_analyze(plan, x) == LIFT_OK);
      double kb = lt_entropyKB(x, 3 * (size_t)m.nv);
      lift_synthesize(plan, x, L);
      CHECK(tc, memcmp(x, m.ipos, 3 * (size_t)m.nv * sizeof *x) == 0);
      printf("two-blobs %s, L=%d, %u vertices: %s order-0 %.2f KB (%.3f bits/vertex)\n", topoName, L, m.nv,
             lift_schemeName(schemes[si]), kb, kb * 8192 / m.nv);
      lift_planFree(plan);
    }
    free(x);
  } else {
    CHECK(tc, 0);
  }
  if (hrc == 0) mesh_freeHier(&h);
  mesh_free(&m);
  rm_freePreset(&pre);
}

#endif

#endif
