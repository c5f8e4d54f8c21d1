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
 * reports int32 overflow (fwd returns nonzero), it cannot wrap silently.
 * A plan holds one of two forms with identical results: weights per vertex class (cc_prepareClass,
 * when every edge point has one scale and every face point one scale: the common case, compact and
 * fast), or one weight per stencil entry (cc_prepareGeneral). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lift_impl.h"

#define CC_FRAC 20 /* fixed-point fraction bits of every weight */
/* A row's sum of |weights| (fixed point) times the int32 range must fit int64 with room for the
 * rounding offset: sum |w| <= 2^31. Larger weights (sigma ratios after many levels around a high
 * valence vertex) make prepare fail with LIFT_ERR_RANGE. */
#define CC_ROW_LIMIT ((int64_t)1 << 31)

/* Weights of one vertex class (valence, boundary flag, scale) in the class form (cc_prepareClass). */
typedef struct {
  int64_t vE, vF;             /* V step: per ring edge (boundary vertex: per boundary edge), per ring face */
  int64_t eInt, eBnd;         /* E step: weight of this endpoint on an interior / a boundary edge         */
  int64_t uEnd, uFace, uWing; /* U step                                                                   */
  double c;                   /* coarse scale                                                             */
  uint32_t fDeg;              /* F step weight fW for faces of degree fDeg (last one computed, memo)      */
  int64_t fW;
} cc_Class;

typedef struct {
  uint32_t nv, ne, nf;
  int64_t *wF;  /* per faceVerts entry (F step), both forms                                      */
  /* general form (cls == NULL): per-entry weights */
  int64_t *wV;  /* per vertEdges entry then per vertFaces entry, row-major by vertex (V step)     */
  int64_t *wE;  /* 4 per edge: endpoint 0, endpoint 1, face 0, face 1 (E step)                    */
  uint32_t *uStart, *uIdx; /* update step: per vertex, detail slots and weights uW */
  int64_t *uW;
  /* class form (cls != NULL): weights per vertex class, U rows without weights */
  uint16_t *cls;      /* nv: index into tab                                                      */
  cc_Class *tab;
  int64_t eFace;      /* E step weight of each face point of an interior edge                    */
  uint32_t *rStart, *rSplit, *rIdx; /* U row of v beyond its edges: face slots rIdx[rStart[v] ..
                                       rSplit[v]), then wing edge slots up to rStart[v + 1]              */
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

static inline int64_t cc_fixDiv(lift_DivMemo *m, double num, double den) { return lift_memoFixDiv(m, num, den, cc_fix); }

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
  free(s->uStart);
  free(s->uIdx);
  free(s->uW);
  free(s->cls);
  free(s->tab);
  free(s->rStart);
  free(s->rSplit);
  free(s->rIdx);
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
  s->uStart = lift_allocZero((size_t)nv + 1, sizeof *s->uStart);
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
  lift_DivMemo memo;
  lift_memoInit(&memo);
  for (uint32_t v = 0; v < nv; v++) { /* gain[v]: sc[v] times the damping at valence > 4 */
    double n = (double)(lv->vertEdges.start[v + 1] - lv->vertEdges.start[v]);
    gain[v] = n > 4 ? sc[v] * 16.0 / (n * n) : sc[v];
  }
  for (uint32_t v = 0; v < nv; v++)
    for (uint32_t j = lv->vertEdges.start[v]; j < lv->vertEdges.start[v + 1]; j++) {
      uint32_t d = lv->vertEdges.idx[j];
      s->uIdx[fill[v]] = d, s->uW[fill[v]++] = cc_fixDiv(&memo, CC_U_END * gain[v], sf[d]);
    }
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f], m = lv->faceVerts.start[f + 1] - j0, fs = nv + ne + f;
    for (uint32_t i = 0; i < m; i++) {
      uint32_t v = lv->faceVerts.idx[j0 + i];
      s->uIdx[fill[v]] = fs, s->uW[fill[v]++] = cc_fixDiv(&memo, CC_U_FACE * gain[v], sf[fs]);
      for (uint32_t j = 0; j < m; j++) {
        if (j == i || (j + 1) % m == i) continue; /* edge j = (corner j, corner j+1) */
        uint32_t d = lv->faceEdges.idx[j0 + j];
        s->uIdx[fill[v]] = d, s->uW[fill[v]++] = cc_fixDiv(&memo, CC_U_WING * gain[v], sf[d]);
      }
    }
  }
  for (uint32_t v = 0; v < nv; v++) ok &= cc_rowOk(s->uW + s->uStart[v], s->uStart[v + 1] - s->uStart[v]);
  free(fill);
  free(gain);
  return ok ? LIFT_OK : LIFT_ERR_RANGE;
}

/* c, p, q of the V step (see top) for a vertex of valence n; a boundary vertex applies p to its two
 * boundary edges only. */
static void cc_vertexRule(uint32_t n, int boundary, double *c, double *p, double *q) {
  double dn = (double)n;
  if (boundary) *c = 0.5, *p = 0.25, *q = 0.0;
  else if (n <= 3) *c = 0.25, *p = 1.0 / dn, *q = -0.25 / dn;
  else *c = (dn - 3.0) / dn, *p = 4.0 / (dn * dn), *q = -1.0 / (dn * dn);
}

/* General form: one weight per stencil entry, each scaled by the sigma ratio of its two slots. */
static int cc_prepareGeneral(cc_State *s, const lift_Level *lv, const double *sigmaFine, double *sigmaCoarse) {
  const uint32_t nv = lv->nv, ne = lv->ne, nf = lv->nf;
  size_t nve = lv->vertEdges.start[nv], nvf = lv->vertFaces.start[nv];
  s->wV = malloc((nve + nvf + 1) * sizeof *s->wV);
  s->wE = malloc((4 * (size_t)ne + 1) * sizeof *s->wE);
  s->wF = malloc(((size_t)lv->faceVerts.start[nf] + 1) * sizeof *s->wF);
  double *sc = malloc(((size_t)nv + 1) * sizeof *sc); /* coarse scales (sigmaCoarse may alias sigmaFine) */
  if (!s->wV || !s->wE || !s->wF || !sc) {
    free(sc);
    return LIFT_ERR_MEMORY;
  }
  const double *sf = sigmaFine;
  /* V step (A1): v -= sigma_v * (p * sum e/sigma_e + q * sum f/sigma_f) */
  int64_t *wVF = s->wV + nve;
  lift_DivMemo memo;
  lift_memoInit(&memo);
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t e0 = lv->vertEdges.start[v], e1 = lv->vertEdges.start[v + 1];
    uint32_t f0 = lv->vertFaces.start[v], f1 = lv->vertFaces.start[v + 1];
    double c, p, q;
    cc_vertexRule(e1 - e0, lv->vertBoundary[v], &c, &p, &q);
    if (lv->vertBoundary[v]) {
      for (uint32_t j = e0; j < e1; j++) {
        uint32_t es = lv->vertEdges.idx[j];
        s->wV[j] = cc_isBoundaryEdge(lv, es) ? cc_fixDiv(&memo, sf[v] * p, sf[es]) : 0;
      }
      for (uint32_t j = f0; j < f1; j++) wVF[j] = 0;
    } else {
      for (uint32_t j = e0; j < e1; j++) s->wV[j] = cc_fixDiv(&memo, sf[v] * p, sf[lv->vertEdges.idx[j]]);
      for (uint32_t j = f0; j < f1; j++) wVF[j] = cc_fixDiv(&memo, sf[v] * q, sf[lv->vertFaces.idx[j]]);
    }
    sc[v] = c * sf[v];
  }
  /* E step (A2) and F step (A3), weights against the coarse (scaled) vertex values */
  for (uint32_t e = 0; e < ne; e++) {
    uint32_t es = nv + e, a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
    uint32_t fa = lv->edgeFaces[2 * e], fb = lv->edgeFaces[2 * e + 1];
    int64_t *w = s->wE + 4 * (size_t)e;
    if (fa == LIFT_NONE || fb == LIFT_NONE) {
      w[0] = cc_fixDiv(&memo, sf[es] * 0.5, sc[a]), w[1] = cc_fixDiv(&memo, sf[es] * 0.5, sc[b]), w[2] = w[3] = 0;
    } else {
      w[0] = cc_fixDiv(&memo, sf[es] * 0.25, sc[a]), w[1] = cc_fixDiv(&memo, sf[es] * 0.25, sc[b]);
      w[2] = cc_fixDiv(&memo, sf[es] * 0.25, sf[fa]), w[3] = cc_fixDiv(&memo, sf[es] * 0.25, sf[fb]);
    }
  }
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t j0 = lv->faceVerts.start[f], j1 = lv->faceVerts.start[f + 1], fs = nv + ne + f;
    for (uint32_t j = j0; j < j1; j++)
      s->wF[j] = cc_fixDiv(&memo, sf[fs] / (double)(j1 - j0), sc[lv->faceVerts.idx[j]]);
  }
  int ok = 1, ru = cc_buildUpdate(s, lv, sf, sc);
  if (ru == LIFT_ERR_MEMORY) {
    free(sc);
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
  if (ok)
    for (uint32_t v = 0; v < nv; v++) sigmaCoarse[v] = sc[v];
  free(sc);
  return ok ? LIFT_OK : LIFT_ERR_RANGE;
}

/* Class form, used when all edge points share one scale Se and all face points one scale Sf (always
 * at the finest level and below interpolating levels, where they are 1; on closed meshes also below
 * Catmull-Clark levels). Exact shortcut: every weight of the general form is then a function of
 * the vertex's class (valence, boundary flag, scale), written with the same operations and operands
 * as there, so it is computed once per class; equal weights within a row let the steps sum
 * coordinates first and multiply once (integer sums, identical results). Returns CC_NOT_CLASS
 * (nothing allocated) when a level has too many classes for this to pay. */
#define CC_NOT_CLASS 1
#define CC_CLASS_BITS 11                         /* class lookup table of 2^11 entries ...   */
#define CC_CLASS_MAX (1u << (CC_CLASS_BITS - 1)) /* ... at most half of them used            */
static int cc_prepareClass(cc_State *s, const lift_Level *lv, const double *sf, double *sigmaCoarse) {
  const uint32_t nv = lv->nv, nf = lv->nf;
  const uint32_t *fv = lv->faceVerts.start;
  const double Se = sf[nv], Sf = sf[nv + lv->ne];
  struct { uint64_t sBits; uint32_t key, cls; } *map = malloc(2 * CC_CLASS_MAX * sizeof *map);
  uint32_t nCls = 0, last = UINT32_MAX; /* last: map entry of the previous vertex */
  s->cls = malloc(((size_t)nv + 1) * sizeof *s->cls);
  if (!map || !s->cls) {
    free(map);
    return LIFT_ERR_MEMORY;
  }
  for (uint32_t i = 0; i < 2 * CC_CLASS_MAX; i++) map[i].key = UINT32_MAX;
  for (uint32_t v = 0; v < nv; v++) { /* key: 2 * valence + boundary, with the scale's bits */
    uint32_t key = 2 * (lv->vertEdges.start[v + 1] - lv->vertEdges.start[v]) + (lv->vertBoundary[v] != 0);
    uint64_t sb = lift_doubleBits(sf[v]);
    if (last == UINT32_MAX || map[last].key != key || map[last].sBits != sb) {
      uint32_t h = (uint32_t)(((sb ^ key) * 0x9e3779b97f4a7c15u) >> (64 - CC_CLASS_BITS));
      while (map[h].key != UINT32_MAX && (map[h].key != key || map[h].sBits != sb))
        h = (h + 1) & (2 * CC_CLASS_MAX - 1);
      if (map[h].key == UINT32_MAX) {
        if (nCls == CC_CLASS_MAX) {
          free(map);
          free(s->cls);
          s->cls = NULL;
          return CC_NOT_CLASS;
        }
        map[h].key = key, map[h].sBits = sb, map[h].cls = nCls++;
      }
      last = h;
    }
    s->cls[v] = (uint16_t)map[last].cls;
  }
  s->tab = malloc(((size_t)nCls + 1) * sizeof *s->tab);
  s->rStart = lift_allocZero((size_t)nv + 1, sizeof *s->rStart);
  s->rSplit = lift_allocZero((size_t)nv + 1, sizeof *s->rSplit); /* first the corner counts */
  s->wF = malloc(((size_t)fv[nf] + 1) * sizeof *s->wF);
  if (!s->tab || !s->rStart || !s->rSplit || !s->wF) {
    free(map);
    return LIFT_ERR_MEMORY;
  }
  for (uint32_t h = 0; h < 2 * CC_CLASS_MAX; h++) {
    if (map[h].key == UINT32_MAX) continue;
    cc_Class *k = &s->tab[map[h].cls];
    uint32_t n = map[h].key / 2;
    int bnd = map[h].key & 1;
    double c, p, q, dn = (double)n, sv;
    memcpy(&sv, &map[h].sBits, sizeof sv);
    cc_vertexRule(n, bnd, &c, &p, &q);
    k->c = c * sv; /* the coarse scale */
    k->vE = cc_fix(sv * p / Se), k->vF = bnd ? 0 : cc_fix(sv * q / Sf);
    k->eInt = cc_fix(Se * 0.25 / k->c), k->eBnd = cc_fix(Se * 0.5 / k->c);
    double gain = n > 4 ? k->c * 16.0 / (dn * dn) : k->c;
    k->uEnd = cc_fix(CC_U_END * gain / Se), k->uFace = cc_fix(CC_U_FACE * gain / Sf);
    k->uWing = cc_fix(CC_U_WING * gain / Se);
    k->fDeg = 0, k->fW = 0;
  }
  free(map);
  s->eFace = cc_fix(Se * 0.25 / Sf);
  /* F weights; U rows: per corner (face f, vertex v) the face point and the m - 2 edges of f that do not
   * touch v (the general form's entries without their weights), counted, prefix-summed, then filled */
  uint64_t total = 0; /* U entries of the general form, for its same size limit */
  int ok = 1;
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t m = fv[f + 1] - fv[f];
    int64_t t = 0;
    for (uint32_t j = fv[f]; j < fv[f + 1]; j++) {
      uint32_t v = lv->faceVerts.idx[j];
      cc_Class *k = &s->tab[s->cls[v]];
      if (k->fDeg != m) k->fDeg = m, k->fW = cc_fix(Sf / (double)m / k->c);
      s->wF[j] = k->fW;
      t += k->fW < 0 ? -k->fW : k->fW;
      s->rStart[v + 1] += m - 1;
      s->rSplit[v]++;
    }
    ok &= t <= CC_ROW_LIMIT;
    total += (uint64_t)m * (m - 1);
  }
  for (uint32_t v = 0; v < nv; v++) total += lv->vertEdges.start[v + 1] - lv->vertEdges.start[v];
  if (total > UINT32_MAX - 1) return LIFT_ERR_RANGE;
  for (uint32_t v = 0; v < nv; v++) s->rStart[v + 1] += s->rStart[v];
  s->rIdx = malloc(((size_t)s->rStart[nv] + 1) * sizeof *s->rIdx);
  uint32_t *wing = malloc(((size_t)nv + 1) * sizeof *wing); /* fill cursors: wing parts; rSplit: faces */
  if (!s->rIdx || !wing) {
    free(wing);
    return LIFT_ERR_MEMORY;
  }
  for (uint32_t v = 0; v < nv; v++) wing[v] = s->rStart[v] + s->rSplit[v], s->rSplit[v] = s->rStart[v];
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t j0 = fv[f], m = fv[f + 1] - j0;
    for (uint32_t i = 0; i < m; i++) {
      uint32_t v = lv->faceVerts.idx[j0 + i];
      s->rIdx[s->rSplit[v]++] = lv->nv + lv->ne + f;
      for (uint32_t t = 1; t + 1 < m; t++) /* edge j = (corner j, corner j+1): all but j = i - 1, i */
        s->rIdx[wing[v]++] = lv->faceEdges.idx[j0 + (i + t < m ? i + t : i + t - m)];
    }
  }
  free(wing);
  /* row limits, the same sums as the general form */
  for (uint32_t v = 0; v < nv; v++) {
    const cc_Class *k = &s->tab[s->cls[v]];
    uint32_t e0 = lv->vertEdges.start[v], e1 = lv->vertEdges.start[v + 1];
    int64_t aE = k->vE < 0 ? -k->vE : k->vE, aF = k->vF < 0 ? -k->vF : k->vF, t = 0;
    if (lv->vertBoundary[v]) {
      for (uint32_t j = e0; j < e1; j++) t += cc_isBoundaryEdge(lv, lv->vertEdges.idx[j]) ? aE : 0;
    } else {
      t = (int64_t)(e1 - e0) * aE + (int64_t)(lv->vertFaces.start[v + 1] - lv->vertFaces.start[v]) * aF;
    }
    ok &= t <= CC_ROW_LIMIT;
    int64_t u = (int64_t)(e1 - e0) * (k->uEnd < 0 ? -k->uEnd : k->uEnd);
    u += (int64_t)(s->rSplit[v] - s->rStart[v]) * (k->uFace < 0 ? -k->uFace : k->uFace);
    u += (int64_t)(s->rStart[v + 1] - s->rSplit[v]) * (k->uWing < 0 ? -k->uWing : k->uWing);
    ok &= u <= CC_ROW_LIMIT;
  }
  for (uint32_t e = 0; e < lv->ne; e++) {
    const cc_Class *ka = &s->tab[s->cls[lv->edgeVerts[2 * e]]], *kb = &s->tab[s->cls[lv->edgeVerts[2 * e + 1]]];
    int bnd = lv->edgeFaces[2 * e] == LIFT_NONE || lv->edgeFaces[2 * e + 1] == LIFT_NONE;
    int64_t wa = bnd ? ka->eBnd : ka->eInt, wb = bnd ? kb->eBnd : kb->eInt, wf = bnd ? 0 : s->eFace;
    ok &= (wa < 0 ? -wa : wa) + (wb < 0 ? -wb : wb) + 2 * (wf < 0 ? -wf : wf) <= CC_ROW_LIMIT;
  }
  if (!ok) return LIFT_ERR_RANGE;
  for (uint32_t v = 0; v < nv; v++) sigmaCoarse[v] = s->tab[s->cls[v]].c;
  return LIFT_OK;
}

static int cc_prepare(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse) {
  *state = NULL;
  int r = cc_check(lv);
  if (r) return r;
  cc_State *s = calloc(1, sizeof *s);
  if (!s) return LIFT_ERR_MEMORY;
  s->nv = lv->nv, s->ne = lv->ne, s->nf = lv->nf;
  const uint32_t e0 = lv->nv, f0 = lv->nv + lv->ne;
  uint32_t ie = e0, jf = f0;
  if (lv->ne && lv->nf) {
    while (ie < f0 && lift_doubleBits(sigmaFine[ie]) == lift_doubleBits(sigmaFine[e0])) ie++;
    while (jf < lv->nFine && lift_doubleBits(sigmaFine[jf]) == lift_doubleBits(sigmaFine[f0])) jf++;
  }
  r = lv->ne && lv->nf && ie == f0 && jf == lv->nFine ? cc_prepareClass(s, lv, sigmaFine, sigmaCoarse) : CC_NOT_CLASS;
  if (r == CC_NOT_CLASS) r = cc_prepareGeneral(s, lv, sigmaFine, sigmaCoarse);
  if (r) {
    cc_free(s);
    return r;
  }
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

/* ---- class form: class weights, coordinates summed before the one multiply per weight ------------- */
static inline void cc_add3(int32_t *x, const int64_t *a, int sign, int *ovf) {
  for (int c = 0; c < 3; c++) x[c] = lift_store(x[c] + sign * lift_roundShift(a[c], CC_FRAC), ovf);
}
static inline void cc_sum3(int64_t *acc, const int32_t *p) { acc[0] += p[0], acc[1] += p[1], acc[2] += p[2]; }

static void cc_stepVClass(const cc_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  const uint32_t *es = lv->vertEdges.start, *fs = lv->vertFaces.start;
  for (uint32_t v = 0; v < s->nv; v++) {
    const cc_Class *k = &s->tab[s->cls[v]];
    int64_t se[3] = {0, 0, 0}, sf[3] = {0, 0, 0}, a[3];
    if (lv->vertBoundary[v]) {
      for (uint32_t j = es[v]; j < es[v + 1]; j++) {
        uint32_t e = lv->vertEdges.idx[j];
        if (cc_isBoundaryEdge(lv, e)) cc_sum3(se, xyz + 3 * (size_t)e);
      }
    } else {
      for (uint32_t j = es[v]; j < es[v + 1]; j++) cc_sum3(se, xyz + 3 * (size_t)lv->vertEdges.idx[j]);
      for (uint32_t j = fs[v]; j < fs[v + 1]; j++) cc_sum3(sf, xyz + 3 * (size_t)lv->vertFaces.idx[j]);
    }
    for (int c = 0; c < 3; c++) a[c] = k->vE * se[c] + k->vF * sf[c];
    cc_add3(xyz + 3 * (size_t)v, a, sign, ovf);
  }
}

static void cc_stepEClass(const cc_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  for (uint32_t e = 0; e < s->ne; e++) {
    uint32_t va = lv->edgeVerts[2 * e], vb = lv->edgeVerts[2 * e + 1];
    uint32_t fa = lv->edgeFaces[2 * e], fb = lv->edgeFaces[2 * e + 1];
    const int32_t *pa = xyz + 3 * (size_t)va, *pb = xyz + 3 * (size_t)vb;
    const cc_Class *ka = &s->tab[s->cls[va]], *kb = &s->tab[s->cls[vb]];
    int64_t a[3];
    if (fa == LIFT_NONE || fb == LIFT_NONE) {
      for (int c = 0; c < 3; c++) a[c] = ka->eBnd * pa[c] + kb->eBnd * pb[c];
    } else {
      const int32_t *qa = xyz + 3 * (size_t)fa, *qb = xyz + 3 * (size_t)fb;
      for (int c = 0; c < 3; c++) a[c] = ka->eInt * pa[c] + kb->eInt * pb[c] + s->eFace * ((int64_t)qa[c] + qb[c]);
    }
    cc_add3(xyz + 3 * ((size_t)s->nv + e), a, sign, ovf);
  }
}

static void cc_stepUClass(const cc_State *s, const lift_Level *lv, int32_t *xyz, int sign, int *ovf) {
  for (uint32_t v = 0; v < s->nv; v++) {
    const cc_Class *k = &s->tab[s->cls[v]];
    int64_t se[3] = {0, 0, 0}, sf[3] = {0, 0, 0}, sw[3] = {0, 0, 0}, a[3];
    for (uint32_t j = lv->vertEdges.start[v]; j < lv->vertEdges.start[v + 1]; j++)
      cc_sum3(se, xyz + 3 * (size_t)lv->vertEdges.idx[j]);
    for (uint32_t j = s->rStart[v]; j < s->rSplit[v]; j++) cc_sum3(sf, xyz + 3 * (size_t)s->rIdx[j]);
    for (uint32_t j = s->rSplit[v]; j < s->rStart[v + 1]; j++) cc_sum3(sw, xyz + 3 * (size_t)s->rIdx[j]);
    for (int c = 0; c < 3; c++) a[c] = k->uEnd * se[c] + k->uFace * sf[c] + k->uWing * sw[c];
    cc_add3(xyz + 3 * (size_t)v, a, sign, ovf);
  }
}

static int cc_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  const cc_State *s = state;
  int ovf = 0;
  if (s->cls) {
    cc_stepVClass(s, lv, xyz, -1, &ovf);
    cc_stepEClass(s, lv, xyz, -1, &ovf);
    cc_stepF(s, lv, xyz, -1, &ovf);
    cc_stepUClass(s, lv, xyz, -1, &ovf);
  } else {
    cc_stepV(s, lv, xyz, -1, &ovf);
    cc_stepE(s, lv, xyz, -1, &ovf);
    cc_stepF(s, lv, xyz, -1, &ovf);
    cc_stepU(s, xyz, -1, &ovf);
  }
  return ovf;
}

static void cc_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  const cc_State *s = state;
  int ovf = 0; /* synthesis of a valid analysis result stays in range */
  if (s->cls) {
    cc_stepUClass(s, lv, xyz, +1, &ovf);
    cc_stepF(s, lv, xyz, +1, &ovf);
    cc_stepEClass(s, lv, xyz, +1, &ovf);
    cc_stepVClass(s, lv, xyz, +1, &ovf);
  } else {
    cc_stepU(s, xyz, +1, &ovf);
    cc_stepF(s, lv, xyz, +1, &ovf);
    cc_stepE(s, lv, xyz, +1, &ovf);
    cc_stepV(s, lv, xyz, +1, &ovf);
  }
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
    double c, p, q, se[3] = {0, 0, 0}, sf[3] = {0, 0, 0};
    int bnd = lv->vertBoundary[v] != 0;
    cc_vertexRule(lv->vertEdges.start[v + 1] - lv->vertEdges.start[v], bnd, &c, &p, &q);
    for (uint32_t j = lv->vertEdges.start[v]; j < lv->vertEdges.start[v + 1]; j++) {
      uint32_t es = lv->vertEdges.idx[j];
      if (bnd && !cc_isBoundaryEdge(lv, es)) continue;
      for (int k = 0; k < 3; k++) se[k] += pos[3 * (size_t)es + k];
    }
    if (!bnd)
      for (uint32_t j = lv->vertFaces.start[v]; j < lv->vertFaces.start[v + 1]; j++)
        for (int k = 0; k < 3; k++) sf[k] += pos[3 * (size_t)lv->vertFaces.idx[j] + k];
    for (int k = 0; k < 3; k++) pos[3 * (size_t)v + k] = c * pos[3 * (size_t)v + k] + p * se[k] + q * sf[k];
  }
}

const lift_SchemeOps lift_opsCatmullClark = {
  LIFT_CATMULL_CLARK, LIFT_TOPO_QUAD, "catmull-clark", cc_prepare, cc_free, cc_fwd, cc_inv, cc_refineZero, NULL, NULL, NULL,
};
