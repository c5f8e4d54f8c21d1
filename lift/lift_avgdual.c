/* lift_avgdual.c -- interp-dual: an average-interpolating (S+P style) integer scheme on the dual topology.
 *
 * Doo-Sabin levels are not nested: a coarse vertex v becomes the k corners of its V-face, so no fine slot
 * holds v itself and a predict-only scheme has nothing to predict from. This scheme keeps the corners' mean:
 *   1. Mean, per coarse vertex (an S-transform chain): c_0 = the designated corner (slot v), c_1..c_{k-1}
 *      the others in ring order; g = c_0, then for i = 1..k-1: d_i = c_i - g, g += R(d_i / (i+1)).
 *      g ends near the mean of the corners and goes to slot v, d_i to c_i's slot. Coding d_1..d_{k-1}
 *      given g costs what the k corners cost given their mean, for independent noise.
 *   2. Predict, from the coarse means m only: every corner gets a predicted position P_i, and the same
 *      chain of differences applied to P gives the predicted d_i, which is subtracted.
 * The prediction: if the fine level is the Doo-Sabin refinement of coarse vertices x, then m = M x (M: the
 * mean of v's Doo-Sabin corner rules) and corner (v, f) = DS_f x. So P = DS_f R m with R = I + (I - M), the
 * first Neumann term of M^-1: exact on Doo-Sabin data up to (I - M)^2, which is small on smooth data, and
 * it never amplifies the (high-frequency) rounding noise of m by more than 3. The means are smoother than
 * any subset of the fine vertices, which is what beats the Doo-Sabin wavelet on dense, noise-bound levels.
 * Integers: each corner's row of DS_f R is a plan-time fixed-point stencil over the coarse slots (units
 * 2^-AD_FRAC, about 16 terms on a regular grid); docs/SCHEMES.md §9 gives the exact arithmetic. */
#include <math.h>
#include <stdlib.h>

#include "lift_impl.h"

#define AD_FRAC 14       /* fraction bits of the offset weights */
#define AD_ORDER 1       /* order of the Neumann series for the inverse of the mean operator (see top) */
#define AD_MAX_DEGREE 64 /* largest face degree (as Doo-Sabin's) */
/* sum of |weights| of a corner's row: M is a mean of convex combinations, so |I - M| < 2 in the max norm and
 * the order-1 series I + (I - M) is below 3 (a Doo-Sabin row adds no norm); plus rounding */
#define AD_ROW_LIMIT ((int64_t)4 << AD_FRAC)

typedef struct {
  uint32_t nv;
  uint32_t *start;  /* per vertCorners entry (nFine + 1): range of its offset terms */
  uint32_t *src;    /* coarse slot of each term */
  int32_t *w;       /* weight of each term, in units of 2^-AD_FRAC */
} ad_State;

static void ad_free(void *state) {
  ad_State *s = state;
  if (!s) return;
  free(s->start);
  free(s->src);
  free(s->w);
  free(s);
}

/* R(a / d) = floor(a / d + 1/2) for d > 0. */
static inline int64_t ad_roundDiv(int64_t a, int64_t d) { return lift_floorDiv(2 * a + d, 2 * d); }

/* Sparse rows over the coarse vertices, built in double at plan time. */
typedef struct {
  uint32_t *start, *idx;
  double *w;
} ad_Rows;
static void ad_rowsFree(ad_Rows *r) { free(r->start), free(r->idx), free(r->w); }

/* Dense accumulator with a touched list: sums sparse rows into one. */
typedef struct {
  double *acc;
  uint32_t *touched, n;
  uint8_t *on;
} ad_Acc;
static void ad_add(ad_Acc *a, uint32_t u, double w) {
  if (!a->on[u]) a->on[u] = 1, a->acc[u] = 0, a->touched[a->n++] = u;
  a->acc[u] += w;
}
static void ad_addRow(ad_Acc *a, const ad_Rows *r, uint32_t u, double w) {
  for (uint32_t t = r->start[u]; t < r->start[u + 1]; t++) ad_add(a, r->idx[t], w * r->w[t]);
}

/* Append row r = the accumulator's current content (then cleared) to rows, row count *n. */
static int ad_pushRow(ad_Rows *rows, uint32_t *n, size_t *cap, ad_Acc *a) {
  size_t at = rows->start[*n];
  if (at + a->n > *cap) {
    size_t c = 2 * (at + a->n) + 64;
    uint32_t *i2 = realloc(rows->idx, c * sizeof *i2);
    if (i2) rows->idx = i2;
    double *w2 = realloc(rows->w, c * sizeof *w2);
    if (w2) rows->w = w2;
    if (!i2 || !w2) return 0;
    *cap = c;
  }
  for (uint32_t t = 0; t < a->n; t++) {
    uint32_t u = a->touched[t];
    rows->idx[at + t] = u, rows->w[at + t] = a->acc[u], a->on[u] = 0;
  }
  rows->start[++*n] = (uint32_t)(at + a->n);
  a->n = 0;
  return 1;
}

/* Doo-Sabin weight of corner position pu for the child at position pv of an n-gon. */
static double ad_dsWeight(const double *a, uint32_t n, uint32_t pv, uint32_t pu) { return a[(pu + n - pv) % n]; }

static int ad_prepare(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse) {
  *state = NULL;
  if (lv->topo != LIFT_TOPO_DUAL || lv->faceCorners.rows != lv->nf || lv->vertCorners.rows != lv->nv ||
      lv->faceVerts.rows != lv->nf || lv->faceCorners.start[lv->nf] != lv->nFine ||
      lv->vertCorners.start[lv->nv] != lv->nFine)
    return LIFT_ERR_TOPOLOGY;
  const uint32_t nFine = lv->nFine, nv = lv->nv;
  for (uint32_t f = 0; f < lv->nf; f++) {
    uint32_t n = lv->faceCorners.start[f + 1] - lv->faceCorners.start[f];
    if (n < 3 || n > AD_MAX_DEGREE || lv->faceVerts.start[f + 1] - lv->faceVerts.start[f] != n)
      return LIFT_ERR_TOPOLOGY;
    for (uint32_t i = lv->faceVerts.start[f]; i < lv->faceVerts.start[f + 1]; i++)
      if (lv->faceVerts.idx[i] >= nv) return LIFT_ERR_TOPOLOGY;
  }
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
    if (k == 0 || k > LIFT_MAX_ROW || lv->vertCorners.idx[a] != v) return LIFT_ERR_TOPOLOGY;
  }
  int rc = LIFT_ERR_MEMORY;
  ad_State *st = calloc(1, sizeof *st);
  uint32_t *cf = malloc(((size_t)nFine + 1) * sizeof *cf), *cp = malloc(((size_t)nFine + 1) * sizeof *cp);
  ad_Acc acc = {calloc((size_t)nv + 1, sizeof(double)), malloc(((size_t)nv + 1) * sizeof(uint32_t)), 0,
                calloc((size_t)nv + 1, 1)};
  ad_Rows M = {calloc((size_t)nv + 1, sizeof(uint32_t)), NULL, NULL}, R[2] = {{0}};
  size_t capM = 0, capR[2] = {0, 0}, capS = 0;
  for (int i = 0; i < 2; i++) R[i].start = calloc((size_t)nv + 1, sizeof(uint32_t));
  if (st) {
    st->nv = nv;
    st->start = calloc((size_t)nFine + 1, sizeof *st->start);
  }
  if (!st || !cf || !cp || !acc.acc || !acc.touched || !acc.on || !M.start || !R[0].start || !R[1].start ||
      !st->start)
    goto fail;
  rc = LIFT_ERR_TOPOLOGY;
  /* face and position of every corner slot */
  for (uint32_t s = 0; s < nFine; s++) cf[s] = LIFT_NONE;
  for (uint32_t f = 0; f < lv->nf; f++)
    for (uint32_t i = lv->faceCorners.start[f]; i < lv->faceCorners.start[f + 1]; i++) {
      uint32_t s = lv->faceCorners.idx[i];
      if (s >= nFine || cf[s] != LIFT_NONE) goto fail;
      cf[s] = f, cp[s] = i - lv->faceCorners.start[f];
    }
  for (uint32_t s = 0; s < nFine; s++)
    if (cf[s] == LIFT_NONE) goto fail;
  rc = LIFT_ERR_MEMORY;
  double a[AD_MAX_DEGREE];
  /* M: the mean of v's Doo-Sabin corners as a combination of the coarse vertices */
  uint32_t rows = 0;
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t b = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - b;
    for (uint32_t j = 0; j < k; j++) {
      uint32_t s = lv->vertCorners.idx[b + j], f = cf[s], n = lv->faceVerts.start[f + 1] - lv->faceVerts.start[f];
      const uint32_t *fv = lv->faceVerts.idx + lv->faceVerts.start[f];
      lift_dooSabinWeights((int)n, a);
      for (uint32_t i = 0; i < n; i++) ad_add(&acc, fv[i], ad_dsWeight(a, n, cp[s], i) / (double)k);
    }
    if (!ad_pushRow(&M, &rows, &capM, &acc)) goto fail;
  }
  /* R ~ M^-1 by a Neumann series: R_0 = I, R_t = I + (I - M) R_(t-1) */
  int cur = 0;
  rows = 0;
  for (uint32_t u = 0; u < nv; u++) {
    ad_add(&acc, u, 1.0);
    if (!ad_pushRow(&R[0], &rows, &capR[0], &acc)) goto fail;
  }
  for (int t = 1; t <= AD_ORDER; t++) {
    int nx = 1 - cur;
    rows = 0;
    for (uint32_t u = 0; u < nv; u++) {
      ad_add(&acc, u, 1.0);
      ad_addRow(&acc, &R[cur], u, 1.0);
      for (uint32_t q = M.start[u]; q < M.start[u + 1]; q++) ad_addRow(&acc, &R[cur], M.idx[q], -M.w[q]);
      if (!ad_pushRow(&R[nx], &rows, &capR[nx], &acc)) goto fail;
    }
    cur = nx;
  }
  /* corner (v, f): the Doo-Sabin rule of f applied to the estimated coarse vertices R m */
  ad_Rows S = {st->start, NULL, NULL};
  rows = 0;
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t b = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - b;
    for (uint32_t j = 0; j < k; j++) {
      uint32_t s = lv->vertCorners.idx[b + j], f = cf[s], n = lv->faceVerts.start[f + 1] - lv->faceVerts.start[f];
      const uint32_t *fv = lv->faceVerts.idx + lv->faceVerts.start[f];
      lift_dooSabinWeights((int)n, a);
      for (uint32_t i = 0; i < n; i++) ad_addRow(&acc, &R[cur], fv[i], ad_dsWeight(a, n, cp[s], i));
      /* rows are numbered by vertCorners entry, which is b + j: the loops visit them in that order */
      if (!ad_pushRow(&S, &rows, &capS, &acc)) { st->src = S.idx, st->w = NULL, free(S.w); goto fail; }
    }
  }
  /* fixed point; terms that round to zero are dropped */
  st->src = S.idx;
  st->w = malloc(((size_t)S.start[nFine] + 1) * sizeof *st->w);
  if (!st->w) { free(S.w); goto fail; }
  uint32_t at = 0;
  rc = LIFT_ERR_RANGE;
  for (uint32_t e = 0; e < nFine; e++) {
    uint32_t from = S.start[e];
    int64_t l1 = 0;
    st->start[e] = at;
    for (uint32_t t = from; t < S.start[e + 1]; t++) {
      double x = floor(S.w[t] * (double)(1 << AD_FRAC) + 0.5);
      if (x == 0) continue;
      if (!(x > -(double)AD_ROW_LIMIT && x < (double)AD_ROW_LIMIT)) { free(S.w); goto fail; }
      st->src[at] = S.idx[t], st->w[at] = (int32_t)x, at++;
      l1 += x < 0 ? -(int64_t)x : (int64_t)x;
    }
    if (l1 > AD_ROW_LIMIT) { free(S.w); goto fail; }
  }
  st->start[nFine] = at;
  free(S.w);
  /* stored coarse values are means of the corners' stored values: their scale is the corners' mean scale */
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t b = lv->vertCorners.start[v], e = lv->vertCorners.start[v + 1];
    double sum = 0;
    for (uint32_t i = b; i < e; i++) sum += sigmaFine[lv->vertCorners.idx[i]];
    sigmaCoarse[v] = sum / (double)(e - b);
  }
  rc = LIFT_OK;
  *state = st;
  st = NULL;
fail:
  free(cf), free(cp), free(acc.acc), free(acc.touched), free(acc.on);
  ad_rowsFree(&M), ad_rowsFree(&R[0]), ad_rowsFree(&R[1]);
  ad_free(st);
  return rc;
}

/* Predictions P of v's k corners (units 2^-AD_FRAC), per axis, from the coarse values in xyz[0, 3 nv).
 * |m| < 2^31 and a row's |weights| sum to at most AD_ROW_LIMIT: |P| < 2^(33 + AD_FRAC) = 2^47, so the chain
 * below (i <= LIFT_MAX_ROW = 2^10) stays under 2^59. */
static void ad_offsets(const ad_State *st, const lift_Level *lv, uint32_t v, const int32_t *xyz, int64_t *q) {
  uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
  for (uint32_t j = 0; j < k; j++) {
    uint32_t e = a + j;
    int64_t s[3] = {0, 0, 0};
    for (uint32_t t = st->start[e]; t < st->start[e + 1]; t++) {
      const int32_t *x = xyz + 3 * (size_t)st->src[t];
      int64_t w = st->w[t];
      s[0] += w * x[0], s[1] += w * x[1], s[2] += w * x[2];
    }
    for (int c = 0; c < 3; c++) q[3 * j + c] = s[c];
  }
}

/* Predicted differences of the mean chain: pd_i = R((i P_i - sum_{j<i} P_j) / (i 2^AD_FRAC)), per axis. */
static inline int64_t ad_predDiff(const int64_t *q, uint32_t i, int c, int64_t *prefix) {
  int64_t pd = ad_roundDiv((int64_t)i * q[3 * i + c] - prefix[c], (int64_t)i << AD_FRAC);
  prefix[c] += q[3 * i + c];
  return pd;
}

static int ad_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  const ad_State *st = state;
  int ovf = 0;
  /* 1. mean chain: reads and writes only v's own corners */
  for (uint32_t v = 0; v < lv->nv; v++) {
    const uint32_t *cs = lv->vertCorners.idx + lv->vertCorners.start[v];
    uint32_t k = lv->vertCorners.start[v + 1] - lv->vertCorners.start[v];
    for (int c = 0; c < 3; c++) {
      int64_t g = xyz[3 * (size_t)cs[0] + c];
      for (uint32_t i = 1; i < k; i++) {
        int64_t d = (int64_t)xyz[3 * (size_t)cs[i] + c] - g;
        xyz[3 * (size_t)cs[i] + c] = lift_store(d, &ovf);
        g += ad_roundDiv(d, (int64_t)i + 1);
      }
      xyz[3 * (size_t)v + c] = lift_store(g, &ovf);
    }
  }
  if (ovf) return ovf;
  /* 2. predict: reads the coarse slots, writes only detail slots */
  int64_t q[3 * LIFT_MAX_ROW];
  for (uint32_t v = 0; v < lv->nv; v++) {
    const uint32_t *cs = lv->vertCorners.idx + lv->vertCorners.start[v];
    uint32_t k = lv->vertCorners.start[v + 1] - lv->vertCorners.start[v];
    ad_offsets(st, lv, v, xyz, q);
    int64_t prefix[3] = {q[0], q[1], q[2]};
    for (uint32_t i = 1; i < k; i++)
      for (int c = 0; c < 3; c++) {
        int64_t pd = ad_predDiff(q, i, c, prefix);
        xyz[3 * (size_t)cs[i] + c] = lift_store(xyz[3 * (size_t)cs[i] + c] - pd, &ovf);
      }
  }
  return ovf;
}

static void ad_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  const ad_State *st = state;
  int ovf = 0; /* a valid stream never overflows; a corrupt one wraps (lift_store) */
  int64_t q[3 * LIFT_MAX_ROW];
  for (uint32_t v = 0; v < lv->nv; v++) {
    const uint32_t *cs = lv->vertCorners.idx + lv->vertCorners.start[v];
    uint32_t k = lv->vertCorners.start[v + 1] - lv->vertCorners.start[v];
    ad_offsets(st, lv, v, xyz, q);
    int64_t prefix[3] = {q[0], q[1], q[2]};
    for (uint32_t i = 1; i < k; i++)
      for (int c = 0; c < 3; c++) {
        int64_t pd = ad_predDiff(q, i, c, prefix);
        xyz[3 * (size_t)cs[i] + c] = lift_store(xyz[3 * (size_t)cs[i] + c] + pd, &ovf);
      }
  }
  for (uint32_t v = 0; v < lv->nv; v++) {
    const uint32_t *cs = lv->vertCorners.idx + lv->vertCorners.start[v];
    uint32_t k = lv->vertCorners.start[v + 1] - lv->vertCorners.start[v];
    for (int c = 0; c < 3; c++) {
      int64_t g = xyz[3 * (size_t)v + c];
      for (uint32_t i = k - 1; i >= 1; i--) {
        int64_t d = xyz[3 * (size_t)cs[i] + c];
        g -= ad_roundDiv(d, (int64_t)i + 1);
        xyz[3 * (size_t)cs[i] + c] = lift_store(d + g, &ovf);
      }
      xyz[3 * (size_t)v + c] = lift_store(g, &ovf);
    }
  }
}

/* Zero details in floating point: corner i = m[v] + P_i - mean(P) (the corners' mean stays m[v]). The other corners first (they read only
 * coarse slots), then the designated one, from the mean. */
static void ad_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const ad_State *st = state;
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
    double mean[3] = {0, 0, 0};
    for (int pass = 0; pass < 2; pass++)
      for (uint32_t j = 0; j < k; j++) {
        uint32_t e = a + j, s = lv->vertCorners.idx[e];
        for (int c = 0; c < 3; c++) {
          double sum = 0;
          for (uint32_t t = st->start[e]; t < st->start[e + 1]; t++) sum += st->w[t] * pos[3 * (size_t)st->src[t] + c];
          double qv = sum / (double)(1 << AD_FRAC);
          if (!pass) mean[c] += qv / (double)k;
          else if (j > 0) pos[3 * (size_t)s + c] = pos[3 * (size_t)v + c] + qv - mean[c];
        }
      }
  }
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
    for (int c = 0; c < 3; c++) {
      double sum = 0;
      for (uint32_t j = 1; j < k; j++) sum += pos[3 * (size_t)lv->vertCorners.idx[a + j] + c];
      pos[3 * (size_t)v + c] = (double)k * pos[3 * (size_t)v + c] - sum;
    }
  }
}

const lift_SchemeOps lift_opsInterpDual = {LIFT_INTERP_DUAL, LIFT_TOPO_DUAL, "interp-dual", ad_prepare,
                                           ad_free, ad_fwd, ad_inv, ad_refineZero};
