/* t_lift_ds.c -- the dual-topology schemes: Doo-Sabin integer lifting wavelets (lift/lift_ds.c) and the
 * average-interpolating interp-dual (lift/lift_avgdual.c). Both: exact round trips (random, +-2^24
 * extremes, smooth data) over closed meshes with face degrees and valences 3..12, L = 1..5, also with the
 * two schemes mixed per level; worst-case input; errors. Doo-Sabin: zero-detail synthesis == Doo-Sabin
 * subdivision by an independent oracle; the LDL^T pivots of MATH.md §5 from the scales; small details on
 * Doo-Sabin surfaces; the order-0 entropy. interp-dual: coarse values are the corners' means; the
 * prediction error on Doo-Sabin surfaces falls with the level as the Neumann series predicts; zero-detail
 * synthesis against refineZero. `t_lift_ds --dump` prints coefficient hashes (bit-exactness). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lift_impl.h"
#include "mesh_hier.h"
#ifndef T_NO_REMESH /* the bit-exactness build compiles lift/ and mesh_hier.c only */
#include "remesh.h"
#endif
#include "test.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- base meshes -------------------------------------------------------------------------------- */
#include "t_polygen.h"
#include "t_liftcase.h"
/* ---- independent Doo-Sabin oracle ---------------------------------------------------------------- */
/* corner i of an n-gon: sum_j a_{j-i} v_j, a_0 = (n+5)/(4n), a_j = (3 + 2 cos(2 pi j/n))/(4n) */
static void o_doosabin(const lift_Level *lv, const double *X, double *Y) {
  for (uint32_t f = 0; f < lv->nf; f++) {
    uint32_t o = lv->faceVerts.start[f], n = lv->faceVerts.start[f + 1] - o;
    for (uint32_t i = 0; i < n; i++)
      for (int c = 0; c < 3; c++) {
        double acc = 0;
        for (uint32_t j = 0; j < n; j++) {
          uint32_t d = (j + n - i) % n;
          double a = d == 0 ? (n + 5.0) / (4.0 * n) : (3.0 + 2.0 * cos(2 * M_PI * d / n)) / (4.0 * n);
          acc += a * X[3 * lv->faceVerts.idx[o + j] + c];
        }
        Y[3 * lv->faceCorners.idx[o + i] + c] = acc;
      }
  }
}


static int setupWith(t_Setup *s, const g_Mesh *m, int L, lift_Scheme sch) {
  return lt_setup(s, m, L, LIFT_TOPO_DUAL, sch);
}
static int setup(t_Setup *s, const g_Mesh *m, int L) { return setupWith(s, m, L, LIFT_DOO_SABIN); }

static double *refineAll(const t_Setup *s, const g_Mesh *m) {
  double *X = malloc(3 * (size_t)s->nFine * sizeof *X), *Y = malloc(3 * (size_t)s->nFine * sizeof *Y);
  memcpy(X, m->pos, 3 * (size_t)m->nv * sizeof *X);
  for (int k = 0; k < s->h.levels; k++) {
    o_doosabin(&s->h.lev[k], X, Y);
    memcpy(X, Y, 3 * (size_t)s->h.nVerts[k + 1] * sizeof *X);
  }
  free(Y);
  return X;
}




/* Worst-case input: the analysis is linear up to rounding, so the input that maximizes coefficient i
 * is sign(M_ij) * 2^24, M from impulse responses. Its result must fit (and invert exactly). */
static void testWorstCase(t_Counts *tc, const g_Mesh *m, int L, lift_Scheme sch) {
  t_Setup s;
  if (setupWith(&s, m, L, sch)) {
    CHECK(tc, 0);
    return;
  }
  uint32_t n = s.nFine;
  double *row = calloc(n, sizeof *row);
  int32_t *x = calloc(3 * (size_t)n, sizeof *x), *in = calloc(3 * (size_t)n, sizeof *in);
  const double A = 1 << 20;
  for (uint32_t j = 0; j < n; j++) { /* row L1 norms, x axis */
    memset(x, 0, 3 * (size_t)n * sizeof *x);
    x[3 * j] = (int32_t)A;
    lift_analyze(s.plan, x);
    for (uint32_t i = 0; i < n; i++) row[i] += fabs(x[3 * i] / A);
  }
  uint32_t at = 0;
  for (uint32_t i = 0; i < n; i++) at = row[i] > row[at] ? i : at;
  for (uint32_t j = 0; j < n; j++) { /* sign of M[at][j] */
    memset(x, 0, 3 * (size_t)n * sizeof *x);
    x[3 * j] = (int32_t)A;
    lift_analyze(s.plan, x);
    int32_t v = x[3 * at] >= 0 ? LIFT_MAX_COORD : -LIFT_MAX_COORD;
    in[3 * j] = v, in[3 * j + 1] = -v, in[3 * j + 2] = v;
  }
  memcpy(x, in, 3 * (size_t)n * sizeof *x);
  int rc = lift_analyze(s.plan, x);
  double got = fabs((double)x[3 * at]);
  CHECKF(tc, rc == 0, "%s L=%d: worst-case input overflows", m->name, L);
  CHECKF(tc, got > 0.9 * row[at] * LIFT_MAX_COORD, "%s: worst case not reached (%g of %g)", m->name, got,
         row[at] * LIFT_MAX_COORD);
  if (rc == 0) {
    lift_synthesize(s.plan, x, L);
    CHECK(tc, memcmp(x, in, 3 * (size_t)n * sizeof *x) == 0);
  }
  printf("worst case %s %s L=%d: gain %.1f, coefficient 2^%.2f\n", lift_schemeName(sch), m->name, L, row[at], log2(got));
  free(row), free(x), free(in);
  teardown(&s);
}

#ifndef T_NO_REMESH
static const lift_Scheme k_presetSchemes[] = {LIFT_DOO_SABIN, LIFT_INTERP_DUAL};
#endif

/* ---- tests --------------------------------------------------------------------------------------- */
static int g_count(g_Mesh *list) {
  int n = 0;
  g_cube(&list[n++]);
  for (int k = 3; k <= 12; k += 3) g_prism(&list[n++], k, 1);
  for (int k = 3; k <= 12; k++) g_bipyramid(&list[n++], k, 0);
  g_torus(&list[n++], 4, 3);
  return n;
}

/* sch = 0: the two dual schemes alternating per level */
static int setupMixed(t_Setup *s, const g_Mesh *m, int L, lift_Scheme sch) {
  if (sch) return setupWith(s, m, L, sch);
  if (setupWith(s, m, L, LIFT_DOO_SABIN)) return -1;
  lift_Scheme mix[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) mix[k] = (k & 1) ? LIFT_DOO_SABIN : LIFT_INTERP_DUAL;
  lift_planFree(s->plan);
  s->plan = NULL;
  if (lift_planCreate(&s->plan, s->h.lev, L, mix) == LIFT_OK) return 0;
  mesh_freeHier(&s->h);
  return -1;
}

static void testRoundTrips(t_Counts *tc, g_Mesh *meshes, int nm, lift_Scheme sch) {
  unsigned long long seed = 11;
  int32_t maxAbs = 0;
  int runs = 0;
  for (int i = 0; i < nm; i++) {
    for (int L = 1; L <= 5; L++) {
      t_Setup s;
      if (setupMixed(&s, &meshes[i], L, sch)) {
        CHECKF(tc, 0, "%s L=%d: no hierarchy/plan", meshes[i].name, L);
        continue;
      }
      if (s.nFine > 40000 && L > 1) {
        teardown(&s);
        break;
      }
      size_t n = 3 * (size_t)s.nFine;
      int32_t *in = malloc(n * sizeof *in);
      for (int pat = 0; pat < 3; pat++) {
        for (size_t j = 0; j < n; j++) {
          unsigned long long r = t_rand(&seed);
          in[j] = pat == 0 ? (int32_t)(r % (2u * LIFT_MAX_COORD + 1)) - LIFT_MAX_COORD
                : pat == 1 ? ((r & 1) ? LIFT_MAX_COORD : -LIFT_MAX_COORD)
                           : (int32_t)(r % 2001) - 1000;
        }
        int rc = roundTrip(&s, in, &maxAbs);
        CHECKF(tc, rc == 0, "%s L=%d pattern %d: %s", meshes[i].name, L, pat, rc < 0 ? "analysis range error" : "mismatch");
        runs++;
      }
      double *X = refineAll(&s, &meshes[i]);
      smoothData(X, s.nFine, 30000.0, in);
      int rc = roundTrip(&s, in, &maxAbs);
      CHECKF(tc, rc == 0, "%s L=%d smooth", meshes[i].name, L);
      runs++;
      free(X);
      free(in);
      teardown(&s);
    }
  }
  printf("round trips (%s): %d runs, largest |coefficient| %ld (2^%.2f)\n", sch ? lift_schemeName(sch) : "mixed", runs,
         (long)maxAbs, log2((double)maxAbs));
}

static void testRefineZero(t_Counts *tc, g_Mesh *meshes, int nm) {
  int compared = 0;
  double worst = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    const int L = 3;
    if (setup(&s, &meshes[i], L)) {
      CHECK(tc, 0);
      continue;
    }
    double *P = malloc(3 * (size_t)s.nFine * sizeof *P), *Y = malloc(3 * (size_t)s.nFine * sizeof *Y);
    memcpy(P, meshes[i].pos, 3 * (size_t)meshes[i].nv * sizeof *P);
    for (int k = 0; k < L; k++) {
      const lift_Level *lv = &s.h.lev[k];
      o_doosabin(lv, P, Y);
      lift_refineZero(s.plan, k, P);
      double err = 0;
      for (size_t j = 0; j < 3 * (size_t)lv->nFine; j++) err = fmax(err, fabs(P[j] - Y[j]));
      CHECKF(tc, err < 1e-12, "%s step %d: |refineZero - Doo-Sabin| = %g", meshes[i].name, k, err);
      worst = fmax(worst, err);
      compared++;
    }
    free(P), free(Y);
    teardown(&s);
  }
  printf("refineZero vs Doo-Sabin oracle: %d steps, max deviation %.2e\n", compared, worst);
}

static int cmpD(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}
/* At the finest step (all sigma 1) slot i's scale is the LDL^T pivot D_ii of its corner; the scales
 * prepare reports (coarse: the designated pivots, details: their own) are a permutation of them. */
static void testPivots(t_Counts *tc) {
  static const double P3[] = {.6667, .6250, .6000}, P4[] = {.5625, .5, .5, .4444},
                      P5[] = {.5, .4346, .4345, .4303, .3846};
  int swaps = 0;
  for (int n = 3; n <= 5; n++) {
    g_Mesh m;
    g_prism(&m, n, 1); /* 2 n-gons + n quads */
    mesh_Hier h;
    mesh_Err err = {{0}};
    if (mesh_buildHier(&h, LIFT_TOPO_DUAL, 1, m.nv, m.nf, m.start, m.idx, 1u << 20, &err)) {
      CHECK(tc, 0);
      continue;
    }
    const lift_Level *lv = &h.lev[0];
    double *sf = malloc(lv->nFine * sizeof *sf), *sc = malloc(lv->nv * sizeof *sc);
    double *want = malloc(lv->nFine * sizeof *want), *got = malloc(lv->nFine * sizeof *got);
    for (uint32_t i = 0; i < lv->nFine; i++) sf[i] = 1.0;
    void *st = NULL;
    CHECK(tc, lift_opsDooSabin.prepare(&st, lv, sf, sc) == LIFT_OK);
    uint32_t k = 0;
    for (uint32_t f = 0; f < lv->nf; f++) {
      uint32_t deg = lv->faceVerts.start[f + 1] - lv->faceVerts.start[f];
      const double *p = deg == 3 ? P3 : deg == 4 ? P4 : P5;
      for (uint32_t j = 0; j < deg; j++) want[k++] = p[j];
    }
    for (uint32_t i = 0; i < lv->nFine; i++) got[i] = i < lv->nv ? sc[i] : sf[i];
    qsort(want, k, sizeof *want, cmpD);
    qsort(got, lv->nFine, sizeof *got, cmpD);
    double e = 0;
    for (uint32_t i = 0; i < k && k == lv->nFine; i++) e = fmax(e, fabs(want[i] - got[i]));
    CHECKF(tc, k == lv->nFine && e < 6e-5, "pivots of prism(%d): max deviation %g", n, e);
    /* each coarse scale is the largest pivot among the vertex's corners */
    int ok = 1;
    for (uint32_t v = 0; v < lv->nv; v++)
      for (uint32_t j = lv->vertCorners.start[v]; j < lv->vertCorners.start[v + 1]; j++) {
        uint32_t x = lv->vertCorners.idx[j];
        ok &= (x < lv->nv ? sc[x] : sf[x]) <= sc[v] * (1 + 1e-9) || x == v;
      }
    CHECK(tc, ok);
    /* the designated slot differs from slot v somewhere (the swap path is exercised): slot v's own
     * pivot, from its position in its face, is below the vertex's largest one */
    double Dn[3][5];
    for (int d = 3; d <= 5; d++)
      for (int j = 0; j < d; j++) Dn[d - 3][j] = (d == 3 ? P3 : d == 4 ? P4 : P5)[j];
    for (uint32_t f = 0; f < lv->nf; f++) {
      uint32_t o = lv->faceCorners.start[f], deg = lv->faceCorners.start[f + 1] - o;
      for (uint32_t j = 0; j < deg; j++)
        if (lv->faceCorners.idx[o + j] < lv->nv && Dn[deg - 3][j] < sc[lv->faceCorners.idx[o + j]] - 1e-3) swaps++;
    }
    lift_opsDooSabin.freeState(st);
    free(sf), free(sc), free(want), free(got);
    mesh_freeHier(&h);
  }
  CHECKF(tc, swaps > 0, "no designated corner away from slot v");
  printf("pivots n=3,4,5 match MATH.md 5 to 4 decimals; %d designated corners swapped into slot v\n", swaps);
}

static void testSubdivisionSurface(t_Counts *tc, g_Mesh *meshes, int nm) {
  int32_t worstDetail = 0;
  double worstBase = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    const int L = 4;
    if (setup(&s, &meshes[i], L)) {
      CHECK(tc, 0);
      continue;
    }
    size_t n = 3 * (size_t)s.nFine;
    double *P = calloc(n, sizeof *P);
    for (uint32_t j = 0; j < 3 * meshes[i].nv; j++) P[j] = 2000000.0 * meshes[i].pos[j];
    for (int k = 0; k < L; k++) lift_refineZero(s.plan, k, P);
    int32_t *x = malloc(n * sizeof *x);
    for (size_t j = 0; j < n; j++) x[j] = (int32_t)floor(P[j] + 0.5);
    CHECK(tc, lift_analyze(s.plan, x) == 0);
    int32_t md = 0;
    for (size_t j = 3 * (size_t)meshes[i].nv; j < n; j++) md = abs(x[j]) > md ? abs(x[j]) : md;
    double *pv = malloc(3 * (size_t)meshes[i].nv * sizeof *pv), mb = 0;
    lift_preview(s.plan, 0, x, pv);
    for (uint32_t j = 0; j < 3 * meshes[i].nv; j++) mb = fmax(mb, fabs(pv[j] - 2000000.0 * meshes[i].pos[j]));
    CHECKF(tc, md <= 128, "%s: details up to %d on a Doo-Sabin surface", meshes[i].name, md);
    CHECKF(tc, mb <= 2000, "%s: base preview off by %g", meshes[i].name, mb);
    worstDetail = md > worstDetail ? md : worstDetail;
    worstBase = fmax(worstBase, mb);
    free(P), free(x), free(pv);
    teardown(&s);
  }
  printf("Doo-Sabin surfaces (4 levels, scale 2e6): max |detail| %d, base preview deviation %.1f\n", worstDetail, worstBase);
}

static void testErrors(t_Counts *tc, lift_Scheme sch) {
  const lift_SchemeOps *ops = sch == LIFT_DOO_SABIN ? &lift_opsDooSabin : &lift_opsInterpDual;
  g_Mesh m;
  g_cube(&m);
  mesh_Hier h;
  mesh_Err err = {{0}};
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 1, m.nv, m.nf, m.start, m.idx, 1u << 20, &err) == 0);
  lift_Plan *p = NULL;
  CHECK(tc, lift_planCreate(&p, h.lev, 1, &sch) == LIFT_ERR_TOPOLOGY && p == NULL);
  double sf[64], sc[64];
  void *st = NULL;
  for (int i = 0; i < 64; i++) sf[i] = 1;
  CHECK(tc, ops->prepare(&st, &h.lev[0], sf, sc) == LIFT_ERR_TOPOLOGY && st == NULL);
  mesh_freeHier(&h);
  /* faces up to degree 64 are supported, larger ones rejected by prepare; interp-dual refuses the 64-gon
   * prism already by its work budget (each corner's estimate reads about 66 rows of 66 terms) but takes the
   * 16-gon one */
  g_Mesh *big = calloc(1, sizeof *big);
  static const int degrees[3] = {16, 64, 65};
  for (int i = 0; i < 3; i++) {
    int n = degrees[i];
    g_prism(big, n, 1);
    int rh = mesh_buildHier(&h, LIFT_TOPO_DUAL, 1, big->nv, big->nf, big->start, big->idx, 1u << 20, &err);
    if (rh == 0) {
      int rp = lift_planCreate(&p, h.lev, 1, &sch);
      int ok = n <= (sch == LIFT_INTERP_DUAL ? 16 : 64);
      CHECKF(tc, rp == (ok ? LIFT_OK : LIFT_ERR_TOPOLOGY), "%s, degree %d: planCreate %d", lift_schemeName(sch), n, rp);
      lift_planFree(p);
      mesh_freeHier(&h);
    } else {
      CHECKF(tc, n > 64, "degree %d: %s", n, err.msg); /* the hierarchy builder may refuse first */
    }
  }
  free(big);
  t_Setup s;
  if (setupWith(&s, &m, 1, sch) == 0) {
    int32_t *x = calloc(3 * (size_t)s.nFine, sizeof *x);
    x[4] = -LIFT_MAX_COORD - 1;
    CHECK(tc, lift_analyze(s.plan, x) == LIFT_ERR_RANGE);
    free(x);
    teardown(&s);
  } else {
    CHECK(tc, 0);
  }
}

static void testEntropy(t_Counts *tc) {
  g_Mesh m;
  g_cube(&m);
  const int L = 5;
  t_Setup s;
  if (setup(&s, &m, L)) {
    CHECK(tc, 0);
    return;
  }
  double *X = refineAll(&s, &m);
  size_t n = 3 * (size_t)s.nFine;
  int32_t *in = malloc(n * sizeof *in);
  for (int q = 0; q < 2; q++) {
    double scale = q ? 32000.0 : 2000.0;
    smoothData(X, s.nFine, scale, in);
    CHECK(tc, lift_analyze(s.plan, in) == 0);
    double h = bitsPerVertex(&s, in);
    printf("entropy (cube dual, L=%d, %u vertices, scale %.0f): doo-sabin %.3f bits/vertex\n", L, s.nFine, scale, h);
    CHECK(tc, h > 0 && h < 3 * 32);
  }
  free(X), free(in);
  teardown(&s);
}

/* ---- interp-dual ------------------------------------------------------------------------------- */
/* The mean chain's rounding: e_(i+1) = i/(i+1) e_i + r, |r| <= 1/2, so |g - mean| <= (k+1)/4 - 1/(2k). */
static void testAvgMeans(t_Counts *tc, g_Mesh *meshes, int nm) {
  unsigned long long seed = 5;
  double worst = 0;
  int bad = 0, checked = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    if (setupWith(&s, &meshes[i], 2, LIFT_INTERP_DUAL)) {
      CHECK(tc, 0);
      continue;
    }
    const lift_Level *lv = &s.h.lev[1];
    size_t n = 3 * (size_t)s.nFine;
    int32_t *in = malloc(n * sizeof *in), *x = malloc(n * sizeof *x);
    for (size_t j = 0; j < n; j++) in[j] = (int32_t)(t_rand(&seed) % 2000001) - 1000000;
    memcpy(x, in, n * sizeof *x);
    CHECK(tc, lift_analyzeStep(s.plan, 1, x) == LIFT_OK);
    for (uint32_t v = 0; v < lv->nv; v++) {
      uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
      for (int c = 0; c < 3; c++) {
        double mean = 0;
        for (uint32_t j = 0; j < k; j++) mean += in[3 * lv->vertCorners.idx[a + j] + c];
        double e = fabs(x[3 * v + c] - mean / k);
        worst = fmax(worst, e);
        bad += e > (k + 1) / 4.0 - 1.0 / (2.0 * k) + 1e-9;
        checked++;
      }
    }
    free(in), free(x);
    teardown(&s);
  }
  CHECKF(tc, bad == 0 && checked > 0, "interp-dual: %d of %d coarse values off their corners' mean", bad, checked);
  printf("interp-dual means: %d coarse values, max |value - corners' mean| %.3f\n", checked, worst);
}

/* On Doo-Sabin surfaces the prediction DS (I + (I - M)) m misses only the (I - M)^2 term, which shrinks
 * with the level: each finer level's largest detail is at most 0.6 of the previous one (measured: 0.48,
 * set by the extraordinary vertices of these small bases), and the finest is below 0.4% of the size. */
static void testAvgSurface(t_Counts *tc, g_Mesh *meshes, int nm) {
  const int L = 4;
  double worstRatio = 0;
  int32_t worstFine = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    if (setupWith(&s, &meshes[i], L, LIFT_INTERP_DUAL)) {
      CHECK(tc, 0);
      continue;
    }
    size_t n = 3 * (size_t)s.nFine;
    double *X = calloc(n, sizeof *X), *Y = calloc(n, sizeof *Y);
    for (uint32_t j = 0; j < 3 * meshes[i].nv; j++) X[j] = 2000000.0 * meshes[i].pos[j];
    for (int k = 0; k < L; k++) {
      o_doosabin(&s.h.lev[k], X, Y);
      memcpy(X, Y, 3 * (size_t)s.h.nVerts[k + 1] * sizeof *X);
    }
    int32_t *x = malloc(n * sizeof *x);
    for (size_t j = 0; j < n; j++) x[j] = (int32_t)floor(X[j] + 0.5);
    CHECK(tc, lift_analyze(s.plan, x) == 0);
    int32_t md[MESH_MAX_LEVELS + 1] = {0};
    for (int k = 1; k <= L; k++)
      for (size_t j = 3 * (size_t)s.h.nVerts[k - 1]; j < 3 * (size_t)s.h.nVerts[k]; j++)
        md[k] = abs(x[j]) > md[k] ? abs(x[j]) : md[k];
    for (int k = 3; k <= L; k++) {
      double r = (double)md[k] / (md[k - 1] > 0 ? md[k - 1] : 1);
      CHECKF(tc, r <= 0.6, "%s: largest detail of level %d is %.2f of level %d's", meshes[i].name, k, r, k - 1);
      worstRatio = fmax(worstRatio, r);
    }
    CHECKF(tc, md[L] <= 8000, "%s: details up to %d at level %d", meshes[i].name, md[L], L);
    worstFine = md[L] > worstFine ? md[L] : worstFine;
    free(X), free(Y), free(x);
    teardown(&s);
  }
  printf("interp-dual on Doo-Sabin surfaces (scale 2e6, %d levels): finest |detail| <= %d, level-to-level ratio <= %.3f\n",
         L, worstFine, worstRatio);
}

/* Zero details: integer synthesis lands within rounding of refineZero, which keeps each corner mean. */
static void testAvgRefineZero(t_Counts *tc, g_Mesh *meshes, int nm) {
  unsigned long long seed = 21;
  double worst = 0, worstMean = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    if (setupWith(&s, &meshes[i], 1, LIFT_INTERP_DUAL)) {
      CHECK(tc, 0);
      continue;
    }
    const lift_Level *lv = &s.h.lev[0];
    size_t n = 3 * (size_t)s.nFine;
    int32_t *x = calloc(n, sizeof *x);
    double *P = calloc(n, sizeof *P);
    for (size_t j = 0; j < 3 * (size_t)lv->nv; j++) x[j] = (int32_t)(t_rand(&seed) % 200001) - 100000, P[j] = x[j];
    double *coarse = malloc(3 * (size_t)lv->nv * sizeof *coarse);
    memcpy(coarse, P, 3 * (size_t)lv->nv * sizeof *coarse);
    lift_synthesizeStep(s.plan, 0, x);
    lift_refineZero(s.plan, 0, P);
    double e = 0;
    for (size_t j = 0; j < n; j++) e = fmax(e, fabs(P[j] - x[j]));
    for (uint32_t v = 0; v < lv->nv; v++) {
      uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
      for (int c = 0; c < 3; c++) {
        double mean = 0;
        for (uint32_t j = 0; j < k; j++) mean += P[3 * lv->vertCorners.idx[a + j] + c] / k;
        worstMean = fmax(worstMean, fabs(mean - coarse[3 * v + c]));
      }
    }
    /* per corner: the chain's rounding (<= (k+1)/4, k <= 12) plus the predicted difference's (<= 1/2) */
    CHECKF(tc, e <= 4.0, "%s: zero-detail synthesis %.2f off refineZero", meshes[i].name, e);
    CHECKF(tc, worstMean < 1e-6, "%s: refineZero moved a corner mean by %g", meshes[i].name, worstMean);
    worst = fmax(worst, e);
    free(x), free(P), free(coarse);
    teardown(&s);
  }
  printf("interp-dual zero details: integer synthesis within %.2f of refineZero; corner means kept to %.1e\n", worst,
         worstMean);
}

static int dumpScheme(lift_Scheme sch) {
  g_Mesh *meshes = malloc(40 * sizeof *meshes);
  int nm = g_count(meshes);
  unsigned long long seed = 99, hash = 1469598103934665603ULL;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    if (setupWith(&s, &meshes[i], 3, sch)) return 1;
    size_t n = 3 * (size_t)s.nFine;
    int32_t *x = malloc(n * sizeof *x);
    for (size_t j = 0; j < n; j++) x[j] = (int32_t)(t_rand(&seed) % 200001) - 100000;
    if (lift_analyze(s.plan, x)) return 1;
    for (size_t j = 0; j < n; j++) hash = (hash ^ (uint32_t)x[j]) * 1099511628211ULL;
    double *sc = malloc(s.nFine * sizeof *sc);
    lift_levelScale(s.plan, 0, sc);
    for (uint32_t j = 0; j < s.h.nVerts[0]; j++) {
      uint64_t u;
      memcpy(&u, &sc[j], sizeof u);
      hash = (hash ^ u) * 1099511628211ULL;
    }
    double *P = calloc(3 * (size_t)s.nFine, sizeof *P); /* zero-detail refinement too */
    memcpy(P, meshes[i].pos, 3 * (size_t)meshes[i].nv * sizeof *P);
    for (int k = 0; k < s.h.levels; k++) lift_refineZero(s.plan, k, P);
    for (size_t j = 0; j < 3 * (size_t)s.nFine; j++) {
      uint64_t u;
      memcpy(&u, &P[j], sizeof u);
      hash = (hash ^ u) * 1099511628211ULL;
    }
    free(P);
    free(sc);
    free(x);
    teardown(&s);
  }
  free(meshes);
  printf("%s %016llx\n", lift_schemeName(sch), hash);
  return 0;
}
static int dump(void) { return dumpScheme(LIFT_DOO_SABIN) || dumpScheme(LIFT_INTERP_DUAL); }

int main(int argc, char **argv) {
  if (argc > 1 && strcmp(argv[1], "--dump") == 0) return dump();
  t_Counts tc = {0, 0};
  g_Mesh *meshes = malloc(40 * sizeof *meshes);
  int nm = g_count(meshes);
  static const lift_Scheme dual[2] = {LIFT_DOO_SABIN, LIFT_INTERP_DUAL};
  testRoundTrips(&tc, meshes, nm, 0); /* mixed per level */
  for (int d = 0; d < 2; d++) {
    testRoundTrips(&tc, meshes, nm, dual[d]);
    g_Mesh *w = malloc(sizeof *w);
    g_bipyramid(w, 12, 0);
    testWorstCase(&tc, w, 2, dual[d]);
    g_cube(w);
    testWorstCase(&tc, w, 4, dual[d]);
    free(w);
    testErrors(&tc, dual[d]);
  }
  testRefineZero(&tc, meshes, nm);
  testPivots(&tc);
  testSubdivisionSurface(&tc, meshes, nm);
  testEntropy(&tc);
  testAvgMeans(&tc, meshes, nm);
  testAvgSurface(&tc, meshes, nm);
  testAvgRefineZero(&tc, meshes, nm);
#ifndef T_NO_REMESH
  lt_testPreset(&tc, LIFT_TOPO_DUAL, "dual", k_presetSchemes, (int)(sizeof k_presetSchemes / sizeof *k_presetSchemes));
#endif
  free(meshes);
  return t_report("t_lift_ds", &tc);
}
