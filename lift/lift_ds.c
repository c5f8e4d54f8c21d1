/* lift_ds.c -- Doo-Sabin integer lifting wavelets (MATH.md §5), dual topology, closed meshes.
 *
 * Doo-Sabin: the corner of v_i in an n-gon is f_i = sum_j a_{j-i} v_j, a_0 = (n+5)/(4n),
 * a_j = (3 + 2 cos(2 pi j/n))/(4n): f = C_n v with C_n a symmetric circulant. Synthesis of one step:
 *   V-face ladder: from the coarse value of v and v's m-1 wavelets, every corner slot of v gets an
 *     estimate of v (all equal when the wavelets are zero);
 *   F-face: the corner values of face k are C_n times its corners' estimates.
 * Integer form: C_n = L D L^T is done as two unit-triangular lift sweeps in stored (sigma) units, so
 * the scaling by D is not applied but tracked: slot i ends up with scale tau_i = sigma_i * D_ii.
 * The ladder designates the slot with the largest tau (w_i = s_i - (tau_i/tau_0) s_0, then
 * s_0 += (tau_0/m) sum w_i/tau_i); the coarse scale is tau_0. If the designated slot is not slot v
 * (the corner that keeps the coarse value, lift.h), the two slots' values are swapped afterwards.
 * Face degrees 3..DS_MAX_DEGREE (cosines from lift_cos2pi); a vertex's valence becomes a face degree
 * one level finer, so it is bounded the same way there. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lift_impl.h"

#define DS_FRAC 20         /* fixed-point fraction bits of every weight */
#define DS_MAX_DEGREE 64   /* largest face degree (= MESH_MAX_FACE_DEGREE); n*n weights per face */
/* sum of |weights| of a row (fixed point) <= 2^31 keeps int64 sums over int32 values exact */
#define DS_ROW_LIMIT ((int64_t)1 << 31)

typedef struct {
  uint32_t nv, nf;
  size_t *wOff;    /* nf: offset of face f's n*n weight block (faces may share one, see prepare) */
  int64_t *wFace;  /* row i: j < i lower factor L, j > i upper factor D L^T D^-1, in stored units */
  uint32_t *desig; /* nv: position of the designated slot in v's vertCorners row                  */
  int64_t *w1, *w0; /* per vertCorners entry: ladder weights tau_i/tau_0 and tau_0/(m tau_i)      */
} ds_State;

static int64_t ds_fix(double w) {
  double x = floor(w * (double)(1 << DS_FRAC) + 0.5);
  return x > 4e15 ? (int64_t)4e15 : x < -4e15 ? -(int64_t)4e15 : (int64_t)x; /* caught by the row check */
}

/* Doo-Sabin weights a_0 .. a_{n-1} of an n-gon (lift_impl.h). */
void lift_dooSabinWeights(int n, double *a) {
  for (int j = 0; j < n; j++) {
    a[j] = j == 0 ? (n + 5.0) / (4.0 * n) : (3.0 + 2.0 * lift_cos2pi((uint32_t)j, (uint32_t)n)) / (4.0 * n);
  }
}

/* C_n = L D L^T, L unit lower triangular (row-major n*n), plain Cholesky-style recurrence. */
static void ds_ldl(int n, double *L, double *D) {
  double a[DS_MAX_DEGREE];
  lift_dooSabinWeights(n, a);
  memset(L, 0, sizeof(double) * (size_t)n * (size_t)n);
  for (int j = 0; j < n; j++) {
    double d = a[0];
    for (int k = 0; k < j; k++) d -= L[j * n + k] * L[j * n + k] * D[k];
    D[j] = d;
    L[j * n + j] = 1.0;
    for (int i = j + 1; i < n; i++) {
      double x = a[(i - j) % n];
      for (int k = 0; k < j; k++) x -= L[i * n + k] * L[j * n + k] * D[k];
      L[i * n + j] = x / d;
    }
  }
}

static void ds_free(void *state) {
  ds_State *s = state;
  if (!s) return;
  free(s->wOff);
  free(s->wFace);
  free(s->desig);
  free(s->w1);
  free(s->w0);
  free(s);
}

static int ds_check(const lift_Level *lv) {
  if (lv->topo != LIFT_TOPO_DUAL || lv->faceCorners.rows != lv->nf || lv->vertCorners.rows != lv->nv ||
      lv->faceVerts.rows != lv->nf || lv->faceCorners.start[lv->nf] != lv->nFine ||
      lv->vertCorners.start[lv->nv] != lv->nFine)
    return LIFT_ERR_TOPOLOGY;
  for (uint32_t f = 0; f < lv->nf; f++) {
    uint32_t n = lv->faceCorners.start[f + 1] - lv->faceCorners.start[f];
    if (n < 3 || n > DS_MAX_DEGREE || lv->faceVerts.start[f + 1] - lv->faceVerts.start[f] != n) return LIFT_ERR_TOPOLOGY;
  }
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t a = lv->vertCorners.start[v];
    if (lv->vertCorners.start[v + 1] == a || lv->vertCorners.idx[a] != v) return LIFT_ERR_TOPOLOGY;
  }
  return LIFT_OK;
}

static inline int64_t ds_fixDiv(lift_DivMemo *m, double num, double den) { return lift_memoFixDiv(m, num, den, ds_fix); }

/* Plan-time data of one face degree: C_n = L D L^T and the lift weights x in true units (row i: j < i
 * L_ij, j > i D_i L_ji / D_j, 0 on the diagonal). */
typedef struct {
  double *L, *D, *x;
  size_t unitOff; /* offset of the degree's shared unit-scale weight block in wFace, SIZE_MAX: none */
} ds_Degree;

static int ds_degree(ds_Degree *g, int n) {
  g->L = malloc(sizeof(double) * (size_t)(2 * n * n + n));
  if (!g->L) return 0;
  g->D = g->L + n * n, g->x = g->D + n;
  ds_ldl(n, g->L, g->D);
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++)
      g->x[i * n + j] = j < i ? g->L[i * n + j] : j > i ? g->D[i] * g->L[j * n + i] / g->D[j] : 0.0;
  return 1;
}

/* Row limits of a face's weight block: lower and upper parts of each row separately. */
static int ds_blockOk(const int64_t *w, int n) {
  int ok = 1;
  for (int i = 0; i < n; i++) {
    int64_t lo = 0, hi = 0;
    for (int j = 0; j < n; j++) *(j < i ? &lo : &hi) += w[i * n + j] < 0 ? -w[i * n + j] : w[i * n + j];
    ok &= lo <= DS_ROW_LIMIT && hi <= DS_ROW_LIMIT;
  }
  return ok;
}

static int ds_prepare(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse) {
  *state = NULL;
  int r = ds_check(lv);
  if (r) return r;
  const uint32_t nv = lv->nv, nf = lv->nf, nFine = lv->nFine;
  const uint32_t *fc = lv->faceCorners.start;
  ds_State *s = calloc(1, sizeof *s);
  if (!s) return LIFT_ERR_MEMORY;
  s->nv = nv, s->nf = nf;
  s->wOff = malloc(((size_t)nf + 1) * sizeof *s->wOff);
  s->desig = malloc(((size_t)nv + 1) * sizeof *s->desig);
  s->w1 = malloc(((size_t)nFine + 1) * sizeof *s->w1);
  s->w0 = malloc(((size_t)nFine + 1) * sizeof *s->w0);
  double *tau = malloc(((size_t)nFine + 1) * sizeof *tau);
  if (!s->wOff || !s->desig || !s->w1 || !s->w0 || !tau) goto oom;

  /* Weight blocks. Exact shortcut: a face whose corners all have scale 1 has weights ds_fix(x * 1.0 /
   * 1.0) = ds_fix(x), the same for every face of its degree, so those faces share one block. */
  ds_Degree deg[DS_MAX_DEGREE + 1];
  for (int n = 0; n <= DS_MAX_DEGREE; n++) deg[n].L = NULL, deg[n].unitOff = SIZE_MAX;
  const double *sf = sigmaFine;
  int ok = 1;
  size_t total = 0;
  for (uint32_t f = 0; f < nf; f++) {
    const uint32_t *sl = lv->faceCorners.idx + fc[f];
    int n = (int)(fc[f + 1] - fc[f]), unit = 1;
    if (!deg[n].L && !ds_degree(&deg[n], n)) { /* out of memory: equally fatal for this plan */
      ok = 0;
      break;
    }
    for (int i = 0; i < n; i++) unit &= sf[sl[i]] == 1.0;
    if (!unit || deg[n].unitOff == SIZE_MAX) {
      s->wOff[f] = total;
      total += (size_t)n * (size_t)n;
      if (unit) deg[n].unitOff = s->wOff[f];
    } else {
      s->wOff[f] = deg[n].unitOff;
    }
  }
  s->wFace = ok ? malloc((total + 1) * sizeof *s->wFace) : NULL;
  if (ok && !s->wFace) {
    for (int n = 0; n <= DS_MAX_DEGREE; n++) free(deg[n].L);
    goto oom;
  }
  for (int n = 3; n <= DS_MAX_DEGREE && ok; n++) {
    if (!deg[n].L || deg[n].unitOff == SIZE_MAX) continue;
    int64_t *w = s->wFace + deg[n].unitOff;
    for (int i = 0; i < n * n; i++) w[i] = ds_fix(deg[n].x[i]);
    ok &= ds_blockOk(w, n);
  }
  lift_DivMemo memo;
  lift_memoInit(&memo);
  for (uint32_t f = 0; f < nf && ok; f++) {
    const uint32_t *sl = lv->faceCorners.idx + fc[f];
    int n = (int)(fc[f + 1] - fc[f]);
    const ds_Degree *g = &deg[n];
    for (int i = 0; i < n; i++) tau[sl[i]] = sf[sl[i]] * g->D[i];
    if (s->wOff[f] == g->unitOff) continue; /* shared block, filled and checked above */
    int64_t *w = s->wFace + s->wOff[f];
    for (int i = 0; i < n; i++) {
      double si = sf[sl[i]];
      for (int j = 0; j < n; j++) w[i * n + j] = ds_fixDiv(&memo, g->x[i * n + j] * si, sf[sl[j]]);
    }
    ok &= ds_blockOk(w, n);
  }
  for (int n = 0; n <= DS_MAX_DEGREE; n++) free(deg[n].L);
  if (!ok) {
    free(tau);
    ds_free(s);
    return LIFT_ERR_RANGE; /* (or out of memory for a degree's factor: equally fatal for this plan) */
  }
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t a = lv->vertCorners.start[v], m = lv->vertCorners.start[v + 1] - a, d = 0;
    const uint32_t *sl = lv->vertCorners.idx + a;
    /* largest tau; a later slot must win by a clear margin, so near-ties cannot flip with rounding */
    for (uint32_t i = 1; i < m; i++)
      if (tau[sl[i]] > tau[sl[d]] * (1.0 + 1e-9)) d = i;
    s->desig[v] = d;
    double t0 = tau[sl[d]];
    int64_t sum0 = 0;
    for (uint32_t i = 0; i < m; i++) {
      s->w1[a + i] = i == d ? 0 : ds_fixDiv(&memo, tau[sl[i]], t0);
      s->w0[a + i] = i == d ? 0 : ds_fixDiv(&memo, t0, (double)m * tau[sl[i]]);
      ok &= s->w1[a + i] <= DS_ROW_LIMIT;
      sum0 += s->w0[a + i];
    }
    ok &= sum0 <= DS_ROW_LIMIT;
  }
  if (!ok) {
    free(tau);
    ds_free(s);
    return LIFT_ERR_RANGE;
  }
  /* scales out: coarse slot v gets tau of its designated slot; detail slots their own tau (the
   * designated slot, when swapped, holds the detail of slot v). Read everything first: the two
   * arrays may alias. */
  for (uint32_t v = 0; v < nv; v++) {
    const uint32_t *sl = lv->vertCorners.idx + lv->vertCorners.start[v];
    double tv = tau[v], td = tau[sl[s->desig[v]]];
    if (s->desig[v]) tau[sl[s->desig[v]]] = tv;
    tau[v] = td;
  }
  for (uint32_t i = nv; i < nFine; i++) sigmaFine[i] = tau[i];
  for (uint32_t v = 0; v < nv; v++) sigmaCoarse[v] = tau[v];
  free(tau);
  *state = s;
  return LIFT_OK;
oom:
  free(tau);
  ds_free(s);
  return LIFT_ERR_MEMORY;
}

static inline void ds_add3(int32_t *x, const int64_t *acc, int sign, int *ovf) {
  for (int c = 0; c < 3; c++) x[c] = lift_store(x[c] + sign * lift_roundShift(acc[c], DS_FRAC), ovf);
}

/* One triangular sweep over a face's gathered corners x: row i adds sign * round(sum_j w_ij x_j) over
 * j > i (upper) or j < i (lower), rows in ascending or descending order. The row with no entries
 * (the last upper, the first lower) adds round(0) = 0 and is skipped. */
static inline void ds_sweep(int32_t *x, const int64_t *w, int n, int upper, int ascending, int sign, int *ovf) {
  for (int t = 0; t < n; t++) {
    int i = ascending ? t : n - 1 - t, j0 = upper ? i + 1 : 0, j1 = upper ? n : i;
    if (j0 >= j1) continue;
    int64_t acc[3] = {0, 0, 0};
    const int64_t *wi = w + (size_t)i * n;
    for (int j = j0; j < j1; j++) {
      const int32_t *p = x + 3 * j;
      acc[0] += wi[j] * p[0], acc[1] += wi[j] * p[1], acc[2] += wi[j] * p[2];
    }
    ds_add3(x + 3 * i, acc, sign, ovf);
  }
}

/* Face lifts. Synthesis (sign +1): upper sweep i = 0..n-1 over j > i, then lower sweep i = n-1..0
 * over j < i. Analysis (sign -1) undoes them: lower sweep upwards, then upper sweep downwards. */
static void ds_faces(const ds_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  int32_t x[3 * DS_MAX_DEGREE]; /* the face's corners (distinct slots, in no other face), gathered once */
  for (uint32_t f = 0; f < s->nf; f++) {
    const uint32_t *sl = lv->faceCorners.idx + lv->faceCorners.start[f];
    int n = (int)(lv->faceCorners.start[f + 1] - lv->faceCorners.start[f]);
    const int64_t *w = s->wFace + s->wOff[f];
    for (int i = 0; i < n; i++) memcpy(x + 3 * i, xyz + 3 * (size_t)sl[i], 3 * sizeof *x);
    if (sign > 0) {
      ds_sweep(x, w, n, 1, 1, +1, ovf);
      ds_sweep(x, w, n, 0, 0, +1, ovf);
    } else {
      ds_sweep(x, w, n, 0, 1, -1, ovf);
      ds_sweep(x, w, n, 1, 0, -1, ovf);
    }
    for (int i = 0; i < n; i++) memcpy(xyz + 3 * (size_t)sl[i], x + 3 * i, 3 * sizeof *x);
  }
}

static void ds_swap3(int32_t *xyz, uint32_t a, uint32_t b) {
  for (int c = 0; c < 3; c++) {
    int32_t t = xyz[3 * (size_t)a + c];
    xyz[3 * (size_t)a + c] = xyz[3 * (size_t)b + c];
    xyz[3 * (size_t)b + c] = t;
  }
}

static void ds_ladder(const ds_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  for (uint32_t v = 0; v < s->nv; v++) {
    uint32_t a = lv->vertCorners.start[v], m = lv->vertCorners.start[v + 1] - a, d = s->desig[v];
    const uint32_t *sl = lv->vertCorners.idx + a;
    int32_t *x0 = xyz + 3 * (size_t)sl[d];
    if (sign > 0 && d) ds_swap3(xyz, sl[0], sl[d]);
    if (sign < 0)
      for (uint32_t i = 0; i < m; i++) {
        if (i == d) continue;
        int64_t acc[3] = {s->w1[a + i] * x0[0], s->w1[a + i] * x0[1], s->w1[a + i] * x0[2]};
        ds_add3(xyz + 3 * (size_t)sl[i], acc, -1, ovf);
      }
    int64_t acc[3] = {0, 0, 0};
    for (uint32_t i = 0; i < m; i++) {
      const int32_t *p = xyz + 3 * (size_t)sl[i];
      acc[0] += s->w0[a + i] * p[0], acc[1] += s->w0[a + i] * p[1], acc[2] += s->w0[a + i] * p[2];
    }
    ds_add3(x0, acc, -sign, ovf);
    if (sign > 0)
      for (uint32_t i = 0; i < m; i++) {
        if (i == d) continue;
        int64_t acc1[3] = {s->w1[a + i] * x0[0], s->w1[a + i] * x0[1], s->w1[a + i] * x0[2]};
        ds_add3(xyz + 3 * (size_t)sl[i], acc1, +1, ovf);
      }
    if (sign < 0 && d) ds_swap3(xyz, sl[0], sl[d]);
  }
}

static int ds_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  int ovf = 0;
  ds_faces(state, lv, xyz, -1, &ovf);
  ds_ladder(state, lv, xyz, -1, &ovf);
  return ovf;
}

static void ds_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  int ovf = 0; /* synthesis of a valid analysis result stays in range */
  ds_ladder(state, lv, xyz, +1, &ovf);
  ds_faces(state, lv, xyz, +1, &ovf);
}

static void ds_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const ds_State *s = state;
  double *X = malloc(3 * ((size_t)s->nv + 1) * sizeof *X); /* coarse values: slots < nv get overwritten */
  if (!X) return;
  memcpy(X, pos, 3 * (size_t)s->nv * sizeof *X);
  for (uint32_t f = 0; f < s->nf; f++) {
    uint32_t o = lv->faceCorners.start[f];
    int n = (int)(lv->faceCorners.start[f + 1] - o);
    double a[DS_MAX_DEGREE];
    lift_dooSabinWeights(n, a);
    for (int i = 0; i < n; i++) {
      double acc[3] = {0, 0, 0};
      for (int j = 0; j < n; j++) {
        const double *p = X + 3 * (size_t)lv->faceVerts.idx[o + j];
        for (int c = 0; c < 3; c++) acc[c] += a[(j - i + n) % n] * p[c];
      }
      for (int c = 0; c < 3; c++) pos[3 * (size_t)lv->faceCorners.idx[o + i] + c] = acc[c];
    }
  }
  free(X);
}

const lift_SchemeOps lift_opsDooSabin = {
  LIFT_DOO_SABIN, LIFT_TOPO_DUAL, "doo-sabin", ds_prepare, ds_free, ds_fwd, ds_inv, ds_refineZero, NULL, NULL, NULL,
};
