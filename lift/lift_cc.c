/* lift_cc.c -- Catmull-Clark integer lifting wavelets (MATH.md §4), quad-split topology.
 *
 * Synthesis of one step, in true units (analysis runs it backwards, subtracting the same terms):
 *   F  f = d_f + avg(corners of f)
 *   E  e = d_e + (v0 + v1)/4 + (f1 + f2)/4          boundary edge: e = d_e + (v0 + v1)/2
 *   V  v <- c*v + p*sum(e around v) + q*sum(f around v)
 * Interior vertex of valence n >= 4: c = (n-3)/n, p = 4/n^2, q = -1/n^2 (exactly Catmull-Clark).
 * Valence <= 3: the averaging rule v' = v/2 + avg(ring)/4 + avg(faces)/4, c = 1/4, p = 1/n,
 * q = -1/(4n) (CC's own rule has c = 0 at n = 3: not invertible).
 * Boundary vertex: v' = (6v + vl + vr)/8 = v/2 + (el + er)/4 over its two boundary edge points,
 * c = 1/2. The scaling by c is not applied (scale tracking, MATH.md R3): the coarse slot's scale is
 * c*sigma_v, and every lift is done in stored units with fixed-point weights w*(sigma_t/sigma_u).
 * Update step U (synthesis starts with v += sum w*d over nearby face and edge details, analysis ends
 * by subtracting it) with the regular-case weights of MATH.md, damped by (4/n)^2 at valence n > 4.
 * It turns the analysis low-pass from "un-subdivision" into a smoothing one. Measured worst-case
 * gain from input to any coefficient (row L1 norm of the map): without U 67..89, with U undamped
 * 9.7 at valences 3/4 but 546 at valence 12, damped <= 42 for valences 3..12 (so |x| <= 2^24 stays
 * under 2^30). It halves the base's deviation on quantized CC surfaces and costs ~0.03 bits/vertex
 * on noise-free smooth data (python reference: -0.2 bits/vertex with input noise). Analysis still
 * reports int32 overflow (fwd returns nonzero), it cannot wrap silently. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lift_impl.h"

#define CC_FRAC 20 /* fixed-point fraction bits of every weight */
/* A row's sum of |weights| (fixed point) times the int32 range must fit int64 with room for the
 * rounding offset: sum |w| <= 2^31. Larger weights (sigma ratios after many levels around a high
 * valence vertex) make prepare fail with LIFT_ERR_RANGE. */
#define CC_ROW_LIMIT ((int64_t)1 << 31)

typedef struct {
  uint32_t nv, ne, nf;
  int64_t *wV;  /* per vertEdges entry then per vertFaces entry, row-major by vertex (V step)     */
  int64_t *wE;  /* 4 per edge: endpoint 0, endpoint 1, face 0, face 1 (E step)                    */
  int64_t *wF;  /* per faceVerts entry (F step)                                                  */
  double *cpq;  /* 3 per vertex: c, p, q in true units (refineZero); p < 0 marks a boundary vertex */
  uint32_t *uStart, *uIdx; /* update step: per vertex, detail slots and weights uW */
  int64_t *uW;
} cc_State;

/* Update weights (MATH.md §4, regular-case discrete inner products; damped at valence > 4, see top):
 * a face detail against its corners, an edge detail against its endpoints and against the other
 * corners ("wings") of its faces. */
#define CC_U_FACE (-529.0 / 2401.0)
#define CC_U_END (-34040.0 / 83349.0)
#define CC_U_WING (184.0 / 1701.0)

/* Fixed point; |w| is capped far below int64 limits so the row check below sees a too-large weight. */
static int64_t cc_fix(double w) {
  double x = floor(w * (double)(1 << CC_FRAC) + 0.5);
  return x > 4e15 ? (int64_t)4e15 : x < -4e15 ? -(int64_t)4e15 : (int64_t)x;
}

static int cc_rowOk(const int64_t *w, uint32_t n) {
  int64_t t = 0;
  for (uint32_t j = 0; j < n; j++) t += w[j] < 0 ? -w[j] : w[j];
  return t <= CC_ROW_LIMIT;
}

static int cc_isBoundaryEdge(const lift_Level *lv, uint32_t eSlot) {
  uint32_t e = eSlot - lv->nv;
  return lv->edgeFaces[2 * e] == LIFT_NONE || lv->edgeFaces[2 * e + 1] == LIFT_NONE;
}

static void cc_free(void *state) {
  cc_State *s = state;
  if (!s) return;
  free(s->wV);
  free(s->wE);
  free(s->wF);
  free(s->cpq);
  free(s->uStart);
  free(s->uIdx);
  free(s->uW);
  free(s);
}

static int cc_check(const lift_Level *lv) {
  if (lv->topo != LIFT_TOPO_QUAD || lv->nFine != lv->nv + lv->ne + lv->nf) return LIFT_ERR_TOPOLOGY;
  if (lv->vertEdges.rows != lv->nv || lv->vertFaces.rows != lv->nv || lv->faceVerts.rows != lv->nf)
    return LIFT_ERR_TOPOLOGY;
  for (uint32_t f = 0; f < lv->nf; f++)
    if (lv->faceVerts.start[f + 1] - lv->faceVerts.start[f] < 3 ||
        lv->faceVerts.start[f + 1] - lv->faceVerts.start[f] > LIFT_MAX_ROW)
      return LIFT_ERR_TOPOLOGY;
  for (uint32_t e = 0; e < lv->ne; e++)
    if (lv->edgeFaces[2 * e] == LIFT_NONE && lv->edgeFaces[2 * e + 1] == LIFT_NONE) return LIFT_ERR_TOPOLOGY;
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t a = lv->vertEdges.start[v], b = lv->vertEdges.start[v + 1];
    if (b - a < 2 || b - a > LIFT_MAX_ROW) return LIFT_ERR_TOPOLOGY;
    if (lv->vertBoundary[v]) { /* ring starts and ends at its two boundary edges */
      if (!cc_isBoundaryEdge(lv, lv->vertEdges.idx[a]) || !cc_isBoundaryEdge(lv, lv->vertEdges.idx[b - 1]))
        return LIFT_ERR_TOPOLOGY;
    } else if (lv->vertFaces.start[v + 1] - lv->vertFaces.start[v] != b - a) {
      return LIFT_ERR_TOPOLOGY;
    }
  }
  return LIFT_OK;
}

/* Update step rows: per coarse vertex, its edges' details (endpoint weight), its faces' details and
 * the details of the edges of its faces that do not touch it (wing weight). sc: coarse scales. */
static int cc_buildUpdate(cc_State *s, const lift_Level *lv, const double *sf, const double *sc) {
  const uint32_t nv = lv->nv, ne = lv->ne, nf = lv->nf;
  int ok = 1;
  s->uStart = calloc((size_t)nv + 1, sizeof *s->uStart);
  if (!s->uStart) return LIFT_ERR_MEMORY;
  for (uint32_t v = 0; v < nv; v++) s->uStart[v + 1] = lv->vertEdges.start[v + 1] - lv->vertEdges.start[v];
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f], m = lv->faceVerts.start[f + 1] - j0;
    for (uint32_t i = 0; i < m; i++) s->uStart[lv->faceVerts.idx[j0 + i] + 1] += m - 1;
  }
  uint64_t total = 0;
  for (uint32_t v = 0; v < nv; v++) total += s->uStart[v + 1];
  if (total > UINT32_MAX - 1) return LIFT_ERR_RANGE; /* only for absurd base meshes */
  for (uint32_t v = 0; v < nv; v++) s->uStart[v + 1] += s->uStart[v];
  size_t nu = s->uStart[nv];
  s->uIdx = malloc((nu + 1) * sizeof *s->uIdx);
  s->uW = malloc((nu + 1) * sizeof *s->uW);
  uint32_t *fill = malloc(((size_t)nv + 1) * sizeof *fill);
  double *gain = malloc(((size_t)nv + 1) * sizeof *gain);
  if (!s->uIdx || !s->uW || !fill || !gain) {
    free(fill);
    free(gain);
    return LIFT_ERR_MEMORY;
  }
  memcpy(fill, s->uStart, (size_t)nv * sizeof *fill);
  for (uint32_t v = 0; v < nv; v++) { /* gain[v]: sc[v] times the damping at valence > 4 */
    double n = (double)(lv->vertEdges.start[v + 1] - lv->vertEdges.start[v]);
    gain[v] = n > 4 ? sc[v] * 16.0 / (n * n) : sc[v];
  }
  for (uint32_t v = 0; v < nv; v++)
    for (uint32_t j = lv->vertEdges.start[v]; j < lv->vertEdges.start[v + 1]; j++) {
      uint32_t d = lv->vertEdges.idx[j];
      s->uIdx[fill[v]] = d, s->uW[fill[v]++] = cc_fix(CC_U_END * gain[v] / sf[d]);
    }
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f], m = lv->faceVerts.start[f + 1] - j0, fs = nv + ne + f;
    for (uint32_t i = 0; i < m; i++) {
      uint32_t v = lv->faceVerts.idx[j0 + i];
      s->uIdx[fill[v]] = fs, s->uW[fill[v]++] = cc_fix(CC_U_FACE * gain[v] / sf[fs]);
      for (uint32_t j = 0; j < m; j++) {
        if (j == i || (j + 1) % m == i) continue; /* edge j = (corner j, corner j+1) */
        uint32_t d = lv->faceEdges.idx[j0 + j];
        s->uIdx[fill[v]] = d, s->uW[fill[v]++] = cc_fix(CC_U_WING * gain[v] / sf[d]);
      }
    }
  }
  for (uint32_t v = 0; v < nv; v++) ok &= cc_rowOk(s->uW + s->uStart[v], s->uStart[v + 1] - s->uStart[v]);
  free(fill);
  free(gain);
  return ok ? LIFT_OK : LIFT_ERR_RANGE;
}

static int cc_prepare(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse) {
  *state = NULL;
  int r = cc_check(lv);
  if (r) return r;
  const uint32_t nv = lv->nv, ne = lv->ne, nf = lv->nf;
  cc_State *s = calloc(1, sizeof *s);
  if (!s) return LIFT_ERR_MEMORY;
  s->nv = nv, s->ne = ne, s->nf = nf;
  size_t nve = lv->vertEdges.start[nv], nvf = lv->vertFaces.start[nv];
  s->wV = malloc((nve + nvf + 1) * sizeof *s->wV);
  s->wE = malloc((4 * (size_t)ne + 1) * sizeof *s->wE);
  s->wF = malloc(((size_t)lv->faceVerts.start[nf] + 1) * sizeof *s->wF);
  s->cpq = malloc((3 * (size_t)nv + 1) * sizeof *s->cpq);
  double *sc = malloc(((size_t)nv + 1) * sizeof *sc); /* coarse scales (sigmaCoarse may alias sigmaFine) */
  if (!s->wV || !s->wE || !s->wF || !s->cpq || !sc) {
    free(sc);
    cc_free(s);
    return LIFT_ERR_MEMORY;
  }
  const double *sf = sigmaFine;
  /* V step (A1): v -= sigma_v * (p * sum e/sigma_e + q * sum f/sigma_f) */
  int64_t *wVF = s->wV + nve;
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t e0 = lv->vertEdges.start[v], e1 = lv->vertEdges.start[v + 1];
    uint32_t f0 = lv->vertFaces.start[v], f1 = lv->vertFaces.start[v + 1];
    double n = (double)(e1 - e0), c, p, q;
    if (lv->vertBoundary[v]) {
      c = 0.5, p = 0.25, q = 0.0;
      for (uint32_t j = e0; j < e1; j++) {
        uint32_t es = lv->vertEdges.idx[j];
        s->wV[j] = cc_isBoundaryEdge(lv, es) ? cc_fix(sf[v] * p / sf[es]) : 0;
      }
      for (uint32_t j = f0; j < f1; j++) wVF[j] = 0;
      s->cpq[3 * v] = c, s->cpq[3 * v + 1] = -p, s->cpq[3 * v + 2] = 0.0;
    } else {
      if (e1 - e0 <= 3) c = 0.25, p = 1.0 / n, q = -0.25 / n;
      else c = (n - 3.0) / n, p = 4.0 / (n * n), q = -1.0 / (n * n);
      for (uint32_t j = e0; j < e1; j++) s->wV[j] = cc_fix(sf[v] * p / sf[lv->vertEdges.idx[j]]);
      for (uint32_t j = f0; j < f1; j++) wVF[j] = cc_fix(sf[v] * q / sf[lv->vertFaces.idx[j]]);
      s->cpq[3 * v] = c, s->cpq[3 * v + 1] = p, s->cpq[3 * v + 2] = q;
    }
    sc[v] = c * sf[v];
  }
  /* E step (A2) and F step (A3), weights against the coarse (scaled) vertex values */
  for (uint32_t e = 0; e < ne; e++) {
    uint32_t es = nv + e, a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
    uint32_t fa = lv->edgeFaces[2 * e], fb = lv->edgeFaces[2 * e + 1];
    int64_t *w = s->wE + 4 * (size_t)e;
    if (fa == LIFT_NONE || fb == LIFT_NONE) {
      w[0] = cc_fix(sf[es] * 0.5 / sc[a]), w[1] = cc_fix(sf[es] * 0.5 / sc[b]), w[2] = w[3] = 0;
    } else {
      w[0] = cc_fix(sf[es] * 0.25 / sc[a]), w[1] = cc_fix(sf[es] * 0.25 / sc[b]);
      w[2] = cc_fix(sf[es] * 0.25 / sf[fa]), w[3] = cc_fix(sf[es] * 0.25 / sf[fb]);
    }
  }
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f], j1 = lv->faceVerts.start[f + 1], fs = nv + ne + f;
    for (uint32_t j = j0; j < j1; j++) s->wF[j] = cc_fix(sf[fs] / (double)(j1 - j0) / sc[lv->faceVerts.idx[j]]);
  }
  int ok = 1, ru = cc_buildUpdate(s, lv, sf, sc);
  if (ru == LIFT_ERR_MEMORY) {
    free(sc);
    cc_free(s);
    return ru;
  }
  ok = ru == LIFT_OK;
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t e0 = lv->vertEdges.start[v], e1 = lv->vertEdges.start[v + 1];
    uint32_t f0 = lv->vertFaces.start[v], f1 = lv->vertFaces.start[v + 1];
    int64_t t = 0;
    for (uint32_t j = e0; j < e1; j++) t += s->wV[j] < 0 ? -s->wV[j] : s->wV[j];
    for (uint32_t j = f0; j < f1; j++) t += wVF[j] < 0 ? -wVF[j] : wVF[j];
    ok &= t <= CC_ROW_LIMIT;
  }
  for (uint32_t e = 0; e < ne; e++) ok &= cc_rowOk(s->wE + 4 * (size_t)e, 4);
  for (uint32_t f = 0; f < nf; f++)
    ok &= cc_rowOk(s->wF + lv->faceVerts.start[f], lv->faceVerts.start[f + 1] - lv->faceVerts.start[f]);
  if (!ok) {
    free(sc);
    cc_free(s);
    return LIFT_ERR_RANGE;
  }
  for (uint32_t v = 0; v < nv; v++) sigmaCoarse[v] = sc[v];
  free(sc);
  *state = s;
  return LIFT_OK;
}

/* x[t] += sign * round(sum w * x[u]) for the three coordinates. */
static inline void cc_lift3(int32_t *xyz, uint32_t t, const uint32_t *u, const int64_t *w, uint32_t n, int sign,
                            int *ovf) {
  int64_t a0 = 0, a1 = 0, a2 = 0;
  for (uint32_t j = 0; j < n; j++) {
    const int32_t *p = xyz + 3 * (size_t)u[j];
    a0 += w[j] * p[0], a1 += w[j] * p[1], a2 += w[j] * p[2];
  }
  int32_t *x = xyz + 3 * (size_t)t;
  x[0] = lift_store(x[0] + sign * lift_roundShift(a0, CC_FRAC), ovf);
  x[1] = lift_store(x[1] + sign * lift_roundShift(a1, CC_FRAC), ovf);
  x[2] = lift_store(x[2] + sign * lift_roundShift(a2, CC_FRAC), ovf);
}

static void cc_stepV(const cc_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  const int64_t *wVF = s->wV + lv->vertEdges.start[s->nv];
  for (uint32_t v = 0; v < s->nv; v++) {
    uint32_t e0 = lv->vertEdges.start[v], f0 = lv->vertFaces.start[v];
    int64_t a[3] = {0, 0, 0};
    for (uint32_t j = e0; j < lv->vertEdges.start[v + 1]; j++) {
      const int32_t *p = xyz + 3 * (size_t)lv->vertEdges.idx[j];
      a[0] += s->wV[j] * p[0], a[1] += s->wV[j] * p[1], a[2] += s->wV[j] * p[2];
    }
    for (uint32_t j = f0; j < lv->vertFaces.start[v + 1]; j++) {
      const int32_t *p = xyz + 3 * (size_t)lv->vertFaces.idx[j];
      a[0] += wVF[j] * p[0], a[1] += wVF[j] * p[1], a[2] += wVF[j] * p[2];
    }
    int32_t *x = xyz + 3 * (size_t)v;
    for (int c = 0; c < 3; c++) x[c] = lift_store(x[c] + sign * lift_roundShift(a[c], CC_FRAC), ovf);
  }
}

static void cc_stepE(const cc_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  for (uint32_t e = 0; e < s->ne; e++) {
    uint32_t u[4] = {lv->edgeVerts[2 * e], lv->edgeVerts[2 * e + 1], lv->edgeFaces[2 * e], lv->edgeFaces[2 * e + 1]};
    cc_lift3(xyz, s->nv + e, u, s->wE + 4 * (size_t)e, (u[2] == LIFT_NONE || u[3] == LIFT_NONE) ? 2 : 4, sign, ovf);
  }
}

static void cc_stepF(const cc_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  for (uint32_t f = 0; f < s->nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f];
    cc_lift3(xyz, s->nv + s->ne + f, lv->faceVerts.idx + j0, s->wF + j0, lv->faceVerts.start[f + 1] - j0, sign, ovf);
  }
}

static void cc_stepU(const cc_State *s, int32_t *xyz, int sign, int *ovf) {
  if (!s->uStart) return;
  for (uint32_t v = 0; v < s->nv; v++)
    cc_lift3(xyz, v, s->uIdx + s->uStart[v], s->uW + s->uStart[v], s->uStart[v + 1] - s->uStart[v], sign, ovf);
}

static int cc_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  const cc_State *s = state;
  int ovf = 0;
  cc_stepV(s, lv, xyz, -1, &ovf);
  cc_stepE(s, lv, xyz, -1, &ovf);
  cc_stepF(s, lv, xyz, -1, &ovf);
  cc_stepU(s, xyz, -1, &ovf);
  return ovf;
}

static void cc_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  const cc_State *s = state;
  int ovf = 0; /* synthesis of a valid analysis result stays in range */
  cc_stepU(s, xyz, +1, &ovf);
  cc_stepF(s, lv, xyz, +1, &ovf);
  cc_stepE(s, lv, xyz, +1, &ovf);
  cc_stepV(s, lv, xyz, +1, &ovf);
}

static void cc_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const cc_State *s = state;
  const uint32_t nv = s->nv, ne = s->ne;
  for (uint32_t f = 0; f < s->nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f], j1 = lv->faceVerts.start[f + 1];
    double *o = pos + 3 * ((size_t)nv + ne + f), a[3] = {0, 0, 0};
    for (uint32_t j = j0; j < j1; j++)
      for (int c = 0; c < 3; c++) a[c] += pos[3 * (size_t)lv->faceVerts.idx[j] + c];
    for (int c = 0; c < 3; c++) o[c] = a[c] / (double)(j1 - j0);
  }
  for (uint32_t e = 0; e < ne; e++) {
    const double *p0 = pos + 3 * (size_t)lv->edgeVerts[2 * e], *p1 = pos + 3 * (size_t)lv->edgeVerts[2 * e + 1];
    uint32_t fa = lv->edgeFaces[2 * e], fb = lv->edgeFaces[2 * e + 1];
    double *o = pos + 3 * ((size_t)nv + e);
    if (fa == LIFT_NONE || fb == LIFT_NONE) {
      for (int c = 0; c < 3; c++) o[c] = 0.5 * (p0[c] + p1[c]);
    } else {
      for (int c = 0; c < 3; c++) o[c] = 0.25 * (p0[c] + p1[c] + pos[3 * (size_t)fa + c] + pos[3 * (size_t)fb + c]);
    }
  }
  for (uint32_t v = 0; v < nv; v++) {
    double c = s->cpq[3 * v], p = s->cpq[3 * v + 1], q = s->cpq[3 * v + 2], se[3] = {0, 0, 0}, sf[3] = {0, 0, 0};
    int bnd = p < 0;
    for (uint32_t j = lv->vertEdges.start[v]; j < lv->vertEdges.start[v + 1]; j++) {
      uint32_t es = lv->vertEdges.idx[j];
      if (bnd && !cc_isBoundaryEdge(lv, es)) continue;
      for (int k = 0; k < 3; k++) se[k] += pos[3 * (size_t)es + k];
    }
    if (!bnd)
      for (uint32_t j = lv->vertFaces.start[v]; j < lv->vertFaces.start[v + 1]; j++)
        for (int k = 0; k < 3; k++) sf[k] += pos[3 * (size_t)lv->vertFaces.idx[j] + k];
    for (int k = 0; k < 3; k++) pos[3 * (size_t)v + k] = c * pos[3 * (size_t)v + k] + fabs(p) * se[k] + q * sf[k];
  }
}

const lift_SchemeOps lift_opsCatmullClark = {
  LIFT_CATMULL_CLARK, LIFT_TOPO_QUAD, "catmull-clark", cc_prepare, cc_free, cc_fwd, cc_inv, cc_refineZero,
};
