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
 * mean of v's Doo-Sabin corner rules) and corner (v, f) = DS_f x. So the scheme estimates the control
 * points as xh = (I + (I - M)) m, the first Neumann term of M^-1 (exact on Doo-Sabin data up to (I - M)^2,
 * small on smooth data, and it never amplifies the high-frequency rounding noise of m by more than 3), and
 * predicts P = DS_f xh. The means are smoother than any subset of the fine vertices, which is what beats the
 * Doo-Sabin wavelet on dense, noise-bound levels.
 * Integers (docs/SCHEMES.md §9): M rows and Doo-Sabin weights are Q14 constants; xh is evaluated per vertex
 * for the distinct vertices of its faces (9 on a regular grid), rounded to Q6, and P to Q12. */
#include <math.h>
#include <stdlib.h>

#include "lift_impl.h"

#define AD_MAX_DEGREE 64  /* largest face degree (as Doo-Sabin's) */
#define AD_MAX_FACEVERTS 512 /* distinct vertices of one vertex's faces; more: the plan is refused */
/* Work of one step, sum over v of sum over U(v) of (1 + |M[u]|) plus the corner rules' terms, at most
 * AD_WORK_PER_SLOT per fine slot (about 27 on a regular grid): bounds decoding time on hostile meshes. */
#define AD_WORK_PER_SLOT 256

typedef struct {
  uint32_t *mStart, *mSrc; /* per coarse vertex: its mean rule M (coarse slots, Q14 weights mW) */
  int32_t *mW;
  uint32_t *uStart, *uList; /* per coarse vertex v: the distinct vertices of v's faces, first seen first */
  uint32_t *cStart;         /* per vertCorners entry: its Doo-Sabin terms (cPos: index into v's uList) */
  uint16_t *cPos;
  int32_t *cW;              /* Q14 Doo-Sabin weights */
} ad_State;

static void ad_free(void *state) {
  ad_State *s = state;
  if (!s) return;
  free(s->mStart), free(s->mSrc), free(s->mW);
  free(s->uStart), free(s->uList);
  free(s->cStart), free(s->cPos), free(s->cW);
  free(s);
}

/* R(a / d) = floor(a / d + 1/2) for d > 0. */
static inline int64_t ad_roundDiv(int64_t a, int64_t d) { return lift_floorDiv(2 * a + d, 2 * d); }
/* Q14(w) = floor(fl(fl(w * 2^14) + 0.5)). */
static inline int32_t ad_q14(double w) { return (int32_t)floor(w * 16384.0 + 0.5); }

static int ad_prepare(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse) {
  *state = NULL;
  if (lv->topo != LIFT_TOPO_DUAL || lv->faceCorners.rows != lv->nf || lv->vertCorners.rows != lv->nv ||
      lv->faceVerts.rows != lv->nf || lv->faceCorners.start[lv->nf] != lv->nFine ||
      lv->vertCorners.start[lv->nv] != lv->nFine)
    return LIFT_ERR_TOPOLOGY;
  const uint32_t nFine = lv->nFine, nv = lv->nv;
  size_t sq = 0; /* sum of squared face degrees: the terms of M and of the corner rules */
  for (uint32_t f = 0; f < lv->nf; f++) {
    uint32_t n = lv->faceCorners.start[f + 1] - lv->faceCorners.start[f];
    if (n < 3 || n > AD_MAX_DEGREE || lv->faceVerts.start[f + 1] - lv->faceVerts.start[f] != n)
      return LIFT_ERR_TOPOLOGY;
    for (uint32_t i = lv->faceVerts.start[f]; i < lv->faceVerts.start[f + 1]; i++)
      if (lv->faceVerts.idx[i] >= nv) return LIFT_ERR_TOPOLOGY;
    sq += (size_t)n * n;
  }
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
    if (k == 0 || k > LIFT_MAX_ROW || lv->vertCorners.idx[a] != v) return LIFT_ERR_TOPOLOGY;
  }
  int rc = LIFT_ERR_MEMORY;
  ad_State *st = calloc(1, sizeof *st);
  uint32_t *cf = malloc(((size_t)nFine + 1) * sizeof *cf), *cp = malloc(((size_t)nFine + 1) * sizeof *cp);
  double *acc = lift_allocZero((size_t)nv + 1, sizeof *acc);
  int32_t *at = malloc(((size_t)nv + 1) * sizeof *at); /* position of a vertex in the row being built, or -1 */
  double (*dsw)[AD_MAX_DEGREE] = calloc(AD_MAX_DEGREE + 1, sizeof *dsw); /* Doo-Sabin weights per degree */
  uint8_t have[AD_MAX_DEGREE + 1] = {0};
  if (st) {
    st->mStart = malloc(((size_t)nv + 1) * sizeof *st->mStart);
    st->mSrc = malloc((sq + 1) * sizeof *st->mSrc);
    st->mW = malloc((sq + 1) * sizeof *st->mW);
    st->uStart = malloc(((size_t)nv + 1) * sizeof *st->uStart);
    st->uList = malloc((sq + 1) * sizeof *st->uList);
    st->cStart = malloc(((size_t)nFine + 1) * sizeof *st->cStart);
    st->cPos = malloc((sq + 1) * sizeof *st->cPos);
    st->cW = malloc((sq + 1) * sizeof *st->cW);
  }
  if (!st || !cf || !cp || !acc || !at || !dsw || !st->mStart || !st->mSrc || !st->mW || !st->uStart ||
      !st->uList || !st->cStart || !st->cPos || !st->cW)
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
  for (uint32_t i = 0; i < nFine; i++) { /* vertCorners covers every slot once too (cp's top bit marks it) */
    uint32_t s = lv->vertCorners.idx[i];
    if (s >= nFine || (cp[s] & 0x80000000u)) goto fail;
    cp[s] |= 0x80000000u;
  }
  for (uint32_t s = 0; s < nFine; s++) cp[s] &= 0x7fffffffu;
  for (uint32_t u = 0; u < nv; u++) at[u] = -1;
  /* per vertex: the mean rule M[v] (doubles summed in corner-then-face order, then Q14) and the list of the
   * distinct vertices of its faces, which is also the order in which M[v] meets its terms */
  uint32_t nm = 0, nu = 0, nc = 0;
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t b = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - b, u0 = nu;
    st->mStart[v] = nm, st->uStart[v] = nu;
    for (uint32_t j = 0; j < k; j++) {
      uint32_t s = lv->vertCorners.idx[b + j], f = cf[s], n = lv->faceVerts.start[f + 1] - lv->faceVerts.start[f];
      const uint32_t *fv = lv->faceVerts.idx + lv->faceVerts.start[f];
      if (!have[n]) lift_dooSabinWeights((int)n, dsw[n]), have[n] = 1;
      st->cStart[b + j] = nc;
      for (uint32_t i = 0; i < n; i++) {
        uint32_t u = fv[i];
        if (at[u] < 0) {
          if (nu - u0 >= AD_MAX_FACEVERTS) goto fail;
          at[u] = (int32_t)(nu - u0), st->uList[nu++] = u, acc[u] = 0;
        }
        double w = dsw[n][(i + n - cp[s]) % n];
        acc[u] += w / (double)k;
        st->cPos[nc] = (uint16_t)at[u], st->cW[nc] = ad_q14(w), nc++;
      }
    }
    int64_t l1 = 0;
    for (uint32_t t = u0; t < nu; t++) {
      uint32_t u = st->uList[t];
      int32_t q = ad_q14(acc[u]);
      at[u] = -1;
      if (q) st->mSrc[nm] = u, st->mW[nm] = q, nm++, l1 += q;
    }
    /* the weights are positive and sum to 1: a larger sum can only come from corrupt tables */
    if (l1 > 2 * 16384) { rc = LIFT_ERR_RANGE; goto fail; }
  }
  st->mStart[nv] = nm, st->uStart[nv] = nu, st->cStart[nFine] = nc;
  uint64_t work = nc;
  for (uint32_t t = 0; t < nu; t++) work += 1 + (uint64_t)(st->mStart[st->uList[t] + 1] - st->mStart[st->uList[t]]);
  if (work > (uint64_t)AD_WORK_PER_SLOT * nFine) goto fail; /* rc is LIFT_ERR_TOPOLOGY here */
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
  free(cf), free(cp), free(acc), free(at), free(dsw);
  ad_free(st);
  return rc;
}

/* xh[u] = R_8(2^15 m[u] - sum M[u] m) (Q6) of coarse vertex u, per axis, from the coarse values in xyz[0, 3 nv).
 * Bounds: |m| < 2^31 and M's Q14 weights sum to at most 2^15 (prepare checks), so the sum is below 2^47 and
 * |xh| < 2^39. */
static inline void ad_estimate(const ad_State *st, uint32_t u, const int32_t *xyz, int64_t *xh) {
  int64_t s0 = (int64_t)xyz[3 * (size_t)u] * 32768, s1 = (int64_t)xyz[3 * (size_t)u + 1] * 32768,
          s2 = (int64_t)xyz[3 * (size_t)u + 2] * 32768;
  for (uint32_t t = st->mStart[u]; t < st->mStart[u + 1]; t++) {
    const int32_t *x = xyz + 3 * (size_t)st->mSrc[t];
    const int64_t w = st->mW[t];
    s0 -= w * x[0], s1 -= w * x[1], s2 -= w * x[2];
  }
  xh[0] = lift_roundShift(s0, 8), xh[1] = lift_roundShift(s1, 8), xh[2] = lift_roundShift(s2, 8);
}

/* Predictions P (Q12) of v's k corners, per axis: P_j = R_8(sum of corner j's Q14 Doo-Sabin weights times xh).
 * xhAll: every coarse vertex's xh (NULL: computed here for v's face vertices, into scratch). The Q14 Doo-Sabin
 * weights sum to 2^14 + 32 at most, so |P| < 2^46 and the chain below (i <= 2^10) stays under 2^58. */
static void ad_predict(const ad_State *st, const lift_Level *lv, uint32_t v, const int32_t *xyz, const int64_t *xhAll,
                       int64_t *scratch, int64_t *p) {
  const uint32_t u0 = st->uStart[v], nu = st->uStart[v + 1] - u0;
  if (!xhAll)
    for (uint32_t q = 0; q < nu; q++) ad_estimate(st, st->uList[u0 + q], xyz, scratch + 3 * q);
  const uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
  for (uint32_t j = 0; j < k; j++) {
    int64_t s0 = 0, s1 = 0, s2 = 0;
    for (uint32_t t = st->cStart[a + j]; t < st->cStart[a + j + 1]; t++) {
      const int64_t *x = xhAll ? xhAll + 3 * (size_t)st->uList[u0 + st->cPos[t]] : scratch + 3 * (size_t)st->cPos[t];
      const int64_t w = st->cW[t];
      s0 += w * x[0], s1 += w * x[1], s2 += w * x[2];
    }
    p[3 * j] = lift_roundShift(s0, 8), p[3 * j + 1] = lift_roundShift(s1, 8), p[3 * j + 2] = lift_roundShift(s2, 8);
  }
}

/* Predicted differences of the mean chain: pd_i = R((i P_i - sum_{j<i} P_j) / (i 2^12)), per axis. */
static inline int64_t ad_predDiff(const int64_t *p, uint32_t i, int c, int64_t *prefix) {
  int64_t pd = ad_roundDiv((int64_t)i * p[3 * i + c] - prefix[c], (int64_t)i << 12);
  prefix[c] += p[3 * i + c];
  return pd;
}

/* The predicted chain differences pd_i of every vertex's detail corners, from the coarse slots of xyz: with dst,
 * dst[corner] += sign * pd_i (synthesis and analysis; returns nonzero on int32 overflow); without, for the
 * corners in [from, to), pred = pd_i and frac = the offset of its rounding R(a / D), D = i 2^12, in units of
 * 2^-16 of one step: floor((a - D pd_i) 2^16 / D) in [-2^15, 2^15) (lift_predictRange). */
static int ad_prediction(const ad_State *st, const lift_Level *lv, const int32_t *xyz, int32_t *dst, int sign,
                         uint32_t from, uint32_t to, int64_t *pred, int32_t *frac) {
  int ovf = 0;
  int64_t xh[3 * AD_MAX_FACEVERTS], p[3 * LIFT_MAX_ROW];
  /* each xh serves the corners of about 9 vertices: estimate it once (the same values as per vertex, which is
   * the fallback if there is no memory for the table) */
  int64_t *xhAll = malloc(3 * (size_t)lv->nv * sizeof *xhAll + 1);
  for (uint32_t u = 0; xhAll && u < lv->nv; u++) ad_estimate(st, u, xyz, xhAll + 3 * (size_t)u);
  for (uint32_t v = 0; v < lv->nv; v++) {
    const uint32_t *cs = lv->vertCorners.idx + lv->vertCorners.start[v];
    uint32_t k = lv->vertCorners.start[v + 1] - lv->vertCorners.start[v];
    ad_predict(st, lv, v, xyz, xhAll, xh, p);
    int64_t prefix[3] = {p[0], p[1], p[2]};
    for (uint32_t i = 1; i < k; i++)
      for (int c = 0; c < 3; c++) {
        const int64_t a = (int64_t)i * p[3 * i + c] - prefix[c], d = (int64_t)i << 12, pd = ad_predDiff(p, i, c, prefix);
        if (dst) {
          dst[3 * (size_t)cs[i] + c] = lift_store(dst[3 * (size_t)cs[i] + c] + sign * pd, &ovf);
        } else if (cs[i] >= from && cs[i] < to) {
          const size_t o = 3 * (size_t)(cs[i] - from) + c;
          pred[o] = pd;
          frac[o] = (int32_t)lift_floorDiv((a - d * pd) * 65536, d);
        }
      }
  }
  free(xhAll);
  return ovf;
}

static int ad_predictRange(const void *state, const lift_Level *lv, const int32_t *xyz, uint32_t from, uint32_t to,
                           int64_t *pred, int32_t *frac) {
  if (from < lv->nv || to > lv->nFine || from > to) return LIFT_ERR_PARAM;
  if (from < to) ad_prediction(state, lv, xyz, NULL, 0, from, to, pred, frac);
  return LIFT_OK;
}

static int ad_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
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
  return ad_prediction(state, lv, xyz, xyz, -1, 0, 0, NULL, NULL);
}

/* Synthesis pass 2 (SCHEMES.md 9.2): the mean chain back to corners. */
static void ad_unchain(const lift_Level *lv, int32_t *xyz) {
  int ovf = 0; /* a valid stream never overflows; a corrupt one wraps (lift_store) */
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

static void ad_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  ad_prediction(state, lv, xyz, xyz, 1, 0, 0, NULL, NULL);
  ad_unchain(lv, xyz);
}

static void ad_invPredicted(const void *state, const lift_Level *lv, int32_t *xyz, const int64_t *pred) {
  int ovf = 0;
  (void)state;
  for (size_t i = 3 * (size_t)lv->nv; i < 3 * (size_t)lv->nFine; i++) xyz[i] = lift_store(xyz[i] + pred[i - 3 * (size_t)lv->nv], &ovf);
  ad_unchain(lv, xyz);
}

/* Zero details in floating point: corner j = m[v] + P_j - mean(P) (the corners' mean stays m[v]). The other
 * corners first (they read only coarse slots), then the designated one, from the mean. */
static void ad_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const ad_State *st = state;
  double xh[3 * AD_MAX_FACEVERTS];
  for (uint32_t v = 0; v < lv->nv; v++) {
    const uint32_t u0 = st->uStart[v], nu = st->uStart[v + 1] - u0;
    for (uint32_t q = 0; q < nu; q++) {
      const uint32_t u = st->uList[u0 + q];
      for (int c = 0; c < 3; c++) {
        double s = 2.0 * pos[3 * (size_t)u + c];
        for (uint32_t t = st->mStart[u]; t < st->mStart[u + 1]; t++) s -= st->mW[t] / 16384.0 * pos[3 * (size_t)st->mSrc[t] + c];
        xh[3 * q + c] = s;
      }
    }
    const uint32_t a = lv->vertCorners.start[v], k = lv->vertCorners.start[v + 1] - a;
    double mean[3] = {0, 0, 0};
    for (int pass = 0; pass < 2; pass++)
      for (uint32_t j = 0; j < k; j++)
        for (int c = 0; c < 3; c++) {
          double p = 0;
          for (uint32_t t = st->cStart[a + j]; t < st->cStart[a + j + 1]; t++) p += st->cW[t] / 16384.0 * xh[3 * st->cPos[t] + c];
          if (!pass) mean[c] += p / (double)k;
          else if (j > 0) pos[3 * (size_t)lv->vertCorners.idx[a + j] + c] = pos[3 * (size_t)v + c] + p - mean[c];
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
                                           ad_free, ad_fwd, ad_inv, ad_refineZero, ad_predictRange, ad_invPredicted, NULL};
