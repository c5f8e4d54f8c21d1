/* lift_plan.c -- plans (per-level scheme state + scales) and the dispatch of lift.h through the
 * per-scheme ops tables of lift_impl.h. */
#include <float.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "lift_impl.h"

/* Plan-time weights are computed in double and must round identically on every decoder: no excess
 * precision (x87) allowed. The Makefile also passes -ffp-contract=off (no fused multiply-add). */
_Static_assert(FLT_EVAL_METHOD == 0, "sublift needs IEEE double evaluation without excess precision");

/* Indexed by lift_Scheme; NULL = not implemented (planCreate fails with LIFT_ERR_PARAM). */
static const lift_SchemeOps *const k_ops[LIFT_SCHEME_COUNT] = {
  [LIFT_LINEAR] = &lift_opsLinear,
  [LIFT_CUBIC] = &lift_opsCubic,
  [LIFT_QUINTIC] = &lift_opsQuintic,
  [LIFT_LOOP] = &lift_opsLoop,
  [LIFT_CATMULL_CLARK] = &lift_opsCatmullClark,
  [LIFT_DOO_SABIN] = &lift_opsDooSabin,
  [LIFT_INTERP_QUAD] = &lift_opsInterpQuad,
  [LIFT_INTERP_TRI] = &lift_opsInterpTri,
  [LIFT_INTERP_DUAL] = &lift_opsInterpDual,
};

static const char *const k_names[LIFT_SCHEME_COUNT] = {
  [LIFT_LINEAR] = "linear", [LIFT_CUBIC] = "cubic", [LIFT_QUINTIC] = "quintic", [LIFT_LOOP] = "loop",
  [LIFT_CATMULL_CLARK] = "catmull-clark", [LIFT_DOO_SABIN] = "doo-sabin",
  [LIFT_INTERP_QUAD] = "interp-quad", [LIFT_INTERP_TRI] = "interp-tri", [LIFT_INTERP_DUAL] = "interp-dual",
};
static const int k_topos[LIFT_SCHEME_COUNT] = {
  [LIFT_LINEAR] = LIFT_TOPO_QUAD, [LIFT_CUBIC] = LIFT_TOPO_QUAD, [LIFT_QUINTIC] = LIFT_TOPO_QUAD,
  [LIFT_LOOP] = LIFT_TOPO_TRI, [LIFT_CATMULL_CLARK] = LIFT_TOPO_QUAD, [LIFT_DOO_SABIN] = LIFT_TOPO_DUAL,
  [LIFT_INTERP_QUAD] = LIFT_TOPO_QUAD, [LIFT_INTERP_TRI] = LIFT_TOPO_TRI, [LIFT_INTERP_DUAL] = LIFT_TOPO_DUAL,
};

struct lift_Plan {
  int levels;
  lift_Level *lev;              /* shallow copies: the hierarchy's arrays must outlive the plan */
  const lift_SchemeOps **ops;   /* per step */
  void **state;                 /* per step */
  double **scale;               /* scale[k]: nVerts(k) scales of level k's slots, k < levels */
  atomic_int *status;           /* per step: LIFT_OK, PENDING (not finished yet) or finish's error */
  atomic_int cancel;            /* lift_planCancel: finishing callers stop taking work             */
  lift_Pool *pool;              /* the scale arrays' (lift_planCreateDeferred), or NULL            */
};
enum { PENDING = 1 };

const char *lift_schemeName(lift_Scheme s) {
  return (s > 0 && s < LIFT_SCHEME_COUNT) ? k_names[s] : NULL;
}
int lift_schemeTopology(lift_Scheme s) { return (s > 0 && s < LIFT_SCHEME_COUNT) ? k_topos[s] : 0; }

void lift_planFree(lift_Plan *p) {
  if (!p) return;
  for (int k = 0; k < p->levels; k++) {
    if (p->state && p->state[k] && p->ops[k]) p->ops[k]->freeState(p->state[k]);
    if (p->scale && p->scale[k]) /* then lev[k] is set: it was copied first */
      lift_poolRelease(p->pool, p->scale[k], (size_t)p->lev[k].nv + 1, sizeof(double));
  }
  free(p->lev);
  free(p->ops);
  free(p->state);
  free(p->scale);
  free(p->status);
  free(p);
}

/* finish() of step k, with the scales prepare saw (the finest level's are all 1: NULL). */
static int finishStep(lift_Plan *p, int k) {
  int st = atomic_load(&p->status[k]);
  if (st != PENDING) return st;
  int complete = 0;
  int rc = p->ops[k]->finish(p->state[k], &p->lev[k], k + 1 < p->levels ? p->scale[k + 1] : NULL, p->scale[k],
                             &p->cancel, &complete);
  if (!complete) return rc == LIFT_OK ? LIFT_BUSY : rc;
  atomic_store(&p->status[k], rc);
  return rc;
}

static int planBuild(lift_Plan **out, const lift_Level *lev, int levels, const lift_Scheme *schemes, int deferred,
                     lift_Pool *pool) {
  if (!out) return LIFT_ERR_PARAM;
  *out = NULL;
  if (levels < 0 || levels > 30 || (levels > 0 && (!lev || !schemes))) return LIFT_ERR_PARAM;
  for (int k = 0; k < levels; k++) {
    lift_Scheme s = schemes[k];
    if (s <= 0 || s >= LIFT_SCHEME_COUNT || !k_ops[s]) return LIFT_ERR_PARAM;
    if ((int)lev[k].topo != k_topos[s]) return LIFT_ERR_TOPOLOGY;
    if (lev[k].nFine < lev[k].nv || (k + 1 < levels && lev[k + 1].nv != lev[k].nFine))
      return LIFT_ERR_TOPOLOGY;
  }
  lift_Plan *p = calloc(1, sizeof *p);
  if (!p) return LIFT_ERR_MEMORY;
  p->levels = levels;
  p->pool = pool;
  atomic_init(&p->cancel, 0);
  size_t n = levels > 0 ? (size_t)levels : 1;
  p->lev = calloc(n, sizeof *p->lev);
  p->ops = calloc(n, sizeof *p->ops);
  p->state = calloc(n, sizeof *p->state);
  p->scale = calloc(n, sizeof *p->scale);
  p->status = calloc(n, sizeof *p->status);
  const size_t nSig = levels > 0 ? lev[levels - 1].nFine : 0;
  double *sig = levels > 0 ? lift_poolAlloc(pool, nSig, sizeof *sig) : NULL;
  int rc = (!p->lev || !p->ops || !p->state || !p->scale || !p->status || (levels > 0 && !sig)) ? LIFT_ERR_MEMORY
                                                                                                : LIFT_OK;
  if (rc == LIFT_OK && levels > 0) {
    for (uint32_t i = 0; i < lev[levels - 1].nFine; i++) sig[i] = 1.0;
    /* scales run finest to coarsest: step k sees the scales step k+1 left on level k+1's slots */
    for (int k = levels - 1; k >= 0 && rc == LIFT_OK; k--) {
      p->lev[k] = lev[k];
      p->ops[k] = k_ops[schemes[k]];
      p->scale[k] = lift_poolAlloc(pool, (size_t)lev[k].nv + 1, sizeof(double));
      if (!p->scale[k]) { rc = LIFT_ERR_MEMORY; break; }
      rc = p->ops[k]->prepare(&p->state[k], &lev[k], sig, p->scale[k]);
      if (rc != LIFT_OK) break;
      memcpy(sig, p->scale[k], (size_t)lev[k].nv * sizeof *sig);
      atomic_init(&p->status[k], p->ops[k]->finish ? PENDING : LIFT_OK);
      if (!deferred) rc = finishStep(p, k);
    }
  }
  lift_poolRelease(pool, sig, nSig, sizeof *sig);
  if (rc != LIFT_OK) { lift_planFree(p); return rc; }
  *out = p;
  return LIFT_OK;
}

int lift_planCreate(lift_Plan **out, const lift_Level *lev, int levels, const lift_Scheme *schemes) {
  return planBuild(out, lev, levels, schemes, 0, NULL);
}
int lift_planCreateDeferred(lift_Plan **out, const lift_Level *lev, int levels, const lift_Scheme *schemes,
                            lift_Pool *pool) {
  return planBuild(out, lev, levels, schemes, 1, pool);
}
void lift_planCancel(lift_Plan *p) {
  if (p) atomic_store(&p->cancel, 1);
}
int lift_planStatus(const lift_Plan *p, int k) {
  if (!p || k < 0 || k >= p->levels) return LIFT_ERR_PARAM;
  int st = atomic_load(&p->status[k]);
  return st == PENDING ? LIFT_BUSY : st;
}
int lift_planFinish(lift_Plan *p, int k) {
  if (!p || k < 0 || k >= p->levels) return LIFT_ERR_PARAM;
  return finishStep(p, k);
}

static uint32_t nVerts(const lift_Plan *p, int k) {
  return k < p->levels ? p->lev[k].nv : (p->levels > 0 ? p->lev[p->levels - 1].nFine : 0);
}

int lift_analyzeStep(const lift_Plan *p, int k, int32_t *xyz) {
  if (!p || k < 0 || k >= p->levels || atomic_load(&p->status[k]) != LIFT_OK) return LIFT_ERR_PARAM;
  return p->ops[k]->fwd(p->state[k], &p->lev[k], xyz) ? LIFT_ERR_RANGE : LIFT_OK;
}
void lift_synthesizeStep(const lift_Plan *p, int k, int32_t *xyz) {
  if (!p || k < 0 || k >= p->levels || atomic_load(&p->status[k]) != LIFT_OK) return; /* caller's bug: not finished */
  p->ops[k]->inv(p->state[k], &p->lev[k], xyz);
}

int lift_predictRange(const lift_Plan *p, int k, const int32_t *xyz, uint32_t from, uint32_t to, int64_t *pred,
                      int32_t *frac) {
  if (!p || k < 0 || k >= p->levels || !p->ops[k]->predict) return LIFT_ERR_PARAM;
  return p->ops[k]->predict(p->state[k], &p->lev[k], xyz, from, to, pred, frac);
}

int lift_synthesizeStepPredicted(const lift_Plan *p, int k, int32_t *xyz, const int64_t *pred) {
  if (!p || k < 0 || k >= p->levels || !p->ops[k]->invPredicted) return LIFT_ERR_PARAM;
  p->ops[k]->invPredicted(p->state[k], &p->lev[k], xyz, pred);
  return LIFT_OK;
}

int lift_checkRange(const int32_t *xyz, size_t slots) {
  for (size_t i = 0; i < 3 * slots; i++)
    if (xyz[i] > LIFT_MAX_COORD || xyz[i] < -LIFT_MAX_COORD) return LIFT_ERR_RANGE;
  return LIFT_OK;
}

int lift_analyze(const lift_Plan *p, int32_t *xyz) {
  if (!p) return LIFT_ERR_PARAM;
  if (lift_checkRange(xyz, nVerts(p, p->levels)) != LIFT_OK) return LIFT_ERR_RANGE;
  for (int k = p->levels - 1; k >= 0; k--) {
    int rc = lift_analyzeStep(p, k, xyz);
    if (rc != LIFT_OK) return rc;
  }
  return LIFT_OK;
}

void lift_synthesize(const lift_Plan *p, int32_t *xyz, int upto) {
  if (!p) return;
  if (upto > p->levels) upto = p->levels;
  for (int k = 0; k < upto; k++) lift_synthesizeStep(p, k, xyz);
}

void lift_levelScale(const lift_Plan *p, int k, double *scaleOut) {
  if (!p || k < 0 || k > p->levels) return;
  uint32_t n = nVerts(p, k);
  if (k == p->levels) {
    for (uint32_t i = 0; i < n; i++) scaleOut[i] = 1.0;
  } else {
    memcpy(scaleOut, p->scale[k], (size_t)n * sizeof *scaleOut);
  }
}

void lift_preview(const lift_Plan *p, int k, const int32_t *xyz, double *out) {
  if (!p || k < 0 || k > p->levels) return;
  uint32_t n = nVerts(p, k);
  for (uint32_t i = 0; i < n; i++) {
    double s = k == p->levels ? 1.0 : p->scale[k][i];
    for (int c = 0; c < 3; c++) out[3 * i + c] = (double)xyz[3 * i + c] / s;
  }
}

void lift_refineZero(const lift_Plan *p, int k, double *pos) {
  if (!p || k < 0 || k >= p->levels) return;
  p->ops[k]->refineZero(p->state[k], &p->lev[k], pos);
}

/* ---- deterministic cos(2*pi*j/n) ------------------------------------------------------------------ */
/* cos(2*pi/n), n = 3..32: correctly rounded doubles (computed with 40-digit mpmath). */
static const double k_cos2pi[33] = {
  [3] = -0.5, [4] = 0.0, [5] = 0.30901699437494745, [6] = 0.5, [7] = 0.6234898018587335,
  [8] = 0.7071067811865476, [9] = 0.766044443118978, [10] = 0.8090169943749475, [11] = 0.8412535328311812,
  [12] = 0.8660254037844386, [13] = 0.8854560256532099, [14] = 0.9009688679024191,
  [15] = 0.9135454576426009, [16] = 0.9238795325112867, [17] = 0.9324722294043558,
  [18] = 0.9396926207859084, [19] = 0.9458172417006346, [20] = 0.9510565162951535,
  [21] = 0.9555728057861407, [22] = 0.9594929736144974, [23] = 0.9629172873477992,
  [24] = 0.9659258262890683, [25] = 0.9685831611286311, [26] = 0.970941817426052,
  [27] = 0.9730448705798238, [28] = 0.9749279121818236, [29] = 0.9766205557100867,
  [30] = 0.9781476007338057, [31] = 0.9795299412524945, [32] = 0.9807852804032304,
};

/* Taylor series on |x| <= pi/4: the first omitted terms are below 1e-22, far under half an ulp. */
static double cosSeries(double x) {
  double x2 = x * x, t = 1.0, s = 1.0;
  for (int i = 1; i <= 11; i++) { t = -t * x2 / (double)((2 * i - 1) * (2 * i)); s += t; }
  return s;
}
static double sinSeries(double x) {
  double x2 = x * x, t = x, s = x;
  for (int i = 1; i <= 11; i++) { t = -t * x2 / (double)((2 * i) * (2 * i + 1)); s += t; }
  return s;
}

double lift_cos2pi(uint32_t j, uint32_t n) {
  if (n == 0) return 1.0;
  j %= n;
  if (j == 1 && n >= 3 && n <= 32) return k_cos2pi[n];
  /* angle = 2*pi*j/n = (pi/4) * r with r = 8j/n in [0, 8): reduce to an octant exactly in integers */
  uint64_t num = 8 * (uint64_t)j;           /* r = num / n */
  uint32_t oct = (uint32_t)(num / n);
  uint64_t rem = num - (uint64_t)oct * n;   /* fractional part rem/n of r */
  const double quarterPi = 0.78539816339744831; /* pi/4 */
  double f = (double)rem / (double)n;       /* in [0, 1) */
  /* within the octant: odd octants measure from the upper end, so the argument stays in [0, pi/4] */
  double a = (oct & 1) ? quarterPi * (1.0 - f) : quarterPi * f;
  double c = cosSeries(a), s = sinSeries(a);
  switch (oct) {
  case 0: return c;       /* angle = a                */
  case 1: return s;       /* angle = pi/2 - a         */
  case 2: return -s;      /* angle = pi/2 + a         */
  case 3: return -c;      /* angle = pi - a           */
  case 4: return -c;      /* angle = pi + a           */
  case 5: return -s;      /* angle = 3pi/2 - a        */
  case 6: return s;       /* angle = 3pi/2 + a        */
  default: return c;      /* angle = 2pi - a          */
  }
}
