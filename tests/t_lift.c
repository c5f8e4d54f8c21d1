/* t_lift.c -- lift/: exact round trips (random and extreme values, every scheme of this file, closed and
 * open hierarchies, valences 3..12, n-gon base faces, L = 1..6), zero-detail refinement against
 * independent references (bicubic/bilinear tensor rules on a torus, Loop subdivision), Loop update
 * weights, scales, error paths. */
#include <math.h>
#include <pthread.h>
#include <string.h>
#include "lift_impl.h"
#include "mesh_hier.h"
#include "test.h"

#define T_PI 3.14159265358979323846

/* ---- base-mesh generators (CSR faces) ------------------------------------------------------------- */
typedef struct {
  const char *name;
  uint32_t nv, nf;
  uint32_t start[512], idx[2048];
} Base;

static void addFace(Base *b, int n, const uint32_t *c) {
  uint32_t s = b->start[b->nf];
  for (int i = 0; i < n; i++) b->idx[s + i] = c[i];
  b->nf++;
  b->start[b->nf] = s + (uint32_t)n;
}
static void add3(Base *b, uint32_t x, uint32_t y, uint32_t z) { uint32_t c[3] = {x, y, z}; addFace(b, 3, c); }
static void add4(Base *b, uint32_t x, uint32_t y, uint32_t z, uint32_t w) {
  uint32_t c[4] = {x, y, z, w};
  addFace(b, 4, c);
}
static void init(Base *b, const char *name, uint32_t nv) {
  memset(b, 0, sizeof *b);
  b->name = name;
  b->nv = nv;
}

/* m x n torus of quads (all valence 4); vertex (i, j) = i * n + j */
static void quadTorus(Base *b, uint32_t m, uint32_t n) {
  init(b, "quad-torus", m * n);
  for (uint32_t i = 0; i < m; i++)
    for (uint32_t j = 0; j < n; j++)
      add4(b, i * n + j, ((i + 1) % m) * n + j, ((i + 1) % m) * n + (j + 1) % n, i * n + (j + 1) % n);
}
/* same torus, each quad split into two triangles (all valence 6) */
static void triTorus(Base *b, uint32_t m, uint32_t n) {
  init(b, "tri-torus", m * n);
  for (uint32_t i = 0; i < m; i++)
    for (uint32_t j = 0; j < n; j++) {
      uint32_t a = i * n + j, bb = ((i + 1) % m) * n + j, c = ((i + 1) % m) * n + (j + 1) % n, d = i * n + (j + 1) % n;
      add3(b, a, bb, c);
      add3(b, a, c, d);
    }
}
/* open m x n grid of quads (boundary, corners of valence 2) */
static void quadGrid(Base *b, uint32_t m, uint32_t n) {
  init(b, "quad-grid", (m + 1) * (n + 1));
  for (uint32_t i = 0; i < m; i++)
    for (uint32_t j = 0; j < n; j++)
      add4(b, i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1);
}
static void cube(Base *b) {
  init(b, "cube", 8);
  static const uint32_t f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (int i = 0; i < 6; i++) add4(b, f[i][0], f[i][1], f[i][2], f[i][3]);
}
/* n-gon prism: two n-gon caps + n quads (n-gon faces, valence 3) */
static void prism(Base *b, uint32_t n) {
  init(b, "prism", 2 * n);
  uint32_t cap[64];
  for (uint32_t i = 0; i < n; i++) cap[i] = n - 1 - i;
  addFace(b, (int)n, cap);
  for (uint32_t i = 0; i < n; i++) cap[i] = n + i;
  addFace(b, (int)n, cap);
  for (uint32_t i = 0; i < n; i++) add4(b, i, (i + 1) % n, n + (i + 1) % n, n + i);
}
/* bipyramid: n-ring 0..n-1, apexes n (top) and n+1: two vertices of valence n, triangles */
static void bipyramid(Base *b, uint32_t n) {
  init(b, "bipyramid", n + 2);
  for (uint32_t i = 0; i < n; i++) {
    add3(b, i, (i + 1) % n, n);
    add3(b, (i + 1) % n, i, n + 1);
  }
}
/* open fan: centre n of valence n (interior) surrounded by a ring with boundary, plus a second ring */
static void disk(Base *b, uint32_t n) {
  init(b, "disk", 2 * n + 1);
  for (uint32_t i = 0; i < n; i++) {
    uint32_t j = (i + 1) % n;
    add3(b, 2 * n, i, j);
    add3(b, i, n + i, j);
    add3(b, j, n + i, n + j);
  }
}
/* open box: cube minus its top face (boundary loop of 4, boundary valences 3) */
static void openBox(Base *b) {
  init(b, "open-box", 8);
  static const uint32_t f[5][4] = {{0, 3, 2, 1}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (int i = 0; i < 5; i++) add4(b, f[i][0], f[i][1], f[i][2], f[i][3]);
}
/* two-blobs base (CORPUS.md): 16 V / 14 F */
static void twoBlobs(Base *b) {
  init(b, "two-blobs", 16);
  static const uint32_t A[5][4] = {{0, 1, 3, 2}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  static const uint32_t T[4][4] = {{4, 12, 13, 5}, {5, 13, 15, 7}, {7, 15, 14, 6}, {6, 14, 12, 4}};
  for (int i = 0; i < 5; i++) add4(b, A[i][0], A[i][1], A[i][2], A[i][3]);
  for (int i = 0; i < 5; i++) add4(b, A[i][3] + 8, A[i][2] + 8, A[i][1] + 8, A[i][0] + 8);
  for (int i = 0; i < 4; i++) add4(b, T[i][0], T[i][1], T[i][2], T[i][3]);
}
/* two quads glued along their boundary: the smallest closed quad base (4 vertices of valence 2) */
static void pillow(Base *b) {
  init(b, "pillow", 4);
  add4(b, 0, 1, 2, 3);
  add4(b, 3, 2, 1, 0);
}
static void icosahedron(Base *b) {
  init(b, "icosahedron", 12);
  static const uint32_t f[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int i = 0; i < 20; i++) add3(b, f[i][0], f[i][1], f[i][2]);
}
static void tetra(Base *b) {
  init(b, "tetrahedron", 4);
  add3(b, 0, 2, 1); add3(b, 0, 1, 3); add3(b, 1, 2, 3); add3(b, 2, 0, 3);
}

static int build(t_Counts *tc, mesh_Hier *h, const Base *b, lift_Topology topo, int L) {
  mesh_Err err = {{0}};
  int rc = mesh_buildHier(h, topo, L, b->nv, b->nf, b->start, b->idx, 1u << 24, &err);
  CHECKF(tc, rc == 0, "%s L=%d: %s", b->name, L, err.msg);
  return rc == 0;
}

/* ---- round trips ---------------------------------------------------------------------------------- */
typedef enum { PAT_RANDOM, PAT_EXTREME_RANDOM, PAT_ALTERNATE, PAT_TYPE } Pattern;

/* Fills the finest level; PAT_TYPE puts +max on slots that were coarse vertices at the last step and -max
 * on the others (what the high-pass amplifies most), PAT_ALTERNATE alternates by slot parity. */
static void fill(int32_t *x, const mesh_Hier *h, Pattern p, unsigned long long *seed) {
  const uint32_t n = h->nVerts[h->levels];
  const int32_t M = LIFT_MAX_COORD;
  for (uint32_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) {
      int32_t v;
      switch (p) {
      case PAT_RANDOM: v = (int32_t)(t_rand(seed) % (2u * M + 1)) - M; break;
      case PAT_EXTREME_RANDOM: v = (t_rand(seed) & 1) ? M : -M; break;
      case PAT_ALTERNATE: v = ((i + (uint32_t)c) & 1) ? M : -M; break;
      default: {
        uint32_t k = h->levels - 1, nvk = h->lev[k].nv, nek = h->lev[k].ne;
        v = i < nvk ? M : (i < nvk + nek ? -M : M);
        if (c == 1) v = -v;
      }
      }
      x[3 * (size_t)i + c] = v;
    }
}

static long long g_maxAbs[LIFT_SCHEME_COUNT]; /* largest |coefficient| seen in the extreme tests */

static void roundTrip(t_Counts *tc, const mesh_Hier *h, const char *name, const lift_Scheme *sch, Pattern p,
                      unsigned long long *seed) {
  lift_Plan *plan = NULL;
  int rc = lift_planCreate(&plan, h->lev, h->levels, sch);
  CHECKF(tc, rc == LIFT_OK, "%s %s: planCreate %d", name, lift_schemeName(sch[0]), rc);
  if (rc != LIFT_OK) return;
  const uint32_t n = h->nVerts[h->levels];
  int32_t *x = malloc(3 * (size_t)n * sizeof *x), *y = malloc(3 * (size_t)n * sizeof *y);
  fill(x, h, p, seed);
  memcpy(y, x, 3 * (size_t)n * sizeof *x);
  rc = lift_analyze(plan, y);
  CHECKF(tc, rc == LIFT_OK, "%s %s L=%d pattern %d: analyze %d", name, lift_schemeName(sch[0]), h->levels, p, rc);
  if (p != PAT_RANDOM)
    for (size_t i = 0; i < 3 * (size_t)n; i++) {
      long long a = y[i] < 0 ? -(long long)y[i] : y[i];
      if (a > g_maxAbs[sch[0]]) g_maxAbs[sch[0]] = a;
    }
  int changed = memcmp(x, y, 3 * (size_t)n * sizeof *x) != 0;
  CHECK(tc, changed);
  lift_synthesize(plan, y, h->levels);
  size_t bad = 0;
  for (size_t i = 0; i < 3 * (size_t)n; i++) bad += x[i] != y[i];
  CHECKF(tc, bad == 0, "%s %s L=%d pattern %d: %zu coordinates differ", name, lift_schemeName(sch[0]), h->levels,
         p, bad);
  free(x);
  free(y);
  lift_planFree(plan);
}

static void roundTrips(t_Counts *tc, unsigned long long *seed) {
  Base b;
  mesh_Hier h;
  const lift_Scheme quads[3] = {LIFT_LINEAR, LIFT_CUBIC, LIFT_QUINTIC};
  /* quad topology: closed, open, n-gons (prism caps 3..12 -> valence 3..12 after one level), high valence */
  for (int s = 0; s < 3; s++) {
    lift_Scheme sch[MESH_MAX_LEVELS];
    for (int k = 0; k < MESH_MAX_LEVELS; k++) sch[k] = quads[s];
    for (int L = 1; L <= 6; L++) {
      cube(&b);
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, L)) { roundTrip(tc, &h, b.name, sch, PAT_RANDOM, seed); mesh_freeHier(&h); }
    }
    for (int L = 1; L <= 5; L++) {
      twoBlobs(&b);
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, L)) {
        roundTrip(tc, &h, b.name, sch, PAT_RANDOM, seed);
        roundTrip(tc, &h, b.name, sch, PAT_EXTREME_RANDOM, seed);
        mesh_freeHier(&h);
      }
    }
    for (int L = 1; L <= 4; L++) {
      openBox(&b);
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, L)) { roundTrip(tc, &h, b.name, sch, PAT_RANDOM, seed); mesh_freeHier(&h); }
      quadGrid(&b, 3, 2);
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, L)) { roundTrip(tc, &h, b.name, sch, PAT_RANDOM, seed); mesh_freeHier(&h); }
    }
    for (uint32_t n = 3; n <= 12; n++) {
      prism(&b, n);
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, 3)) {
        roundTrip(tc, &h, b.name, sch, PAT_RANDOM, seed);
        roundTrip(tc, &h, b.name, sch, PAT_ALTERNATE, seed);
        mesh_freeHier(&h);
      }
      bipyramid(&b, n); /* triangles as quad-topology base faces, apex valence n */
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, 3)) {
        roundTrip(tc, &h, b.name, sch, PAT_EXTREME_RANDOM, seed);
        roundTrip(tc, &h, b.name, sch, PAT_TYPE, seed);
        mesh_freeHier(&h);
      }
      disk(&b, n);
      if (build(tc, &h, &b, LIFT_TOPO_QUAD, 2)) { roundTrip(tc, &h, b.name, sch, PAT_RANDOM, seed); mesh_freeHier(&h); }
    }
    /* extremes at six levels */
    quadTorus(&b, 3, 4);
    if (build(tc, &h, &b, LIFT_TOPO_QUAD, 6)) {
      roundTrip(tc, &h, b.name, sch, PAT_ALTERNATE, seed);
      roundTrip(tc, &h, b.name, sch, PAT_TYPE, seed);
      mesh_freeHier(&h);
    }
    bipyramid(&b, 12);
    if (build(tc, &h, &b, LIFT_TOPO_QUAD, 5)) {
      roundTrip(tc, &h, b.name, sch, PAT_TYPE, seed);
      roundTrip(tc, &h, b.name, sch, PAT_ALTERNATE, seed);
      mesh_freeHier(&h);
    }
  }
  /* mixed schemes per level, including the other helpers' schemes of the same topology (plan dispatch) */
  {
    lift_Scheme sch[5] = {LIFT_QUINTIC, LIFT_LINEAR, LIFT_CUBIC, LIFT_CATMULL_CLARK, LIFT_INTERP_QUAD};
    twoBlobs(&b);
    if (build(tc, &h, &b, LIFT_TOPO_QUAD, 5)) {
      roundTrip(tc, &h, "mixed-quad", sch, PAT_RANDOM, seed);
      lift_Scheme sch2[5] = {LIFT_INTERP_QUAD, LIFT_CATMULL_CLARK, LIFT_CUBIC, LIFT_LINEAR, LIFT_QUINTIC};
      roundTrip(tc, &h, "mixed-quad", sch2, PAT_RANDOM, seed);
      mesh_freeHier(&h);
    }
    lift_Scheme tri[4] = {LIFT_LOOP, LIFT_INTERP_TRI, LIFT_LOOP, LIFT_INTERP_TRI};
    disk(&b, 6);
    if (build(tc, &h, &b, LIFT_TOPO_TRI, 4)) { roundTrip(tc, &h, "mixed-tri", tri, PAT_RANDOM, seed); mesh_freeHier(&h); }
    icosahedron(&b);
    if (build(tc, &h, &b, LIFT_TOPO_TRI, 4)) { roundTrip(tc, &h, "mixed-tri", tri, PAT_RANDOM, seed); mesh_freeHier(&h); }
  }
  /* Loop: closed, boundary, valences 3..12 */
  lift_Scheme loop[MESH_MAX_LEVELS];
  for (int k = 0; k < MESH_MAX_LEVELS; k++) loop[k] = LIFT_LOOP;
  for (int L = 1; L <= 6; L++) {
    tetra(&b);
    if (build(tc, &h, &b, LIFT_TOPO_TRI, L)) { roundTrip(tc, &h, b.name, loop, PAT_RANDOM, seed); mesh_freeHier(&h); }
  }
  for (int L = 1; L <= 5; L++) {
    icosahedron(&b);
    if (build(tc, &h, &b, LIFT_TOPO_TRI, L)) {
      roundTrip(tc, &h, b.name, loop, PAT_RANDOM, seed);
      roundTrip(tc, &h, b.name, loop, PAT_EXTREME_RANDOM, seed);
      mesh_freeHier(&h);
    }
  }
  for (uint32_t n = 3; n <= 12; n++) {
    bipyramid(&b, n);
    if (build(tc, &h, &b, LIFT_TOPO_TRI, 4)) {
      roundTrip(tc, &h, b.name, loop, PAT_RANDOM, seed);
      roundTrip(tc, &h, b.name, loop, PAT_TYPE, seed);
      roundTrip(tc, &h, b.name, loop, PAT_ALTERNATE, seed);
      mesh_freeHier(&h);
    }
    disk(&b, n);
    if (build(tc, &h, &b, LIFT_TOPO_TRI, 3)) {
      roundTrip(tc, &h, b.name, loop, PAT_RANDOM, seed);
      roundTrip(tc, &h, b.name, loop, PAT_EXTREME_RANDOM, seed);
      mesh_freeHier(&h);
    }
  }
  triTorus(&b, 3, 4);
  if (build(tc, &h, &b, LIFT_TOPO_TRI, 6)) {
    roundTrip(tc, &h, b.name, loop, PAT_TYPE, seed);
    roundTrip(tc, &h, b.name, loop, PAT_ALTERNATE, seed);
    mesh_freeHier(&h);
  }
  bipyramid(&b, 3); /* valence-3 vertices over 6 levels: the largest sigma ratios */
  if (build(tc, &h, &b, LIFT_TOPO_TRI, 6)) {
    roundTrip(tc, &h, b.name, loop, PAT_RANDOM, seed);
    roundTrip(tc, &h, b.name, loop, PAT_EXTREME_RANDOM, seed);
    mesh_freeHier(&h);
  }
}

/* ---- zero-detail refinement references ------------------------------------------------------------ */
/* One 1D tensor refinement step of a periodic m x n grid along axis `ax` (B-spline masks binomial/2^d):
 * linear: even copy, odd (1,1)/2; cubic: even (1,6,1)/8, odd (4,4)/8; quintic: even (6,20,6)/32, odd
 * (1,15,15,1)/32. */
static void refine1d(const double *in, int m, int n, int ax, lift_Scheme s, double *out) {
  int M = ax == 0 ? 2 * m : m, N = ax == 0 ? n : 2 * n;
  for (int i = 0; i < M; i++)
    for (int j = 0; j < N; j++) {
      int t = ax == 0 ? i : j, len = ax == 0 ? m : n, h = t / 2;
#define AT(q) (ax == 0 ? in[(((q) % len + len) % len) * n + j] : in[i * n + (((q) % len + len) % len)])
      double v;
      if (s == LIFT_LINEAR) v = (t & 1) ? 0.5 * (AT(h) + AT(h + 1)) : AT(h);
      else if (s == LIFT_CUBIC) v = (t & 1) ? 0.5 * (AT(h) + AT(h + 1)) : (AT(h - 1) + 6 * AT(h) + AT(h + 1)) / 8;
      else v = (t & 1) ? (AT(h - 1) + 15 * AT(h) + 15 * AT(h + 1) + AT(h + 2)) / 32
                       : (6 * AT(h - 1) + 20 * AT(h) + 6 * AT(h + 1)) / 32;
#undef AT
      out[i * N + j] = v;
    }
}

static void tensorTest(t_Counts *tc, lift_Scheme s, unsigned long long *seed) {
  const int m = 5, n = 6;
  Base b;
  quadTorus(&b, m, n);
  mesh_Hier h;
  if (!build(tc, &h, &b, LIFT_TOPO_QUAD, 1)) return;
  lift_Plan *plan = NULL;
  CHECK(tc, lift_planCreate(&plan, h.lev, 1, &s) == LIFT_OK);
  const lift_Level *lv = &h.lev[0];
  double *pos = calloc(3 * (size_t)lv->nFine, sizeof *pos);
  double grid[3][30], tmp[60], ref[3][120];
  for (int i = 0; i < m * n; i++)
    for (int c = 0; c < 3; c++) grid[c][i] = pos[3 * i + c] = (double)(t_rand(seed) % 2001) - 1000.0;
  lift_refineZero(plan, 0, pos);
  for (int c = 0; c < 3; c++) {
    refine1d(grid[c], m, n, 0, s, tmp);
    refine1d(tmp, 2 * m, n, 1, s, ref[c]);
  }
  /* fine grid position of every slot: v (2i, 2j), e midpoint, f centre (periodic) */
  double maxErr = 0;
  for (uint32_t sl = 0; sl < lv->nFine; sl++) {
    int fi, fj;
    if (sl < lv->nv) {
      fi = 2 * (int)(sl / n); fj = 2 * (int)(sl % n);
    } else {
      const uint32_t *vs;
      uint32_t cnt;
      if (sl < lv->nv + lv->ne) { vs = &lv->edgeVerts[2 * (sl - lv->nv)]; cnt = 2; }
      else {
        uint32_t f = sl - lv->nv - lv->ne;
        vs = &lv->faceVerts.idx[lv->faceVerts.start[f]];
        cnt = lv->faceVerts.start[f + 1] - lv->faceVerts.start[f];
      }
      /* periodic mean of corner coordinates on the 2m x 2n grid */
      int i0 = 2 * (int)(vs[0] / n), j0 = 2 * (int)(vs[0] % n), si = 0, sj = 0;
      for (uint32_t q = 0; q < cnt; q++) {
        int di = 2 * (int)(vs[q] / n) - i0, dj = 2 * (int)(vs[q] % n) - j0;
        if (di > m) di -= 2 * m;
        if (di < -m) di += 2 * m;
        if (dj > n) dj -= 2 * n;
        if (dj < -n) dj += 2 * n;
        si += di; sj += dj;
      }
      fi = ((i0 + si / (int)cnt) % (2 * m) + 2 * m) % (2 * m);
      fj = ((j0 + sj / (int)cnt) % (2 * n) + 2 * n) % (2 * n);
    }
    for (int c = 0; c < 3; c++) {
      double d = fabs(pos[3 * sl + c] - ref[c][fi * 2 * n + fj]);
      if (d > maxErr) maxErr = d;
    }
  }
  CHECKF(tc, maxErr < 1e-9, "%s zero-detail synthesis vs tensor rule: max error %g", lift_schemeName(s), maxErr);
  free(pos);
  lift_planFree(plan);
  mesh_freeHier(&h);
}

/* Loop subdivision written independently (alpha form, libm cos): v' = alpha v + (1-alpha)/n sum nbrs,
 * boundary v' = 3/4 v + 1/8 (two boundary nbrs), e' = 3/8, 1/8 or the midpoint on a boundary edge. */
static void loopRef(const lift_Level *lv, const double *in, double *out) {
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t a = lv->vertVerts.start[v], b = lv->vertVerts.start[v + 1], n = b - a;
    for (int c = 0; c < 3; c++) {
      double s = 0, r;
      if (lv->vertBoundary[v]) {
        r = 0.75 * in[3 * v + c] + 0.125 * (in[3 * lv->vertVerts.idx[a] + c] + in[3 * lv->vertVerts.idx[b - 1] + c]);
      } else {
        double t = 0.375 + 0.25 * cos(2 * T_PI / n), al = 0.375 + t * t;
        for (uint32_t j = a; j < b; j++) s += in[3 * lv->vertVerts.idx[j] + c];
        r = al * in[3 * v + c] + (1 - al) / n * s;
      }
      out[3 * v + c] = r;
    }
  }
  for (uint32_t e = 0; e < lv->ne; e++) {
    const uint32_t *p = &lv->edgeVerts[2 * e], *w = &lv->edgeWings[2 * e];
    for (int c = 0; c < 3; c++)
      out[3 * (lv->nv + e) + c] = (w[0] == LIFT_NONE || w[1] == LIFT_NONE)
                                      ? 0.5 * (in[3 * p[0] + c] + in[3 * p[1] + c])
                                      : 0.375 * (in[3 * p[0] + c] + in[3 * p[1] + c]) + 0.125 * (in[3 * w[0] + c] + in[3 * w[1] + c]);
  }
}

static void loopZeroTest(t_Counts *tc, const Base *b, int L, unsigned long long *seed) {
  mesh_Hier h;
  if (!build(tc, &h, b, LIFT_TOPO_TRI, L)) return;
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) sch[k] = LIFT_LOOP;
  lift_Plan *plan = NULL;
  CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
  uint32_t n = h.nVerts[L];
  double *p = calloc(3 * (size_t)n, sizeof *p), *q = calloc(3 * (size_t)n, sizeof *q), *t = calloc(3 * (size_t)n, sizeof *t);
  for (uint32_t i = 0; i < 3 * b->nv; i++) p[i] = q[i] = (double)(t_rand(seed) % 2001) - 1000.0;
  double maxErr = 0;
  for (int k = 0; k < L; k++) {
    lift_refineZero(plan, k, p);
    loopRef(&h.lev[k], q, t);
    memcpy(q, t, 3 * (size_t)h.lev[k].nFine * sizeof *q);
    for (uint32_t i = 0; i < 3 * h.lev[k].nFine; i++) maxErr = fmax(maxErr, fabs(p[i] - q[i]));
  }
  CHECKF(tc, maxErr < 1e-9, "%s: Loop zero-detail vs reference subdivision: max error %g", b->name, maxErr);
  free(p); free(q); free(t);
  lift_planFree(plan);
  mesh_freeHier(&h);
}

/* ---- Loop update weights and scales ---------------------------------------------------------------- */
static void omegaTest(t_Counts *tc) {
  Base b;
  mesh_Hier h;
  triTorus(&b, 6, 6);
  if (build(tc, &h, &b, LIFT_TOPO_TRI, 1)) {
    const lift_Level *lv = &h.lev[0];
    double worst = 0;
    for (uint32_t e = 0; e < lv->ne; e++) {
      uint32_t U[4];
      double w[4];
      int m = lift_loopUpdateWeights(lv, e, U, w);
      CHECK(tc, m == 4);
      if (m != 4) break;
      const double ref[4] = {-10164.0 / 35675, -10164.0 / 35675, 2554.0 / 35675, 2554.0 / 35675};
      for (int i = 0; i < 4; i++) worst = fmax(worst, fabs(w[i] - ref[i]));
    }
    CHECKF(tc, worst < 1e-12, "regular Loop update weights off by %g", worst);
    printf("loop: regular update weights match (-10164,-10164,2554,2554)/35675 within %.1e\n", worst);
    mesh_freeHier(&h);
  }
  /* boundary edges of an open strip: endpoints -3162/6019, next boundary vertices 1138/6019 */
  disk(&b, 8);
  if (build(tc, &h, &b, LIFT_TOPO_TRI, 1)) {
    const lift_Level *lv = &h.lev[0];
    int found = 0;
    double worst = 0;
    for (uint32_t e = 0; e < lv->ne; e++) {
      if (lv->edgeWings[2 * e] != LIFT_NONE && lv->edgeWings[2 * e + 1] != LIFT_NONE) continue;
      uint32_t U[4];
      double w[4];
      int m = lift_loopUpdateWeights(lv, e, U, w);
      CHECK(tc, m == 4);
      if (m != 4) break;
      found++;
      const double ref[4] = {-3162.0 / 6019, -3162.0 / 6019, 1138.0 / 6019, 1138.0 / 6019};
      for (int i = 0; i < 4; i++) worst = fmax(worst, fabs(w[i] - ref[i]));
    }
    CHECK(tc, found == 8);
    CHECKF(tc, worst < 1e-12, "boundary Loop update weights off by %g", worst);
    mesh_freeHier(&h);
  }
}

/* ---- deferred plans ------------------------------------------------------------------------------ */
typedef struct {
  lift_Plan *plan;
  int k, rc;
} FinishJob;
static void *finishThread(void *arg) {
  FinishJob *j = arg;
  j->rc = lift_planFinish(j->plan, j->k);
  return NULL;
}

/* lift_planCreateDeferred + lift_planFinish, each step finished by two threads at once (they share its chunks),
 * gives lift_planCreate's transform exactly; unfinished steps refuse to transform. */
static void deferredTest(t_Counts *tc, const Base *b, int L, const lift_Scheme *sch, unsigned long long *seed) {
  mesh_Hier h;
  if (!build(tc, &h, b, LIFT_TOPO_TRI, L)) return;
  lift_Plan *eager = NULL, *lazy = NULL;
  CHECK(tc, lift_planCreate(&eager, h.lev, L, sch) == LIFT_OK);
  CHECK(tc, lift_planCreateDeferred(&lazy, h.lev, L, sch, NULL) == LIFT_OK);
  const uint32_t n = h.nVerts[L];
  int32_t *x = malloc(3 * (size_t)n * sizeof *x), *y = malloc(3 * (size_t)n * sizeof *y);
  if (!eager || !lazy || !x || !y) goto done;
  for (int k = 0; k < L; k++) {
    CHECK(tc, lift_planStatus(eager, k) == LIFT_OK);
    CHECK(tc, lift_planStatus(lazy, k) == (sch[k] == LIFT_LOOP ? LIFT_BUSY : LIFT_OK));
  }
  fill(x, &h, PAT_RANDOM, seed);
  memcpy(y, x, 3 * (size_t)n * sizeof *x);
  if (sch[L - 1] == LIFT_LOOP) CHECK(tc, lift_analyzeStep(lazy, L - 1, y) == LIFT_ERR_PARAM);
  CHECK(tc, memcmp(x, y, 3 * (size_t)n * sizeof *x) == 0);
  int shared = 1;
  for (int k = 0; k < L; k++) {
    FinishJob j = {lazy, k, 99};
    pthread_t t;
    int started = pthread_create(&t, NULL, finishThread, &j) == 0;
    int rc = lift_planFinish(lazy, k);
    if (started) pthread_join(t, NULL);
    /* one caller completes the step (LIFT_OK); the other is done with its share (LIFT_BUSY) or came late (OK) */
    shared &= (rc == LIFT_OK || rc == LIFT_BUSY) && (!started || j.rc == LIFT_OK || j.rc == LIFT_BUSY) &&
              (rc == LIFT_OK || j.rc == LIFT_OK);
    CHECK(tc, lift_planStatus(lazy, k) == LIFT_OK && lift_planFinish(lazy, k) == LIFT_OK);
  }
  CHECKF(tc, shared, "%s: a finishing thread got an unexpected result", b->name);
  CHECK(tc, lift_analyze(eager, x) == LIFT_OK && lift_analyze(lazy, y) == LIFT_OK);
  CHECKF(tc, memcmp(x, y, 3 * (size_t)n * sizeof *x) == 0, "%s L=%d: deferred plan's coefficients differ", b->name, L);
  lift_synthesize(eager, x, L);
  lift_synthesize(lazy, y, L);
  CHECK(tc, memcmp(x, y, 3 * (size_t)n * sizeof *x) == 0);
done:
  free(x);
  free(y);
  lift_planFree(eager);
  lift_planFree(lazy);
  mesh_freeHier(&h);
}

static void scaleTest(t_Counts *tc) {
  Base b;
  mesh_Hier h;
  twoBlobs(&b);
  const int L = 3;
  /* per level the coarse values shrink by b^2 of the last s-lift: linear 1, cubic 1/4, quintic 1/16 */
  const lift_Scheme bs[3] = {LIFT_LINEAR, LIFT_CUBIC, LIFT_QUINTIC};
  const double per[3] = {1.0, 0.25, 0.0625};
  for (int q = 0; q < 3 && build(tc, &h, &b, LIFT_TOPO_QUAD, L); q++) {
    lift_Scheme sch[3] = {bs[q], bs[q], bs[q]};
    lift_Plan *plan = NULL;
    CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
    for (int k = 0; k <= L; k++) {
      double *s = malloc(h.nVerts[k] * sizeof *s);
      lift_levelScale(plan, k, s);
      int ok = 1;
      for (uint32_t i = 0; i < h.nVerts[k]; i++) ok &= s[i] == pow(per[q], L - k);
      CHECKF(tc, ok, "%s scale of level %d", lift_schemeName(bs[q]), k);
      free(s);
    }
    /* preview: a constant surface analyses to about constant * scale at level 0 and previews back to it
     * within the rounding of the stored values (a few units of 1/scale) */
    uint32_t n = h.nVerts[L];
    int32_t *x = malloc(3 * (size_t)n * sizeof *x);
    for (size_t i = 0; i < 3 * (size_t)n; i++) x[i] = 1 << 20;
    CHECK(tc, lift_analyze(plan, x) == LIFT_OK);
    double *out = malloc(3 * (size_t)h.nVerts[0] * sizeof *out);
    lift_preview(plan, 0, x, out);
    double dev = 0;
    for (uint32_t i = 0; i < 3 * h.nVerts[0]; i++) dev = fmax(dev, fabs(out[i] - (1 << 20)));
    CHECKF(tc, dev <= 3 / pow(per[q], L), "%s preview of a constant deviates by %g", lift_schemeName(bs[q]), dev);
    free(x); free(out);
    lift_planFree(plan);
    mesh_freeHier(&h);
  }
  icosahedron(&b);
  if (build(tc, &h, &b, LIFT_TOPO_TRI, L)) {
    lift_Scheme sch[3] = {LIFT_LOOP, LIFT_LOOP, LIFT_LOOP};
    lift_Plan *plan = NULL;
    CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
    double s[12];
    lift_levelScale(plan, 0, s);
    double t = 0.375 + 0.25 * cos(2 * T_PI / 5), beta5 = 1.6 * t * t;
    CHECKF(tc, fabs(s[0] - pow(beta5, L)) < 1e-15, "Loop scale %g vs beta(5)^3 %g", s[0], pow(beta5, L));
    uint32_t n = h.nVerts[L];
    int32_t *x = malloc(3 * (size_t)n * sizeof *x);
    for (size_t i = 0; i < 3 * (size_t)n; i++) x[i] = 1 << 20;
    CHECK(tc, lift_analyze(plan, x) == LIFT_OK);
    double out[36];
    lift_preview(plan, 0, x, out);
    double dev = 0;
    for (int i = 0; i < 36; i++) dev = fmax(dev, fabs(out[i] - (1 << 20)));
    CHECKF(tc, dev < 0.01 * (1 << 20), "Loop preview of a constant deviates by %g", dev);
    free(x);
    lift_planFree(plan);
    mesh_freeHier(&h);
  }
}

static void errorTest(t_Counts *tc) {
  Base b;
  mesh_Hier h;
  cube(&b);
  if (!build(tc, &h, &b, LIFT_TOPO_QUAD, 2)) return;
  lift_Plan *plan = NULL;
  lift_Scheme loop[2] = {LIFT_LOOP, LIFT_LOOP}, bad[2] = {(lift_Scheme)0, LIFT_CUBIC}, cub[2] = {LIFT_CUBIC, LIFT_CUBIC};
  CHECK(tc, lift_planCreate(&plan, h.lev, 2, loop) == LIFT_ERR_TOPOLOGY && plan == NULL);
  CHECK(tc, lift_planCreate(&plan, h.lev, 2, bad) == LIFT_ERR_PARAM && plan == NULL);
  CHECK(tc, lift_planCreate(&plan, h.lev, 2, cub) == LIFT_OK && plan != NULL);
  uint32_t n = h.nVerts[2];
  int32_t *x = calloc(3 * (size_t)n, sizeof *x);
  x[7] = LIFT_MAX_COORD + 1;
  CHECK(tc, lift_checkRange(x, n) == LIFT_ERR_RANGE);
  CHECK(tc, lift_analyze(plan, x) == LIFT_ERR_RANGE);
  x[7] = -LIFT_MAX_COORD;
  CHECK(tc, lift_checkRange(x, n) == LIFT_OK);
  /* values far beyond the supported range must be reported, not wrap silently */
  for (uint32_t i = 0; i < 3 * n; i++) x[i] = (i / 3 < h.lev[1].nv) ? INT32_MAX : INT32_MIN;
  CHECK(tc, lift_analyzeStep(plan, 1, x) == LIFT_ERR_RANGE);
  free(x);
  lift_planFree(plan);
  lift_planFree(NULL);
  CHECK(tc, strcmp(lift_schemeName(LIFT_CUBIC), "cubic") == 0 && lift_schemeName((lift_Scheme)99) == NULL);
  CHECK(tc, lift_schemeTopology(LIFT_LOOP) == LIFT_TOPO_TRI && lift_schemeTopology((lift_Scheme)0) == 0);
  mesh_freeHier(&h);
}


/* Worst case for int32 storage: estimate the analysis operator's largest row sum (the gain from
 * +-2^24 inputs to one coefficient) by impulse responses, then feed that row's sign pattern at full
 * range. The transform must either reproduce it exactly or report LIFT_ERR_RANGE -- never wrap. */
static void adversarialTest(t_Counts *tc, const Base *b, lift_Topology topo, int L, lift_Scheme s) {
  mesh_Hier h;
  if (!build(tc, &h, b, topo, L)) return;
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) sch[k] = s;
  lift_Plan *plan = NULL;
  CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
  const uint32_t n = h.nVerts[L];
  const double A = 1 << 22;
  int32_t *x = malloc(3 * (size_t)n * sizeof *x), *y = malloc(3 * (size_t)n * sizeof *y);
  double *acc = calloc(n, sizeof *acc);
  signed char *sign = calloc(n, 1);
  for (uint32_t j = 0; j < n; j++) {
    memset(x, 0, 3 * (size_t)n * sizeof *x);
    x[3 * (size_t)j] = (int32_t)A;
    lift_analyze(plan, x);
    for (uint32_t i = 0; i < n; i++) acc[i] += fabs((double)x[3 * (size_t)i]) / A;
  }
  uint32_t best = 0;
  for (uint32_t i = 1; i < n; i++) best = acc[i] > acc[best] ? i : best;
  for (uint32_t j = 0; j < n; j++) { /* row `best`: signs of its entries */
    memset(x, 0, 3 * (size_t)n * sizeof *x);
    x[3 * (size_t)j] = (int32_t)A;
    lift_analyze(plan, x);
    sign[j] = x[3 * (size_t)best] < 0 ? -1 : 1;
  }
  for (uint32_t j = 0; j < n; j++)
    for (int c = 0; c < 3; c++) x[3 * (size_t)j + c] = sign[j] * LIFT_MAX_COORD;
  memcpy(y, x, 3 * (size_t)n * sizeof *x);
  const double predicted = acc[best] * LIFT_MAX_COORD;
  int rc = lift_analyze(plan, y);
  if (rc == LIFT_OK) {
    const double got = fabs((double)y[3 * (size_t)best]);
    CHECKF(tc, fabs(got - predicted) <= 1e-3 * predicted + 64, "%s: coefficient %g, predicted %g",
           lift_schemeName(s), got, predicted);
    lift_synthesize(plan, y, L);
    CHECK(tc, memcmp(x, y, 3 * (size_t)n * sizeof *x) == 0);
  } else {
    CHECKF(tc, rc == LIFT_ERR_RANGE && predicted > 0.99 * INT32_MAX, "%s: rc %d with predicted peak %g",
           lift_schemeName(s), rc, predicted);
  }
  printf("t_lift: %-8s %s L=%d worst-case gain %.2f: peak %.3g from +-2^24 -> %s\n", lift_schemeName(s), b->name, L,
         acc[best], predicted, rc == LIFT_OK ? "exact" : "LIFT_ERR_RANGE (detected)");
  free(x); free(y); free(acc); free(sign);
  lift_planFree(plan);
  mesh_freeHier(&h);
}

/* Decoder direction: synthesis of arbitrary coefficients then analysis gives them back (moderate range),
 * and synthesis of hostile full-range int32 data finishes without undefined behaviour (run under UBSan). */
static void inverseTest(t_Counts *tc, const Base *b, lift_Topology topo, int L, lift_Scheme s, unsigned long long *seed) {
  mesh_Hier h;
  if (!build(tc, &h, b, topo, L)) return;
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) sch[k] = s;
  lift_Plan *plan = NULL;
  CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
  const uint32_t n = h.nVerts[L];
  int32_t *c = malloc(3 * (size_t)n * sizeof *c), *x = malloc(3 * (size_t)n * sizeof *x);
  for (size_t i = 0; i < 3 * (size_t)n; i++) c[i] = (int32_t)(t_rand(seed) % 2001) - 1000;
  memcpy(x, c, 3 * (size_t)n * sizeof *c);
  lift_synthesize(plan, x, L);
  int rc = lift_analyze(plan, x);
  CHECKF(tc, rc == LIFT_OK && memcmp(x, c, 3 * (size_t)n * sizeof *c) == 0, "%s %s: synthesis->analysis %d",
         b->name, lift_schemeName(s), rc);
  for (size_t i = 0; i < 3 * (size_t)n; i++) x[i] = (int32_t)(uint32_t)t_rand(seed);
  lift_synthesize(plan, x, L);
  long long sum = 0;
  for (size_t i = 0; i < 3 * (size_t)n; i++) sum += x[i] & 1;
  CHECK(tc, sum >= 0);
  free(c); free(x);
  lift_planFree(plan);
  mesh_freeHier(&h);
}

/* lift_predictRange: what synthesis adds to each detail of a predict-only step (edge points from the coarse
 * values, quad face points from the final edge points), with the offset in [-2^15, 2^15); synthesis from those
 * predictions (lift_synthesizeStepPredicted) equals synthesis, interp-dual included; other schemes and ranges
 * across groups are refused. */
static void predictTest(t_Counts *tc, const Base *b, lift_Topology topo, lift_Scheme s, unsigned long long *seed) {
  mesh_Hier h;
  if (!build(tc, &h, b, topo, 2)) return;
  lift_Scheme sch[2] = {s, s};
  lift_Plan *plan = NULL;
  CHECK(tc, lift_planCreate(&plan, h.lev, 2, sch) == LIFT_OK);
  const lift_Level *lv = &h.lev[1];
  const uint32_t n = lv->nFine, e0 = lv->nv, e1 = lv->nv + lv->ne;
  int32_t *x = malloc(3 * (size_t)n * sizeof *x), *y = malloc(3 * (size_t)n * sizeof *y);
  int64_t *pred = malloc(3 * (size_t)n * sizeof *pred);
  int32_t *frac = malloc(3 * (size_t)n * sizeof *frac);
  for (size_t i = 0; i < 3 * (size_t)n; i++) x[i] = (int32_t)(t_rand(seed) % 200001) - 100000;
  memcpy(y, x, 3 * (size_t)n * sizeof *x);
  lift_synthesizeStep(plan, 1, y); /* the details in x, synthesized in y */
  int32_t *x0 = malloc(3 * (size_t)n * sizeof *x0);
  memcpy(x0, x, 3 * (size_t)n * sizeof *x0);
  size_t bad = 0, range = 0, halves[2] = {0, 0};
  if (topo == LIFT_TOPO_DUAL) { /* one group; the mean chain follows the prediction, so only the offsets */
    CHECK(tc, lift_predictRange(plan, 1, x, e0 - 1, n, pred, frac) == LIFT_ERR_PARAM);
    CHECK(tc, lift_predictRange(plan, 1, x, e0, n, pred, frac) == LIFT_OK);
    for (size_t i = 0; i < 3 * (size_t)(n - e0); i++) {
      range += frac[i] < -32768 || frac[i] >= 32768;
      halves[frac[i] < 0]++;
    }
  } else {
    CHECK(tc, lift_predictRange(plan, 1, x, e0, e1, pred, frac) == LIFT_OK);
  }
  for (size_t i = 0; topo != LIFT_TOPO_DUAL && i < 3 * (size_t)lv->ne; i++) {
    bad += (int64_t)x[3 * (size_t)e0 + i] + pred[i] != y[3 * (size_t)e0 + i];
    range += frac[i] < -32768 || frac[i] >= 32768;
    halves[frac[i] < 0]++;
  }
  if (topo == LIFT_TOPO_QUAD) {
    CHECK(tc, lift_predictRange(plan, 1, x, e0, n, pred, frac) == LIFT_ERR_PARAM); /* two groups */
    memcpy(x + 3 * (size_t)e0, y + 3 * (size_t)e0, 3 * (size_t)lv->ne * sizeof *x); /* final edge points */
    CHECK(tc, lift_predictRange(plan, 1, x, e1, n, pred, frac) == LIFT_OK);
    for (size_t i = 0; i < 3 * (size_t)(n - e1); i++) {
      bad += (int64_t)x[3 * (size_t)e1 + i] + pred[i] != y[3 * (size_t)e1 + i];
      range += frac[i] < -32768 || frac[i] >= 32768;
      halves[frac[i] < 0]++;
    }
  }
  CHECKF(tc, bad == 0 && range == 0, "%s %s: %zu predictions differ from synthesis, %zu offsets out of range", b->name,
         lift_schemeName(s), bad, range);
  CHECK(tc, halves[0] > 0 && halves[1] > 0); /* random data: offsets of both signs */
  /* synthesis from those predictions (all groups, slot order) equals synthesis: x's detail slots get the
   * details back, the predictions are taken from the final values as the codec does */
  {
    int64_t *all = malloc(3 * (size_t)(n - e0) * sizeof *all);
    int32_t *z = malloc(3 * (size_t)n * sizeof *z);
    memcpy(z, y, 3 * (size_t)n * sizeof *z); /* final values of every group's sources */
    const uint32_t g1 = topo == LIFT_TOPO_QUAD ? e1 : n;
    CHECK(tc, lift_predictRange(plan, 1, topo == LIFT_TOPO_DUAL ? x0 : z, e0, g1, all, frac) == LIFT_OK);
    if (g1 < n) CHECK(tc, lift_predictRange(plan, 1, z, g1, n, all + 3 * (size_t)(g1 - e0), frac) == LIFT_OK);
    memcpy(z, x0, 3 * (size_t)n * sizeof *z);
    CHECK(tc, lift_synthesizeStepPredicted(plan, 1, z, all) == LIFT_OK);
    CHECKF(tc, !memcmp(z, y, 3 * (size_t)n * sizeof *z), "%s %s: synthesis from the predictions differs", b->name,
           lift_schemeName(s));
    free(all), free(z);
  }
  lift_planFree(plan);
  sch[0] = sch[1] = topo == LIFT_TOPO_QUAD ? LIFT_CUBIC : topo == LIFT_TOPO_TRI ? LIFT_LOOP : LIFT_DOO_SABIN;
  CHECK(tc, lift_planCreate(&plan, h.lev, 2, sch) == LIFT_OK);
  CHECK(tc, lift_predictRange(plan, 1, x, e0, e1, pred, frac) == LIFT_ERR_PARAM);
  CHECK(tc, lift_synthesizeStepPredicted(plan, 1, x, pred) == LIFT_ERR_PARAM);
  lift_planFree(plan);
  free(x), free(x0), free(y), free(pred), free(frac);
  mesh_freeHier(&h);
}

static void cosTest(t_Counts *tc) {
  double worst = 0;
  for (uint32_t n = 1; n <= 200; n++)
    for (uint32_t j = 0; j < n + 3; j++) worst = fmax(worst, fabs(lift_cos2pi(j, n) - cos(2 * T_PI * (double)j / n)));
  CHECKF(tc, worst < 2e-15, /* the libm reference itself carries the rounding of 2*pi*j/n */ "lift_cos2pi off by %g", worst);
}

/* lift_Pool: a block comes back to the same size class after a trim, keeps its true size when a smaller request
 * took it, is not handed to a request more than twice smaller or any larger one, small blocks are not cached, a
 * trim with no stream since the last one keeps everything, and a block not taken in a stream is dropped. */
static void poolTest(t_Counts *tc) {
  lift_Pool pool;
  memset(&pool, 0, sizeof pool);
  unsigned char *a = lift_poolAlloc(&pool, 100000, 1);
  CHECK(tc, a != NULL);
  if (!a) return;
  a[99999] = 7;
  lift_poolRelease(&pool, a, 100000, 1);
  lift_poolTrim(&pool);
  lift_poolTrim(&pool); /* nothing since the last trim: nothing dropped */
  unsigned char *b = lift_poolAlloc(&pool, 60000, 1); /* within twice: the cached block */
  CHECK(tc, b == a);
  unsigned char *c = lift_poolAlloc(&pool, 60000, 1); /* the one block is out: a new one */
  CHECK(tc, c != NULL && c != a);
  lift_poolRelease(&pool, b, 60000, 1);
  lift_poolRelease(&pool, c, 60000, 1);
  lift_poolTrim(&pool);
  unsigned char *d = lift_poolAlloc(&pool, 100000, 1); /* a's true size was kept: it holds 100 000 again */
  CHECK(tc, d == a);
  unsigned char *e = lift_poolAlloc(&pool, 40000, 1); /* c (60 001 bytes) is within twice of 40 000 */
  CHECK(tc, e == c);
  unsigned char *f = lift_poolAlloc(&pool, 20000, 1); /* nothing cached is left */
  CHECK(tc, f != NULL && f != a && f != c);
  lift_poolRelease(&pool, f, 20000, 1);
  unsigned char *g = lift_poolAlloc(&pool, 9000, 1); /* f holds 20 001: more than twice of 9 001 */
  CHECK(tc, g != NULL && g != f);
  lift_poolRelease(&pool, g, 9000, 1);
  unsigned char *h = lift_poolAlloc(&pool, 30000, 1); /* larger than f and g: not them */
  CHECK(tc, h != NULL && h != f && h != g);
  lift_poolRelease(&pool, h, 30000, 1);
  lift_poolRelease(&pool, d, 100000, 1);
  lift_poolRelease(&pool, e, 40000, 1);
  unsigned char *z = lift_poolAllocZero(&pool, 1000, 1); /* below LIFT_POOL_MIN: plain malloc, zeroed */
  int zero = z != NULL;
  for (int i = 0; z && i < 1000; i++) zero &= z[i] == 0;
  CHECK(tc, zero);
  lift_poolRelease(&pool, z, 1000, 1);
  CHECK(tc, pool.count == 5); /* a, c, f, g, h: z was freed, not cached */
  lift_poolTrim(&pool); /* all five came back in this stream: kept */
  CHECK(tc, pool.count == 5);
  void *again = lift_poolAlloc(&pool, 100000, 1);
  CHECK(tc, again == a);
  lift_poolRelease(&pool, again, 100000, 1);
  lift_poolTrim(&pool); /* a stream that took only a: the other four are dropped */
  CHECK(tc, pool.count == 1 && pool.blk[0].p == a);
  lift_poolFree(&pool);
  CHECK(tc, pool.count == 0 && pool.blk == NULL);
  lift_poolFree(NULL);
}

int main(void) {
  t_Counts tc = {0, 0};
  unsigned long long seed = 12345;
  poolTest(&tc);
  cosTest(&tc);
  errorTest(&tc);
  omegaTest(&tc);
  scaleTest(&tc);
  tensorTest(&tc, LIFT_CUBIC, &seed);
  tensorTest(&tc, LIFT_LINEAR, &seed);
  tensorTest(&tc, LIFT_QUINTIC, &seed);
  {
    Base b;
    icosahedron(&b);
    loopZeroTest(&tc, &b, 3, &seed);
    disk(&b, 7);
    loopZeroTest(&tc, &b, 3, &seed);
    bipyramid(&b, 11);
    loopZeroTest(&tc, &b, 2, &seed);
  }
  roundTrips(&tc, &seed);
  {
    Base b;
    const lift_Scheme loop[4] = {LIFT_LOOP, LIFT_LOOP, LIFT_LOOP, LIFT_LOOP};
    const lift_Scheme mixed[4] = {LIFT_LOOP, LIFT_INTERP_TRI, LIFT_LOOP, LIFT_INTERP_TRI};
    bipyramid(&b, 11); /* 8 448 edges at the last step: 33 chunks to share */
    deferredTest(&tc, &b, 4, loop, &seed);
    deferredTest(&tc, &b, 4, mixed, &seed);
    disk(&b, 7); /* boundary rules */
    deferredTest(&tc, &b, 4, loop, &seed);
    tetra(&b); /* one edge chunk per step at the coarse levels */
    deferredTest(&tc, &b, 1, loop, &seed);
  }
  {
    Base b;
    cube(&b);
    adversarialTest(&tc, &b, LIFT_TOPO_QUAD, 4, LIFT_LINEAR);
    adversarialTest(&tc, &b, LIFT_TOPO_QUAD, 4, LIFT_CUBIC);
    adversarialTest(&tc, &b, LIFT_TOPO_QUAD, 4, LIFT_QUINTIC);
    pillow(&b); /* five quintic levels: the gain passes 128, so full-range input must be rejected */
    adversarialTest(&tc, &b, LIFT_TOPO_QUAD, 5, LIFT_QUINTIC);
    adversarialTest(&tc, &b, LIFT_TOPO_QUAD, 5, LIFT_CUBIC);
    bipyramid(&b, 3);
    adversarialTest(&tc, &b, LIFT_TOPO_TRI, 4, LIFT_LOOP);
    bipyramid(&b, 9); /* apexes of valence 9 and the levels' edges around them take the regular Loop weights */
    adversarialTest(&tc, &b, LIFT_TOPO_TRI, 4, LIFT_LOOP);
    icosahedron(&b); /* valence 5 everywhere: every edge regular, no solve */
    adversarialTest(&tc, &b, LIFT_TOPO_TRI, 5, LIFT_LOOP);
    disk(&b, 5);
    inverseTest(&tc, &b, LIFT_TOPO_TRI, 4, LIFT_LOOP, &seed);
    inverseTest(&tc, &b, LIFT_TOPO_QUAD, 3, LIFT_QUINTIC, &seed);
    twoBlobs(&b);
    inverseTest(&tc, &b, LIFT_TOPO_QUAD, 4, LIFT_LINEAR, &seed);
    inverseTest(&tc, &b, LIFT_TOPO_QUAD, 4, LIFT_CUBIC, &seed);
    predictTest(&tc, &b, LIFT_TOPO_QUAD, LIFT_INTERP_QUAD, &seed);
    openBox(&b); /* boundary rules and an open mesh */
    predictTest(&tc, &b, LIFT_TOPO_QUAD, LIFT_INTERP_QUAD, &seed);
    icosahedron(&b);
    predictTest(&tc, &b, LIFT_TOPO_TRI, LIFT_INTERP_TRI, &seed);
    disk(&b, 7);
    predictTest(&tc, &b, LIFT_TOPO_TRI, LIFT_INTERP_TRI, &seed);
    /* the limits of plans that evaluate their stencils where used: valence 19 (the largest such), 24 (the plan
     * stores them); faces of degree 20 (the largest such; more fails) */
    bipyramid(&b, 19);
    predictTest(&tc, &b, LIFT_TOPO_TRI, LIFT_INTERP_TRI, &seed);
    bipyramid(&b, 24);
    predictTest(&tc, &b, LIFT_TOPO_TRI, LIFT_INTERP_TRI, &seed);
    prism(&b, 20);
    predictTest(&tc, &b, LIFT_TOPO_QUAD, LIFT_INTERP_QUAD, &seed);
    cube(&b);
    predictTest(&tc, &b, LIFT_TOPO_DUAL, LIFT_INTERP_DUAL, &seed);
  }
  for (int s = 1; s < LIFT_SCHEME_COUNT; s++)
    if (g_maxAbs[s])
      printf("lift: %-8s largest |coefficient| from +-2^24 inputs: %lld (%.2f x input limit; int32 limit %d)\n",
             lift_schemeName((lift_Scheme)s), g_maxAbs[s], (double)g_maxAbs[s] / LIFT_MAX_COORD, INT32_MAX);
  return t_report("t_lift", &tc);
}
