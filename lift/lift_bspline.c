/* lift_bspline.c -- Bertram's generalized B-spline wavelets (linear, cubic, quintic) on the quad split,
 * integer form of MATH.md section 2: every 2D lift is two rounded sub-steps, v (or f) first, then e;
 * the last s-lift is divided so that every b = 1 and each level is a bijection on integers. */
#include <stdlib.h>
#include "lift_impl.h"

/* One rounded sub-step: t += floor(1/2 + (pX*mean(X) + pY*mean(Y)) / d) over the neighbour rows of t.
 * kind V: t = v, X = f_v, Y = e_v;  F: t = f, X = v_f, Y = e_f;
 *      G: t = e, X = f_e (pY = 0);   H: t = e, X = v_e (pY = 0). */
typedef struct { char kind; int pX, pY, d; } bs_Sub;
/* One normalized 2D lift for the float zero-detail synthesis: 's' or 'w' with parameters (a, b). */
typedef struct { char kind; double a, b; } bs_Lift;

typedef struct {
  int nSub, nLift;
  bs_Sub sub[8];
  bs_Lift lift[4];
} bs_Scheme;

static const bs_Scheme k_linear = {
  4, 2,
  {{'F', 1, -2, 1}, {'H', -1, 0, 1}, {'V', 1, 4, 4}, {'G', 1, 0, 2}},
  {{'w', -0.5, 1}, {'s', 0.25, 1}},
};
/* MATH.md exact forms: (2nf ne + ne Sf - 4 nf Se) div (4 nf ne), (k - Sf) div 2k, ... */
static const bs_Scheme k_cubic = {
  6, 3,
  {{'V', 1, -4, 4}, {'G', -1, 0, 2}, {'F', 4, -4, 1}, {'H', -2, 0, 1}, {'V', 9, 48, 64}, {'G', 3, 0, 8}},
  {{'s', -0.25, 1}, {'w', -1, 1}, {'s', 0.375, 2}},
};
/* w(-1/6,1) s(-9/16,1) w(-4/3,1) s(5/32,1): s(a,b) -> V(4a^2, 4ab), G(2a); w(a,b) -> F(4a^2, 4ab), H(2a) */
static const bs_Scheme k_quintic = {
  8, 4,
  {{'F', 1, -6, 9}, {'H', -1, 0, 3}, {'V', 81, -144, 64}, {'G', -9, 0, 8},
   {'F', 64, -48, 9}, {'H', -8, 0, 3}, {'V', 25, 160, 256}, {'G', 5, 0, 16}},
  {{'w', -1.0 / 6, 1}, {'s', -9.0 / 16, 1}, {'w', -4.0 / 3, 1}, {'s', 0.625, 4}},
};

/* Bounds: |pX|,|pY| <= 160, d <= 256, rows <= LIFT_MAX_ROW = 2^10, |xyz| < 2^31, so each product
 * 2*p*nY*SX < 2^8.33 * 2^10 * 2^41 and the numerator stays below 2^61. */
/* floor(a / den) for |a| < 2^61 (the bound above). Fast path, exact: when den = 2^shift (regular rows
 * of the linear and cubic schemes), 2^62 is a multiple of den, so floor(a / den) =
 * floor((a + 2^62) / den) - 2^62 / den, and a + 2^62 is non-negative: an unsigned shift. The divisor
 * repeats from row to row, so its shift is kept with it (shift < 0: not a power of two). */
typedef struct { int64_t den; int shift; } bs_Div;
static inline int64_t bs_floorDiv(bs_Div *c, int64_t a, int64_t den) {
  if (den != c->den) {
    c->den = den, c->shift = -1;
    if ((den & (den - 1)) == 0)
      for (c->shift = 0; ((int64_t)1 << c->shift) < den; c->shift++) {}
  }
  if (c->shift < 0) return lift_floorDiv(a, den);
  return (int64_t)(((uint64_t)a + ((uint64_t)1 << 62)) >> c->shift) - ((int64_t)1 << (62 - c->shift));
}

/* One row's rounded term floor(1/2 + (pX*SX/nX + pY*SY/nY) / d) for the three coordinates, as
 * floor((d nX nY + 2 pX nY SX + 2 pY nX SY) / (2 d nX nY)), added to t with the given sign. */
static inline void bs_add2(int32_t *t, const int64_t *sx, int64_t nx, const int64_t *sy, int64_t ny, const bs_Sub *s,
                           int sign, bs_Div *dc, int *ovf) {
  const int64_t base = (int64_t)s->d * nx * ny, cx = 2 * s->pX * ny, cy = 2 * s->pY * nx, den = 2 * base;
  for (int c = 0; c < 3; c++)
    t[c] = lift_store(t[c] + sign * bs_floorDiv(dc, base + cx * sx[c] + cy * sy[c], den), ovf);
}
static inline void bs_sum3(int64_t *acc, const int32_t *p) { acc[0] += p[0], acc[1] += p[1], acc[2] += p[2]; }

/* Applies one sub-step with sign +1 (analysis) or -1 (synthesis); returns the overflow flag.
 * Each row is gathered once for all three coordinates. */
static int bs_apply(const lift_Level *lv, const bs_Sub *s, int sign, int32_t *xyz) {
  int ovf = 0;
  const uint32_t nv = lv->nv, ne = lv->ne, nf = lv->nf;
  bs_Div dc = {0, -1};
  switch (s->kind) {
  case 'V':
    for (uint32_t v = 0; v < nv; v++) {
      const uint32_t f0 = lv->vertFaces.start[v], f1 = lv->vertFaces.start[v + 1];
      const uint32_t e0 = lv->vertEdges.start[v], e1 = lv->vertEdges.start[v + 1];
      if (f1 == f0 || e1 == e0) continue; /* isolated vertex: nothing to average */
      int64_t sx[3] = {0, 0, 0}, sy[3] = {0, 0, 0};
      for (uint32_t j = f0; j < f1; j++) bs_sum3(sx, xyz + 3 * (size_t)lv->vertFaces.idx[j]);
      for (uint32_t j = e0; j < e1; j++) bs_sum3(sy, xyz + 3 * (size_t)lv->vertEdges.idx[j]);
      bs_add2(xyz + 3 * (size_t)v, sx, f1 - f0, sy, e1 - e0, s, sign, &dc, &ovf);
    }
    break;
  case 'F':
    for (uint32_t f = 0; f < nf; f++) {
      const uint32_t a = lv->faceVerts.start[f], b = lv->faceVerts.start[f + 1];
      const uint32_t ea = lv->faceEdges.start[f];
      const uint32_t n = b - a;
      int64_t sx[3] = {0, 0, 0}, sy[3] = {0, 0, 0};
      for (uint32_t j = 0; j < n; j++) {
        bs_sum3(sx, xyz + 3 * (size_t)lv->faceVerts.idx[a + j]);
        bs_sum3(sy, xyz + 3 * (size_t)lv->faceEdges.idx[ea + j]);
      }
      bs_add2(xyz + 3 * ((size_t)nv + ne + f), sx, n, sy, n, s, sign, &dc, &ovf);
    }
    break;
  default: { /* 'G': e from its 1..2 faces; 'H': e from its 2 endpoints: floor((d k + 2 pX SX) / (2 d k)) */
    const uint32_t *nb = s->kind == 'G' ? lv->edgeFaces : lv->edgeVerts;
    for (uint32_t e = 0; e < ne; e++) {
      const uint32_t a = nb[2 * e], b = nb[2 * e + 1];
      const int64_t k = (a != LIFT_NONE) + (b != LIFT_NONE);
      if (!k) continue;
      int64_t sx[3] = {0, 0, 0};
      if (a != LIFT_NONE) bs_sum3(sx, xyz + 3 * (size_t)a);
      if (b != LIFT_NONE) bs_sum3(sx, xyz + 3 * (size_t)b);
      const int64_t base = (int64_t)s->d * k, cx = 2 * (int64_t)s->pX, den = 2 * base;
      int32_t *t = xyz + 3 * ((size_t)nv + e);
      for (int c = 0; c < 3; c++) t[c] = lift_store(t[c] + sign * bs_floorDiv(&dc, base + cx * sx[c], den), &ovf);
    }
  } break;
  }
  return ovf;
}

static int bs_fwd(const bs_Scheme *sc, const lift_Level *lv, int32_t *xyz) {
  int ovf = 0;
  for (int i = 0; i < sc->nSub; i++) ovf |= bs_apply(lv, &sc->sub[i], +1, xyz);
  return ovf;
}
static void bs_inv(const bs_Scheme *sc, const lift_Level *lv, int32_t *xyz) {
  for (int i = sc->nSub - 1; i >= 0; i--) (void)bs_apply(lv, &sc->sub[i], -1, xyz);
}

/* ---- float zero-detail synthesis (normalized lifts, inverted in reverse order, e first) ---------- */
static double meanRow(const double *pos, const lift_Csr *r, uint32_t row, int c) {
  const uint32_t a = r->start[row], b = r->start[row + 1];
  double s = 0;
  for (uint32_t j = a; j < b; j++) s += pos[3 * (size_t)r->idx[j] + c];
  return b > a ? s / (double)(b - a) : 0.0;
}
static double meanPair(const double *pos, const uint32_t *p, int c) {
  double s = 0;
  int k = 0;
  for (int i = 0; i < 2; i++)
    if (p[i] != LIFT_NONE) { s += pos[3 * (size_t)p[i] + c]; k++; }
  return k ? s / k : 0.0;
}

static void bs_refineZero(const bs_Scheme *sc, const lift_Level *lv, double *pos) {
  const uint32_t nv = lv->nv, ne = lv->ne, nf = lv->nf;
  for (size_t i = 3 * (size_t)nv; i < 3 * (size_t)lv->nFine; i++) pos[i] = 0.0;
  for (int i = sc->nLift - 1; i >= 0; i--) {
    const double a = sc->lift[i].a, b = sc->lift[i].b;
    const uint32_t *eNb = sc->lift[i].kind == 's' ? lv->edgeFaces : lv->edgeVerts;
    for (uint32_t e = 0; e < ne; e++)
      for (int c = 0; c < 3; c++) {
        double *t = &pos[3 * ((size_t)nv + e) + c];
        *t = (*t - 2 * a * meanPair(pos, &eNb[2 * e], c)) / b;
      }
    if (sc->lift[i].kind == 's') {
      for (uint32_t v = 0; v < nv; v++)
        for (int c = 0; c < 3; c++) {
          double *t = &pos[3 * (size_t)v + c];
          *t = (*t - 4 * a * a * meanRow(pos, &lv->vertFaces, v, c) - 4 * a * b * meanRow(pos, &lv->vertEdges, v, c)) /
               (b * b);
        }
    } else {
      for (uint32_t f = 0; f < nf; f++)
        for (int c = 0; c < 3; c++) {
          double *t = &pos[3 * ((size_t)nv + ne + f) + c];
          *t = (*t - 4 * a * a * meanRow(pos, &lv->faceVerts, f, c) - 4 * a * b * meanRow(pos, &lv->faceEdges, f, c)) /
               (b * b);
        }
    }
  }
}

/* ---- ops ------------------------------------------------------------------------------------------ */
static int rowsOk(const lift_Csr *r) {
  for (uint32_t i = 0; i < r->rows; i++)
    if (r->start[i + 1] - r->start[i] > LIFT_MAX_ROW) return 0;
  return 1;
}

/* Connectivity checks only; the state is the static scheme table. Each level scales coarse values by
 * `scale` (measured on smooth data, MATH.md section 2 preview rule): the unhalved linear scheme keeps
 * them (1), the halved cubic quarters them, the quintic, halved twice, divides them by 16. */
static int bs_prepare(double scale, void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse) {
  *state = NULL;
  if (lv->topo != LIFT_TOPO_QUAD || lv->nFine != lv->nv + lv->ne + lv->nf) return LIFT_ERR_TOPOLOGY;
  if (!rowsOk(&lv->vertFaces) || !rowsOk(&lv->vertEdges) || !rowsOk(&lv->faceVerts)) return LIFT_ERR_TOPOLOGY;
  for (uint32_t v = 0; v < lv->nv; v++) sigmaCoarse[v] = sigmaFine[v] * scale;
  return LIFT_OK;
}
static void bs_free(void *state) { (void)state; }

#define BS_OPS(NAME, ID, LABEL, SCHEME, SCALE)                                                             \
  static int NAME##Prep(void **st, const lift_Level *lv, double *sf, double *sc) { return bs_prepare(SCALE, st, lv, sf, sc); } \
  static int NAME##Fwd(const void *st, const lift_Level *lv, int32_t *xyz) { return bs_fwd(&SCHEME, lv, xyz); } \
  static void NAME##Inv(const void *st, const lift_Level *lv, int32_t *xyz) { bs_inv(&SCHEME, lv, xyz); }       \
  static void NAME##Zero(const void *st, const lift_Level *lv, double *pos) { bs_refineZero(&SCHEME, lv, pos); } \
  const lift_SchemeOps lift_ops##NAME = {ID, LIFT_TOPO_QUAD, LABEL, NAME##Prep, bs_free, NAME##Fwd, NAME##Inv, NAME##Zero, NULL, NULL, NULL};

BS_OPS(Linear, LIFT_LINEAR, "linear", k_linear, 1.0)
BS_OPS(Cubic, LIFT_CUBIC, "cubic", k_cubic, 0.25)
BS_OPS(Quintic, LIFT_QUINTIC, "quintic", k_quintic, 0.0625)
