/* t_loopcache.c -- the fast paths of lift_loop.c against their plain forms, bit for bit (checkasm style):
 * update weights from the Gram cache vs. the direct solve (lift_loopUpdateWeights) on irregular,
 * open and randomly flipped triangle meshes over several levels; which edges take the regular weights instead
 * (SCHEMES.md 4.3, written out again); the memoized solve vs. lp_solve;
 * lp_quant (and its last-row reuse) vs. the bisection search; lp_roundShift vs. lift_roundShift; the
 * one-sweep lp_pass vs. a per-coordinate pass.
 * The file is included so that its static functions can be called; lift_loop.o is then not linked. */
#include <math.h>
#include <string.h>
#include "lift_loop.c"
#include "mesh_hier.h"
#include "test.h"
#include "t_polygen.h"

/* ---- meshes ---------------------------------------------------------------------------------------- */
/* a x b torus, each quad split along a diagonal chosen by parity (valences 4..8) */
static void triTorus(g_Mesh *m, int a, int b) {
  memset(m, 0, sizeof *m);
  m->name = "tri torus";
  for (int i = 0; i < a; i++)
    for (int j = 0; j < b; j++) g_vert(m, i, j, 0);
  for (int i = 0; i < a; i++)
    for (int j = 0; j < b; j++) {
      const uint32_t p = (uint32_t)(i * b + j), q = (uint32_t)(((i + 1) % a) * b + j);
      const uint32_t r = (uint32_t)(((i + 1) % a) * b + (j + 1) % b), s = (uint32_t)(i * b + (j + 1) % b);
      uint32_t t0[3] = {p, q, r}, t1[3] = {p, r, s}, u0[3] = {p, q, s}, u1[3] = {q, r, s};
      if ((i + j) % 3) { g_face(m, 3, t0); g_face(m, 3, t1); }
      else { g_face(m, 3, u0); g_face(m, 3, u1); }
    }
}

static int hasEdge(const g_Mesh *m, uint32_t x, uint32_t y) {
  for (uint32_t f = 0; f < m->nf; f++)
    for (int c = 0; c < 3; c++)
      if (m->idx[3 * f + c] == x && m->idx[3 * f + (c + 1) % 3] == y) return 1;
  return 0;
}
static int valence(const g_Mesh *m, uint32_t x) {
  int n = 0;
  for (uint32_t i = 0; i < 3 * m->nf; i++) n += m->idx[i] == x;
  return n;
}
/* Random edge flips keeping a closed manifold with valences >= 3: irregular neighbourhoods everywhere. */
static void flipRandom(g_Mesh *m, int flips, unsigned long long *seed) {
  for (int k = 0; k < flips; k++) {
    const uint32_t f = (uint32_t)(t_rand(seed) % m->nf), c0 = (uint32_t)(t_rand(seed) % 3);
    const uint32_t a = m->idx[3 * f + c0], b = m->idx[3 * f + (c0 + 1) % 3], c = m->idx[3 * f + (c0 + 2) % 3];
    uint32_t g = UINT32_MAX, d = 0;
    for (uint32_t h = 0; h < m->nf && g == UINT32_MAX; h++)
      for (int i = 0; i < 3; i++)
        if (m->idx[3 * h + i] == b && m->idx[3 * h + (i + 1) % 3] == a) { g = h; d = m->idx[3 * h + (i + 2) % 3]; }
    if (g == UINT32_MAX || c == d || hasEdge(m, c, d) || hasEdge(m, d, c) || valence(m, a) <= 3 || valence(m, b) <= 3)
      continue;
    const uint32_t nf[3] = {c, a, d}, ng[3] = {d, b, c};
    memcpy(&m->idx[3 * f], nf, sizeof nf);
    memcpy(&m->idx[3 * g], ng, sizeof ng);
  }
}

/* ---- update weights: Gram cache vs. direct ----------------------------------------------------------- */
/* The L-level triangle hierarchy over m; 0 (a failed check) if it cannot be built. */
static int buildTri(t_Counts *tc, const g_Mesh *m, int L, mesh_Hier *h) {
  mesh_Err err = {{0}};
  memset(h, 0, sizeof *h);
  if (mesh_buildHier(h, LIFT_TOPO_TRI, L, m->nv, m->nf, m->start, m->idx, 1u << 22, &err)) {
    fprintf(stderr, "%s: %s\n", m->name, err.msg);
    CHECK(tc, 0);
    return 0;
  }
  return 1;
}

static int omegaCase(t_Counts *tc, const g_Mesh *m, int L) {
  mesh_Hier h;
  if (!buildTri(tc, m, L, &h)) return 0;
  int edges = 0;
  for (int k = 0; k < L; k++) {
    const lift_Level *lv = &h.lev[k];
    const uint32_t nv = lv->nv;
    double *alpha = malloc((nv + 1) * sizeof *alpha), *delta = malloc((nv + 1) * sizeof *delta);
    double *dense = calloc(lv->nFine + 1, sizeof *dense);
    uint32_t *list = malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *list);
    double *vals = malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *vals);
    lp_Gram gram;
    int ok = alpha && delta && dense && list && vals && lp_gramInit(&gram, lv) == LIFT_OK;
    CHECK(tc, ok);
    for (uint32_t v = 0; v < nv && ok; v++) { /* as lp_prepare and lift_loopUpdateWeights */
      const uint32_t n = lv->vertVerts.start[v + 1] - lv->vertVerts.start[v];
      if (lv->vertBoundary[v]) { alpha[v] = 0.75; delta[v] = 0.25; continue; }
      alpha[v] = n >= 3 ? lp_alpha(n) : 1.0;
      delta[v] = n ? (1 - (8 * alpha[v] - 3) / 5) / (double)n : 0.0;
    }
    lp_Ip ip = {lv, alpha, delta, dense, list, vals, 0, 0, &gram};
    int same = 1, nonzero = 0;
    for (uint32_t e = 0; e < lv->ne && ok; e++) {
      uint32_t U[4] = {0}, V[4] = {0};
      double w[4] = {0}, x[4] = {0};
      const int m1 = lp_omega(&ip, e, U, w), m2 = lift_loopUpdateWeights(lv, e, V, x);
      if (m1 != m2 || memcmp(U, V, (size_t)(m1 > 0 ? m1 : 0) * sizeof *U) ||
          memcmp(w, x, (size_t)(m1 > 0 ? m1 : 0) * sizeof *w)) {
        if (same) fprintf(stderr, "%s level %d edge %u: cached %d weights differ from direct %d\n", m->name, k, e, m1, m2);
        same = 0;
      }
      nonzero += m1 > 0;
      edges++;
    }
    CHECKF(tc, same, "%s level %d", m->name, k);
    CHECKF(tc, nonzero > 0, "%s level %d: no update weights at all", m->name, k);
    if (ok) lp_gramFree(&gram);
    free(alpha); free(delta); free(dense); free(list); free(vals);
  }
  mesh_freeHier(&h);
  return edges;
}

static void omegaTests(t_Counts *tc) {
  g_Mesh m;
  int edges = 0;
  for (int n = 3; n <= 9; n++) {
    g_bipyramid(&m, n, 0);
    edges += omegaCase(tc, &m, 3);
    g_bipyramid(&m, n, 1); /* boundary: restricted systems go the direct way in both */
    edges += omegaCase(tc, &m, 3);
  }
  triTorus(&m, 7, 6);
  edges += omegaCase(tc, &m, 2);
  unsigned long long seed = 12345;
  for (int s = 0; s < 4; s++) {
    triTorus(&m, 8, 7);
    flipRandom(&m, 60 + 40 * s, &seed);
    edges += omegaCase(tc, &m, 2);
  }
  printf("loopcache: cached vs. direct update weights compared on %d edges\n", edges);
}

/* Which edges take the regular weights (lp_isRegularEdge, st->solves) against SCHEMES.md 4.3 written out again:
 * both wings; a, b, w0, w1 interior, of valence 5 to 9, with interior ring neighbours. */
static int specRegular(const lift_Level *lv, uint32_t e) {
  const uint32_t u[4] = {lv->edgeVerts[2 * e], lv->edgeVerts[2 * e + 1], lv->edgeWings[2 * e], lv->edgeWings[2 * e + 1]};
  for (int i = 0; i < 4; i++) {
    if (u[i] == LIFT_NONE || lv->vertBoundary[u[i]]) return 0;
    const uint32_t a = lv->vertVerts.start[u[i]], b = lv->vertVerts.start[u[i] + 1];
    if (b - a < 5 || b - a > 9) return 0;
    for (uint32_t j = a; j < b; j++)
      if (lv->vertBoundary[lv->vertVerts.idx[j]]) return 0;
  }
  return 1;
}
static void regularCase(t_Counts *tc, const g_Mesh *m, int L, uint32_t counts[2]) {
  mesh_Hier h;
  if (!buildTri(tc, m, L, &h)) return;
  for (int k = 0; k < L; k++) {
    const lift_Level *lv = &h.lev[k];
    double *sigF = malloc((lv->nFine + 1) * sizeof *sigF), *sigC = malloc((lv->nv + 1) * sizeof *sigC);
    void *state = NULL;
    for (uint32_t i = 0; sigF && i < lv->nFine; i++) sigF[i] = 1.0;
    const int ok = sigF && sigC && lp_prepare(&state, lv, sigF, sigC) == LIFT_OK;
    CHECKF(tc, ok, "%s level %d: lp_prepare", m->name, k);
    if (ok) {
      const lp_State *st = state;
      uint32_t bad = 0, solves = 0;
      for (uint32_t e = 0; e < lv->ne; e++) {
        const int r = specRegular(lv, e);
        bad += lp_isRegularEdge(st, lv, e) != r;
        solves += !r;
        counts[r]++;
      }
      CHECKF(tc, bad == 0 && st->solves == solves, "%s level %d: %u edges misclassified, %u solves for %u", m->name, k,
             bad, st->solves, solves);
    }
    lp_free(state);
    free(sigF);
    free(sigC);
  }
  mesh_freeHier(&h);
}
static void regularRuleTests(t_Counts *tc) {
  g_Mesh m;
  uint32_t counts[2] = {0, 0}; /* edges solved, edges regular */
  for (int n = 3; n <= 10; n++) /* apexes of valence 3 to 10: both sides of both bounds */
    for (int open = 0; open <= 1; open++) {
      g_bipyramid(&m, n, open);
      regularCase(tc, &m, 3, counts);
    }
  unsigned long long seed = 777;
  triTorus(&m, 8, 7);
  flipRandom(&m, 80, &seed); /* valences 3 to 9 */
  regularCase(tc, &m, 2, counts);
  CHECKF(tc, counts[0] > 0 && counts[1] > 0, "regular %u, solved %u: both kinds expected", counts[1], counts[0]);
  printf("loopcache: regular-weight rule checked on %u edges (%u regular)\n", counts[0] + counts[1], counts[1]);
}

/* The solve memo on random systems that share G (or r), of every size, some singular. */
static void solveMemoTest(t_Counts *tc) {
  unsigned long long seed = 5;
  lp_Gram g;
  memset(&g, 0, sizeof g);
  g.maxSys = 1024;
  double Gs[8][4][4], rs[8][4];
  int bad = 0, hits = 0;
  for (int it = 0; it < 6000; it++) {
    const int m = 1 + (int)(it % 4), k = (int)(t_rand(&seed) % 8);
    if (it < 8 || t_rand(&seed) % 4 == 0) { /* a new system in slot k: fresh G or fresh r */
      const int part = (int)(t_rand(&seed) % 3);
      for (int i = 0; i < 4; i++) {
        if (part != 1) rs[k][i] = (double)(t_rand(&seed) % 1000) / 64 - 8;
        for (int j = 0; j <= i && part != 0; j++)
          Gs[k][i][j] = Gs[k][j][i] = i == j ? 4 + (double)(t_rand(&seed) % 64) / 8 : (double)(t_rand(&seed) % 64) / 32 - 1;
      }
      if (t_rand(&seed) % 16 == 0) memset(Gs[k], 0, sizeof Gs[k]); /* singular */
    }
    double G1[4][4], r1[4], G2[4][4], r2[4], w1[4] = {0}, w2[4] = {0};
    memcpy(G1, Gs[k], sizeof G1); memcpy(G2, Gs[k], sizeof G2);
    memcpy(r1, rs[k], sizeof r1); memcpy(r2, rs[k], sizeof r2);
    const uint32_t before = g.nSys;
    const int m1 = lp_gramSolve(&g, G1, r1, m, w1), m2 = lp_solve(G2, r2, m, w2) ? m : 0;
    hits += g.nSys == before;
    bad += m1 != m2 || memcmp(w1, w2, (size_t)m2 * sizeof *w1);
  }
  CHECKF(tc, bad == 0, "memoized solve differs from lp_solve %d times", bad);
  CHECKF(tc, hits > 1000 && g.nSys > 100, "memo: %d hits, %u systems", hits, g.nSys);
  lp_gramFree(&g);
}

/* ---- quantization, rounding, kernel ----------------------------------------------------------------- */
static int quantRef(const double *w, uint32_t m, int32_t *q, uint8_t *shift) {
  uint32_t lg = 0;
  while ((1u << lg) < m) lg++;
  const double lim = ldexp(1, 29 - (int)lg);
  double mx = 0;
  for (uint32_t j = 0; j < m; j++) mx = fmax(mx, fabs(w[j]));
  if (!(mx < lim)) return LIFT_ERR_RANGE;
  int lo = 0, hi = 40;
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (mx * ldexp(1, mid) < lim) lo = mid;
    else hi = mid - 1;
  }
  for (uint32_t j = 0; j < m; j++) q[j] = (int32_t)floor(w[j] * ldexp(1, lo) + 0.5);
  *shift = (uint8_t)lo;
  return LIFT_OK;
}

static void quantTest(t_Counts *tc) {
  unsigned long long seed = 99;
  int bad = 0, badRow = 0, n = 0;
  lp_QuantLast last = {{0}, {0}, 0, 0};
  double w[40];
  uint32_t m = 1;
  for (int it = 0; it < 20000; it++) {
    if (it % 3 == 2) { /* the previous row again, or with one weight's last bit changed */
      if (it % 6 == 5) {
        const uint32_t k = (uint32_t)(t_rand(&seed) % m);
        w[k] = nextafter(w[k], 1.0);
      }
      int32_t q1[40], q2[40];
      uint8_t s1 = 0, s2 = 0;
      const int r1 = lp_quantRow(&last, w, m, q1, &s1), r2 = quantRef(w, m, q2, &s2);
      badRow += r1 != r2 || (r1 == LIFT_OK && (s1 != s2 || memcmp(q1, q2, m * sizeof *q1)));
      continue;
    }
    m = 1 + (uint32_t)(t_rand(&seed) % (it & 1 ? 16 : 40));
    const int e = (int)(t_rand(&seed) % 80) - 60; /* magnitudes 2^-60 .. 2^20, plus exact powers */
    for (uint32_t j = 0; j < m; j++) {
      const double u = (double)(t_rand(&seed) >> 11) / 0x1p53 * 2 - 1;
      const int kind = (int)(t_rand(&seed) % 8);
      w[j] = kind == 0 ? 0.0 : kind == 1 ? ldexp(u < 0 ? -1 : 1, e) : kind == 2 ? 0x1p-1070 * u : ldexp(u, e);
    }
    if (it % 97 == 0) memset(w, 0, sizeof w);
    int32_t q1[40], q2[40];
    uint8_t s1 = 0, s2 = 0;
    const int r1 = lp_quantRow(&last, w, m, q1, &s1), r2 = quantRef(w, m, q2, &s2);
    bad += r1 != r2 || (r1 == LIFT_OK && (s1 != s2 || memcmp(q1, q2, m * sizeof *q1)));
    n += r1 == LIFT_OK;
  }
  CHECKF(tc, bad == 0, "lp_quant differs from the bisection search on %d rows", bad);
  CHECKF(tc, badRow == 0, "lp_quantRow's reuse differs from the bisection search on %d rows", badRow);
  CHECK(tc, n > 6000);
}

static void roundShiftTest(t_Counts *tc) {
  unsigned long long seed = 7;
  int bad = 0;
  for (int it = 0; it < 200000; it++) {
    const int s = 1 + (int)(t_rand(&seed) % 40);
    int64_t a = (int64_t)(t_rand(&seed) >> (3 + t_rand(&seed) % 60)); /* |a| < 2^61 */
    if (t_rand(&seed) & 1) a = -a;
    if (it < 400) a = (it % 2 ? -1 : 1) * (((int64_t)1 << (s - 1)) + (it / 2) % 5 - 2); /* around the ties */
    bad += lp_roundShift(a, s) != lift_roundShift(a, s);
  }
  CHECKF(tc, bad == 0, "lp_roundShift differs from lift_roundShift %d times", bad);
}

static void passTest(t_Counts *tc) {
  enum { NV = 50, NE = 40, NR = NV };
  unsigned long long seed = 3;
  uint32_t start[NR + 1], slot[6 * NR];
  int32_t q[6 * NR];
  uint8_t shift[NR];
  int32_t a[3 * (NV + NE)], b[3 * (NV + NE)];
  int bad = 0;
  for (int it = 0; it < 200; it++) {
    start[0] = 0;
    for (uint32_t i = 0; i < NR; i++) {
      const uint32_t k = (uint32_t)(t_rand(&seed) % 7);
      for (uint32_t j = 0; j < k; j++) {
        slot[start[i] + j] = NV + (uint32_t)(t_rand(&seed) % NE);
        q[start[i] + j] = (int32_t)(t_rand(&seed) % (1u << 24)) - (1 << 23);
      }
      start[i + 1] = start[i] + k;
      shift[i] = (uint8_t)(t_rand(&seed) % 30);
    }
    for (int i = 0; i < 3 * (NV + NE); i++) a[i] = b[i] = (int32_t)(t_rand(&seed) % (1u << 25)) - (1 << 24);
    const lp_Rows r = {start, slot, q, shift};
    const int sign = it & 1 ? 1 : -1;
    const int o1 = lp_pass(&r, NR, 0, sign, a);
    int o2 = 0;
    for (uint32_t i = 0; i < NR; i++)
      for (int c = 0; c < 3; c++) {
        int64_t acc = 0;
        for (uint32_t j = start[i]; j < start[i + 1]; j++) acc += (int64_t)q[j] * b[3 * slot[j] + c];
        if (shift[i]) acc = lift_roundShift(acc, shift[i]);
        b[3 * i + c] = lift_store(b[3 * i + c] + sign * acc, &o2);
      }
    bad += o1 != o2 || memcmp(a, b, sizeof a);
  }
  CHECKF(tc, bad == 0, "lp_pass differs from the per-coordinate pass in %d of 200 runs", bad);
}

int main(void) {
  t_Counts tc = {0, 0};
  omegaTests(&tc);
  regularRuleTests(&tc);
  solveMemoTest(&tc);
  quantTest(&tc);
  roundShiftTest(&tc);
  passTest(&tc);
  return t_report("t_loopcache", &tc);
}
