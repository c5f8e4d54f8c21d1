/* t_lift_cc.c -- Catmull-Clark integer lifting wavelets (lift/lift_cc.c):
 * exact round trips (random, +-2^24 extremes, smooth data) over many quad hierarchies (valences 3..12,
 * n-gon faces, boundaries, L = 1..5); zero-detail synthesis == Catmull-Clark subdivision computed by an
 * independent oracle from face lists; scale tracking; small details on subdivision surfaces; errors;
 * order-0 entropy of Catmull-Clark vs cubic on the same smooth hierarchy.
 * `t_lift_cc --dump` prints a hash of coefficients (tests/sh_bitexact_ccds.sh compares compilers). */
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
static void g_grid(g_Mesh *m, int a, int b) {
  memset(m, 0, sizeof *m);
  m->name = "open grid";
  for (int i = 0; i <= a; i++)
    for (int j = 0; j <= b; j++) g_vert(m, i, j, 0.1 * ((i * 7 + j * 3) % 5));
  for (int i = 0; i < a; i++)
    for (int j = 0; j < b; j++) {
      uint32_t q[4] = {(uint32_t)(i * (b + 1) + j), (uint32_t)((i + 1) * (b + 1) + j), (uint32_t)((i + 1) * (b + 1) + j + 1),
                       (uint32_t)(i * (b + 1) + j + 1)};
      g_face(m, 4, q);
    }
}
static void g_ngon(g_Mesh *m, int n) {
  memset(m, 0, sizeof *m);
  m->name = "single n-gon";
  uint32_t c[64];
  for (int i = 0; i < n; i++) g_vert(m, cos(2 * M_PI * i / n), sin(2 * M_PI * i / n), 0.05 * i), c[i] = (uint32_t)i;
  g_face(m, n, c);
}

/* ---- independent Catmull-Clark oracle (from face lists) ------------------------------------------ */
typedef struct { uint32_t a, b, nf; double fsum[3]; } o_Edge;
static int o_cmp(const void *x, const void *y) {
  const o_Edge *p = x, *q = y;
  return p->a != q->a ? (p->a < q->a ? -1 : 1) : p->b != q->b ? (p->b < q->b ? -1 : 1) : 0;
}
static o_Edge *o_find(o_Edge *E, size_t n, uint32_t a, uint32_t b) {
  o_Edge key = {a < b ? a : b, a < b ? b : a, 0, {0, 0, 0}};
  return bsearch(&key, E, n, sizeof *E, o_cmp);
}
/* One CC step of positions X (level k, nv vertices, faces F) into Y (slots of lev). Vertex rule:
 * rule3 = 0: textbook CC at every valence; 1: averaging rule at interior valence 3 (our scheme). */
static void o_subdivide(const lift_Level *lv, const lift_Csr *F, const double *X, double *Y, int rule3, uint32_t *valOut) {
  uint32_t nv = lv->nv, nf = F->rows, nc = F->start[nf];
  o_Edge *E = calloc(nc, sizeof *E);
  double *fp = calloc(3 * (size_t)nf, sizeof *fp);
  size_t ne = 0;
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t n = F->start[f + 1] - F->start[f];
    for (uint32_t i = 0; i < n; i++)
      for (int c = 0; c < 3; c++) fp[3 * f + c] += X[3 * F->idx[F->start[f] + i] + c] / n;
    for (uint32_t i = 0; i < n; i++) {
      uint32_t a = F->idx[F->start[f] + i], b = F->idx[F->start[f] + (i + 1) % n];
      E[ne].a = a < b ? a : b, E[ne].b = a < b ? b : a, E[ne].nf = 1;
      for (int c = 0; c < 3; c++) E[ne].fsum[c] = fp[3 * f + c];
      ne++;
    }
  }
  qsort(E, ne, sizeof *E, o_cmp);
  size_t m = 0; /* merge duplicates */
  for (size_t i = 0; i < ne; i++) {
    if (m && E[m - 1].a == E[i].a && E[m - 1].b == E[i].b) {
      E[m - 1].nf++;
      for (int c = 0; c < 3; c++) E[m - 1].fsum[c] += E[i].fsum[c];
    } else {
      E[m++] = E[i];
    }
  }
  ne = m;
  for (uint32_t f = 0; f < nf; f++)
    for (int c = 0; c < 3; c++) Y[3 * ((size_t)nv + lv->ne + f) + c] = fp[3 * f + c];
  for (uint32_t e = 0; e < lv->ne; e++) {
    uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
    o_Edge *q = o_find(E, ne, a, b);
    for (int c = 0; c < 3; c++)
      Y[3 * ((size_t)nv + e) + c] = q->nf == 2 ? (X[3 * a + c] + X[3 * b + c] + q->fsum[c]) / 4 : (X[3 * a + c] + X[3 * b + c]) / 2;
  }
  /* vertices: valence, boundary, Q (avg face points), R (avg edge midpoints), boundary neighbours */
  double *Q = calloc(3 * (size_t)nv, sizeof *Q), *R = calloc(3 * (size_t)nv, sizeof *R), *B = calloc(3 * (size_t)nv, sizeof *B);
  uint32_t *val = calloc(nv, sizeof *val), *nfv = calloc(nv, sizeof *nfv), *bnd = calloc(nv, sizeof *bnd);
  for (uint32_t f = 0; f < nf; f++)
    for (uint32_t i = F->start[f]; i < F->start[f + 1]; i++) {
      nfv[F->idx[i]]++;
      for (int c = 0; c < 3; c++) Q[3 * F->idx[i] + c] += fp[3 * f + c];
    }
  for (size_t i = 0; i < ne; i++) {
    uint32_t ab[2] = {E[i].a, E[i].b};
    for (int s = 0; s < 2; s++) {
      uint32_t v = ab[s], o = ab[1 - s];
      val[v]++;
      for (int c = 0; c < 3; c++) R[3 * v + c] += (X[3 * v + c] + X[3 * o + c]) / 2;
      if (E[i].nf == 1) {
        bnd[v]++;
        for (int c = 0; c < 3; c++) B[3 * v + c] += X[3 * o + c];
      }
    }
  }
  for (uint32_t v = 0; v < nv; v++) {
    double n = val[v];
    for (int c = 0; c < 3; c++) {
      double x = X[3 * v + c], q = Q[3 * v + c] / nfv[v], r = R[3 * v + c] / n, y;
      if (bnd[v]) y = (6 * x + B[3 * v + c]) / 8;
      else if (rule3 && val[v] == 3) y = x / 2 + (2 * r - x) / 4 + q / 4; /* avg(ring) = 2R - v */
      else y = (q + 2 * r + (n - 3) * x) / n;
      Y[3 * v + c] = y;
    }
    if (valOut) valOut[v] = bnd[v] ? 0 : val[v];
  }
  free(E), free(fp), free(Q), free(R), free(B), free(val), free(nfv), free(bnd);
}

/* ---- helpers ------------------------------------------------------------------------------------- */

static int setup(t_Setup *s, const g_Mesh *m, int L, lift_Scheme scheme) {
  return lt_setup(s, m, L, LIFT_TOPO_QUAD, scheme);
}

/* Float positions of every level by the oracle (averaging rule at valence 3 = our scheme). */
static double *refineAll(const t_Setup *s, const g_Mesh *m) {
  int L = s->h.levels;
  double *X = malloc(3 * (size_t)s->nFine * sizeof *X), *Y = malloc(3 * (size_t)s->nFine * sizeof *Y);
  memcpy(X, m->pos, 3 * (size_t)m->nv * sizeof *X);
  for (int k = 0; k < L; k++) {
    o_subdivide(&s->h.lev[k], mesh_hierFaces(&s->h, k), X, Y, 1, NULL);
    memcpy(X, Y, 3 * (size_t)s->h.nVerts[k + 1] * sizeof *X);
  }
  free(Y);
  return X;
}




/* Worst-case input: the analysis is linear up to rounding, so the input that maximizes coefficient i
 * is sign(M_ij) * 2^24, M from impulse responses. Its result must fit (and invert exactly). */
static void testWorstCase(t_Counts *tc, const g_Mesh *m, int L) {
  t_Setup s;
  if (setup(&s, m, L, LIFT_CATMULL_CLARK)) {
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
  printf("worst case %s L=%d: gain %.1f, coefficient 2^%.2f\n", m->name, L, row[at], log2(got));
  free(row), free(x), free(in);
  teardown(&s);
}

#ifndef T_NO_REMESH
static const lift_Scheme k_presetSchemes[] = {LIFT_CATMULL_CLARK, LIFT_CUBIC};
#endif

/* ---- tests --------------------------------------------------------------------------------------- */
static int g_count(g_Mesh *list) {
  int n = 0;
  g_cube(&list[n++]);
  for (int k = 3; k <= 12; k += 3) g_prism(&list[n++], k, 1);
  for (int k = 3; k <= 12; k++) g_bipyramid(&list[n++], k, 0);
  g_bipyramid(&list[n++], 7, 1);
  g_prism(&list[n++], 5, 0);
  g_torus(&list[n++], 4, 3);
  g_grid(&list[n++], 3, 2);
  g_ngon(&list[n++], 6);
  return n;
}

static void testRoundTrips(t_Counts *tc, g_Mesh *meshes, int nm) {
  unsigned long long seed = 7;
  int32_t maxAbs = 0;
  int runs = 0;
  for (int i = 0; i < nm; i++) {
    for (int L = 1; L <= 5; L++) {
      t_Setup s;
      if (setup(&s, &meshes[i], L, LIFT_CATMULL_CLARK)) {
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
          in[j] = pat == 0 ? (int32_t)(r % (2u * LIFT_MAX_COORD + 1)) - LIFT_MAX_COORD /* uniform */
                : pat == 1 ? ((r & 1) ? LIFT_MAX_COORD : -LIFT_MAX_COORD)             /* extremes */
                           : (int32_t)(r % 2001) - 1000;                                /* small */
        }
        int rc = roundTrip(&s, in, &maxAbs);
        CHECKF(tc, rc == 0, "%s L=%d pattern %d: %s", meshes[i].name, L, pat, rc < 0 ? "analysis range error" : "mismatch");
        runs++;
      }
      /* smooth data on the refined surface, 16-bit scale */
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
  printf("round trips: %d runs, largest |coefficient| %ld (2^%.2f)\n", runs, (long)maxAbs, log2((double)maxAbs));
}

/* zero-detail synthesis (lift_refineZero) == the oracle, one step at a time from the same coarse
 * positions: textbook Catmull-Clark at every vertex of valence != 3, averaging rule at valence 3 */
static void testRefineZero(t_Counts *tc, g_Mesh *meshes, int nm) {
  int compared = 0;
  double worst = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    int L = 3;
    if (setup(&s, &meshes[i], L, LIFT_CATMULL_CLARK)) {
      CHECK(tc, 0);
      continue;
    }
    double *P = malloc(3 * (size_t)s.nFine * sizeof *P), *Y = malloc(3 * (size_t)s.nFine * sizeof *Y),
           *Y3 = malloc(3 * (size_t)s.nFine * sizeof *Y3);
    uint32_t *val = malloc(s.nFine * sizeof *val);
    memcpy(P, meshes[i].pos, 3 * (size_t)meshes[i].nv * sizeof *P);
    for (int k = 0; k < L; k++) {
      const lift_Level *lv = &s.h.lev[k];
      o_subdivide(lv, mesh_hierFaces(&s.h, k), P, Y, 0, val);
      o_subdivide(lv, mesh_hierFaces(&s.h, k), P, Y3, 1, NULL);
      lift_refineZero(s.plan, k, P);
      double err = 0, err3 = 0;
      for (uint32_t j = 0; j < lv->nFine; j++)
        for (int c = 0; c < 3; c++) {
          double d = fabs(P[3 * j + c] - (j < lv->nv && val[j] == 3 ? Y3 : Y)[3 * j + c]);
          if (j < lv->nv && val[j] == 3) err3 = d > err3 ? d : err3;
          else err = d > err ? d : err;
        }
      CHECKF(tc, err < 1e-12 && err3 < 1e-12, "%s step %d: |refineZero - CC| = %g (valence 3: %g)", meshes[i].name, k, err, err3);
      worst = fmax(worst, fmax(err, err3));
      compared++;
    }
    free(P), free(Y), free(Y3), free(val);
    teardown(&s);
  }
  printf("refineZero vs Catmull-Clark oracle: %d steps, max deviation %.2e\n", compared, worst);
}

/* scales: coarse slot of valence n gets c(n) = (n-3)/n (1/4 at n <= 3, 1/2 on the boundary) */
static void testScales(t_Counts *tc) {
  g_Mesh m;
  g_bipyramid(&m, 7, 1); /* apex valence 7, boundary ring */
  t_Setup s;
  if (setup(&s, &m, 2, LIFT_CATMULL_CLARK)) {
    CHECK(tc, 0);
    return;
  }
  double *sc = malloc(s.nFine * sizeof *sc);
  lift_levelScale(s.plan, 1, sc);
  const lift_Level *lv = &s.h.lev[1];
  int ok = 1;
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t n = lv->vertEdges.start[v + 1] - lv->vertEdges.start[v];
    double want = lv->vertBoundary[v] ? 0.5 : n <= 3 ? 0.25 : (n - 3.0) / n;
    ok &= fabs(sc[v] - want) < 1e-15;
  }
  CHECK(tc, ok);
  lift_levelScale(s.plan, 0, sc); /* level 0: product over two steps */
  CHECKF(tc, fabs(sc[7] - 16.0 / 49) < 1e-15, "apex scale %g", sc[7]);
  CHECKF(tc, fabs(sc[0] - 0.25) < 1e-15, "boundary scale %g", sc[0]);
  free(sc);
  teardown(&s);
}

/* Quantized Catmull-Clark surfaces (zero details in float) give small integer details, and the
 * true-scale preview of the base is close to the base positions. */
static void testSubdivisionSurface(t_Counts *tc, g_Mesh *meshes, int nm) {
  int32_t worstDetail = 0;
  double worstBase = 0;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    int L = 4;
    if (setup(&s, &meshes[i], L, LIFT_CATMULL_CLARK)) {
      CHECK(tc, 0);
      continue;
    }
    if (s.nFine > 60000) {
      teardown(&s);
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
    /* rounding noise (not the scale) bounds both: details and the base's deviation (< 1e-3 here) */
    double *pv = malloc(3 * (size_t)meshes[i].nv * sizeof *pv), mb = 0;
    lift_preview(s.plan, 0, x, pv);
    for (uint32_t j = 0; j < 3 * meshes[i].nv; j++) mb = fmax(mb, fabs(pv[j] - 2000000.0 * meshes[i].pos[j]));
    CHECKF(tc, md <= 128, "%s: details up to %d on a subdivision surface", meshes[i].name, md);
    CHECKF(tc, mb <= 2000, "%s: base preview off by %g", meshes[i].name, mb);
    worstDetail = md > worstDetail ? md : worstDetail;
    worstBase = fmax(worstBase, mb);
    free(P), free(x), free(pv);
    teardown(&s);
  }
  printf("subdivision surfaces (4 levels, scale 2e6): max |detail| %d, base preview deviation %.1f\n", worstDetail, worstBase);
}

static void testErrors(t_Counts *tc) {
  g_Mesh m;
  g_bipyramid(&m, 5, 0);
  mesh_Hier h;
  mesh_Err err = {{0}};
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 1, m.nv, m.nf, m.start, m.idx, 1u << 20, &err) == 0);
  lift_Scheme sch = LIFT_CATMULL_CLARK;
  lift_Plan *p = NULL;
  CHECK(tc, lift_planCreate(&p, h.lev, 1, &sch) == LIFT_ERR_TOPOLOGY && p == NULL);
  /* the ops themselves reject a non-quad level too */
  double sf[64] = {0}, sc[64];
  void *st = NULL;
  for (int i = 0; i < 64; i++) sf[i] = 1;
  CHECK(tc, lift_opsCatmullClark.prepare(&st, &h.lev[0], sf, sc) == LIFT_ERR_TOPOLOGY && st == NULL);
  mesh_freeHier(&h);
  /* out-of-range input is rejected, not transformed */
  g_cube(&m);
  t_Setup s;
  if (setup(&s, &m, 1, LIFT_CATMULL_CLARK) == 0) {
    int32_t *x = calloc(3 * (size_t)s.nFine, sizeof *x);
    x[5] = LIFT_MAX_COORD + 1;
    CHECK(tc, lift_analyze(s.plan, x) == LIFT_ERR_RANGE);
    free(x);
    teardown(&s);
  } else {
    CHECK(tc, 0);
  }
}

/* order-0 entropy of CC vs cubic coefficients on one smooth quad hierarchy (report) */
static void testEntropy(t_Counts *tc) {
  g_Mesh m;
  g_cube(&m);
  const int L = 5;
  t_Setup cc, cu;
  if (setup(&cc, &m, L, LIFT_CATMULL_CLARK) || setup(&cu, &m, L, LIFT_CUBIC)) {
    CHECK(tc, 0);
    return;
  }
  double *X = refineAll(&cc, &m);
  size_t n = 3 * (size_t)cc.nFine;
  int32_t *in = malloc(n * sizeof *in), *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
  for (int q = 0; q < 2; q++) {
    double scale = q ? 32000.0 : 2000.0; /* ~12 and ~16 bit */
    smoothData(X, cc.nFine, scale, in);
    memcpy(a, in, n * sizeof *a);
    memcpy(b, in, n * sizeof *b);
    CHECK(tc, lift_analyze(cc.plan, a) == 0 && lift_analyze(cu.plan, b) == 0);
    double hcc = bitsPerVertex(&cc, a), hcu = bitsPerVertex(&cu, b);
    printf("entropy (cube, L=%d, %u vertices, scale %.0f): catmull-clark %.3f, cubic %.3f bits/vertex\n", L, cc.nFine,
           scale, hcc, hcu);
    CHECK(tc, hcc > 0 && hcc < 3 * 32);
  }
  free(X), free(in), free(a), free(b);
  teardown(&cc);
  teardown(&cu);
}

/* coefficient hash for the cross-compiler check */
static int dump(void) {
  g_Mesh *meshes = malloc(40 * sizeof *meshes);
  int nm = g_count(meshes);
  unsigned long long seed = 99, hash = 1469598103934665603ULL;
  for (int i = 0; i < nm; i++) {
    t_Setup s;
    if (setup(&s, &meshes[i], 3, LIFT_CATMULL_CLARK)) return 1;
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
  printf("cc %016llx\n", hash);
  return 0;
}

int main(int argc, char **argv) {
  if (argc > 1 && strcmp(argv[1], "--dump") == 0) return dump();
  t_Counts tc = {0, 0};
  g_Mesh *meshes = malloc(40 * sizeof *meshes);
  int nm = g_count(meshes);
  testRoundTrips(&tc, meshes, nm);
  testRefineZero(&tc, meshes, nm);
  testScales(&tc);
  testSubdivisionSurface(&tc, meshes, nm);
  g_Mesh *w = malloc(sizeof *w);
  g_bipyramid(w, 12, 0);
  testWorstCase(&tc, w, 3);
  g_cube(w);
  testWorstCase(&tc, w, 4);
  free(w);
  testErrors(&tc);
  testEntropy(&tc);
#ifndef T_NO_REMESH
  lt_testPreset(&tc, LIFT_TOPO_QUAD, "quad", k_presetSchemes, (int)(sizeof k_presetSchemes / sizeof *k_presetSchemes));
#endif
  free(meshes);
  return t_report("t_lift_cc", &tc);
}
