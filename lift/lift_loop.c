/* lift_loop.c -- Loop wavelets (MATH.md section 3) with scale tracking (R3) and the orthogonalizing
 * update. Synthesis per level: S1 update v_i += w_i(e) d_e, S2 predict e = d + 3/8(v0+v1) + 1/8(w0+w1),
 * S3 scaling v <- beta v (dropped: tracked in sigma), S4 v += delta * sum of v's edges. Boundary:
 * e = (v0+v1)/2 on boundary edges, boundary vertices beta = 1/2, delta = 1/4 over their two boundary
 * edges (= 3/4 v + 1/8 (vl+vr)); boundary-edge update weights come from the 1D boundary-curve system.
 *
 * Integer form: three rounded lifts A1 (undo S4), A2 (undo S2), A3 (undo S1), each a row of fixed-point
 * weights q_j with its own shift s: term = floor(sum q_j x_j / 2^s + 1/2). Rows keep sum |q_j| < 2^30,
 * so with int32 values every accumulator stays below 2^61. */
#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include "lift_impl.h"

#define LP_CHUNK 256u /* edges per chunk of lp_finish */

typedef struct {
  uint32_t *start;  /* rows + 1 */
  uint32_t *slot;
  int32_t *q;
  uint8_t *shift;   /* per row */
} lp_Rows;

typedef struct {
  uint32_t nv, ne;
  double *beta, *delta; /* per coarse vertex, for the float refinement */
  /* lp_finish's shared input and output, until it has built a3 */
  double *alpha, *nbrW; /* per coarse vertex: lp_phi's self and neighbour weights           */
  uint8_t *inner;       /* per coarse vertex: interior of valence 5..9, ring neighbours interior */
  uint32_t solves;      /* edges whose weights lp_omega solves for (not lp_isRegularEdge)     */
  uint32_t *upV;        /* 4 per edge: the vertices its detail updates (LIFT_NONE: unused)    */
  double *upW;          /* 4 per edge: their true-unit weights                                */
  uint32_t chunks;      /* ceil(ne / LP_CHUNK)                                                */
  _Atomic uint64_t span; /* chunks not yet taken: [low 32 bits, high 32 bits)                */
  atomic_uint left;     /* chunks not yet completed                                           */
  atomic_uint callers;
  lp_Rows a1;           /* nv rows: v from its update edges            */
  lp_Rows a2;           /* ne rows of 4 (slot 0 / weight 0 padding)    */
  lp_Rows a3;           /* nv rows: v from the details it is updated by (lp_finish) */
} lp_State;

static double lp_alpha(uint32_t n) {
  const double t = 0.375 + 0.25 * lift_cos2pi(1, n);
  return 0.375 + t * t;
}

/* Quantize one row of m weights: the largest shift s <= 40 with max|w| 2^s < 2^(29 - lg), lg = ceil(log2 m),
 * so every |q_j| <= 2^(29 - lg) and sum |q_j| <= 2^29. Powers of two scale exactly. */
static const double k_pow2[41] = {0x1p0, 0x1p1, 0x1p2, 0x1p3, 0x1p4, 0x1p5, 0x1p6, 0x1p7, 0x1p8, 0x1p9, 0x1p10, 0x1p11, 0x1p12, 0x1p13, 0x1p14, 0x1p15, 0x1p16, 0x1p17, 0x1p18, 0x1p19, 0x1p20, 0x1p21, 0x1p22, 0x1p23, 0x1p24, 0x1p25, 0x1p26, 0x1p27, 0x1p28, 0x1p29, 0x1p30, 0x1p31, 0x1p32, 0x1p33, 0x1p34, 0x1p35, 0x1p36, 0x1p37, 0x1p38, 0x1p39, 0x1p40};
static int lp_quant(const double *w, uint32_t m, int32_t *q, uint8_t *shift) {
  uint32_t lg = 0;
  while ((1u << lg) < m) lg++;
  const double lim = k_pow2[29 - lg];
  double mx = 0;
  for (uint32_t j = 0; j < m; j++) mx = w[j] < 0 ? (-w[j] > mx ? -w[j] : mx) : (w[j] > mx ? w[j] : mx);
  if (!(mx < lim)) return LIFT_ERR_RANGE; /* also rejects NaN */
  /* mx = f 2^ex with f in [1/2, 1) (frexp is exact), so mx 2^s < 2^(29 - lg) iff ex + s <= 29 - lg */
  int s = 40, ex = 0;
  if (mx > 0) {
    (void)frexp(mx, &ex);
    if (29 - (int)lg - ex < s) s = 29 - (int)lg - ex;
  }
  const double scale = k_pow2[s];
  for (uint32_t j = 0; j < m; j++) {
    const double v = w[j] * scale + 0.5;
    const int64_t t = (int64_t)v; /* |v| < 2^30: exact truncation, then floor without a branch */
    q[j] = (int32_t)(t - ((double)t > v));
  }
  *shift = (uint8_t)s;
  return LIFT_OK;
}

/* lp_quant is a pure function of (w, m): neighbouring rows of semi-regular meshes often have
 * bit-identical weights, so the last short row's result is kept and reused on an exact match. */
typedef struct {
  double w[16];
  int32_t q[16];
  uint32_t m;     /* 0: empty */
  uint8_t shift;
} lp_QuantLast;

static int lp_quantRow(lp_QuantLast *c, const double *w, uint32_t m, int32_t *q, uint8_t *shift) {
  if (m && m == c->m && !memcmp(w, c->w, m * sizeof *w)) {
    memcpy(q, c->q, m * sizeof *q);
    *shift = c->shift;
    return LIFT_OK;
  }
  const int rc = lp_quant(w, m, q, shift);
  c->m = 0;
  if (rc == LIFT_OK && m <= 16) {
    memcpy(c->w, w, m * sizeof *w);
    memcpy(c->q, q, m * sizeof *q);
    c->shift = *shift;
    c->m = m;
  }
  return rc;
}

/* floor(a / 2^s + 1/2) for s >= 1, equal to lift_roundShift but shifting only non-negative values
 * (floor(b / 2^s) = -1 - floor((-1 - b) / 2^s)), which avoids a 64-bit division per term. */
static inline int64_t lp_roundShift(int64_t a, int s) {
  const int64_t b = a + ((int64_t)1 << (s - 1));
  return b >= 0 ? b >> s : -1 - ((-1 - b) >> s);
}

static int lp_rowsAlloc(lp_Rows *r, uint32_t rows, size_t entries) {
  r->start = lift_allocZero((size_t)rows + 1, sizeof *r->start);
  r->slot = malloc((entries + 1) * sizeof *r->slot);
  r->q = lift_allocZero(entries + 1, sizeof *r->q);
  r->shift = lift_allocZero((size_t)rows + 1, 1);
  return (r->start && r->slot && r->q && r->shift) ? LIFT_OK : LIFT_ERR_MEMORY;
}
static void lp_rowsFree(lp_Rows *r) {
  free(r->start);
  free(r->slot);
  free(r->q);
  free(r->shift);
}

static void lp_free(void *state) {
  lp_State *st = state;
  if (!st) return;
  free(st->beta);
  free(st->delta);
  free(st->alpha);
  free(st->nbrW);
  free(st->inner);
  free(st->upV);
  free(st->upW);
  lp_rowsFree(&st->a1);
  lp_rowsFree(&st->a2);
  lp_rowsFree(&st->a3);
  free(st);
}

static int lp_isBoundaryEdge(const lift_Level *lv, uint32_t e) {
  return lv->edgeWings[2 * e] == LIFT_NONE || lv->edgeWings[2 * e + 1] == LIFT_NONE;
}
/* x's boundary neighbours are the first and last entries of its ring. */
static int lp_isBoundaryNbr(const lift_Level *lv, uint32_t x, uint32_t u) {
  const uint32_t a = lv->vertVerts.start[x], b = lv->vertVerts.start[x + 1];
  return b > a && (lv->vertVerts.idx[a] == u || lv->vertVerts.idx[b - 1] == u);
}

/* ---- update weights: discrete inner products of fine-level functions ------------------------------- */
/* Gram cache of a plan's lp_omega calls (unrestricted systems only; about 12 edges share each vertex).
 * Unrestricted, lp_phi(u) yields the same list for every edge, and a Gram entry <phi_a, phi_b> is lp_dot
 * over the two lists in a's order, so its value depends only on the ordered pair (a, b): each list and
 * each entry is computed once and reused bit-exactly. Pairs are cached per vertex (a == b) and per ring
 * entry of a (b adjacent to a); other pairs (an edge's two wings) are computed each time. */
typedef struct {
  uint32_t *at, *len; /* per coarse vertex: its list in slot/val; len UINT32_MAX: not built yet */
  uint32_t *slot;
  double *val;
  size_t used, cap;   /* entries of slot/val */
  double *self;       /* per vertex: <phi_u, phi_u>, valid where hasSelf */
  double *ring;       /* per vertVerts entry j of u: <phi_u, phi_vertVerts[j]>, valid where hasRing */
  uint8_t *hasSelf, *hasRing;
  uint8_t *clean;     /* per vertex, once built: no zero value in its list, hence no slot twice (a slot is
                         listed again only after its sum went back to 0, and then reads 0 at flush) */
  uint32_t *ePos;     /* 2 per edge: its vertEdges entry at endpoint 0 / 1, UINT32_MAX if none */
  const double *nbrW; /* NULL, or per interior vertex x: (1 - alpha[x]) / valence, lp_phi's weight, divided once */
  uint64_t *sysKey;   /* solved systems: 16 words (m, G lower triangle, r as bits) per entry */
  double *sysW;       /* 4 per entry */
  int8_t *sysM;
  uint32_t *sysTab;   /* open addressing: entry + 1, 0 = empty */
  uint32_t nSys, capSys, maxSys; /* maxSys: table size limit (memory stays O(nv)) */
} lp_Gram;

typedef struct {
  const lift_Level *lv;
  const double *alpha;    /* per coarse vertex: fine self weight (interior alpha, boundary 3/4) */
  const double *delta;
  double *dense;          /* nFine scratch, kept zero between uses */
  uint32_t *list;         /* touched slots */
  double *vals;
  uint32_t n;
  int restrict1d;         /* only boundary fine slots (boundary-curve system) */
  lp_Gram *gram;          /* NULL: compute every entry (test hook) */
} lp_Ip;

static int lp_slotOn(const lp_Ip *ip, uint32_t slot) {
  if (!ip->restrict1d) return 1;
  const lift_Level *lv = ip->lv;
  return slot < lv->nv ? lv->vertBoundary[slot] != 0 : lp_isBoundaryEdge(lv, slot - lv->nv);
}
static inline void lp_add(lp_Ip *ip, uint32_t slot, double v) {
  if (v == 0 || !lp_slotOn(ip, slot)) return;
  if (ip->dense[slot] == 0) ip->list[ip->n++] = slot; /* a slot may be re-listed after cancelling: harmless */
  ip->dense[slot] += v;
}
/* Moves the dense accumulation into (list, vals) [from .. n) and clears dense. */
static void lp_flush(lp_Ip *ip, uint32_t from) {
  for (uint32_t i = from; i < ip->n; i++) {
    ip->vals[i] = ip->dense[ip->list[i]];
    ip->dense[ip->list[i]] = 0;
  }
}

/* phi_u on the fine level (Loop subdivision of a unit value at coarse vertex u). */
static void lp_phi(lp_Ip *ip, uint32_t u) {
  const lift_Level *lv = ip->lv;
  const double *nbrW = ip->gram ? ip->gram->nbrW : NULL;
  lp_add(ip, u, ip->alpha[u]);
  for (uint32_t j = lv->vertVerts.start[u]; j < lv->vertVerts.start[u + 1]; j++) {
    const uint32_t x = lv->vertVerts.idx[j], es = lv->vertEdges.idx[j];
    if (lv->vertBoundary[x]) lp_add(ip, x, lp_isBoundaryNbr(lv, x, u) ? 0.125 : 0.0);
    else lp_add(ip, x, nbrW ? nbrW[x] : (1.0 - ip->alpha[x]) / (double)(lv->vertVerts.start[x + 1] - lv->vertVerts.start[x]));
    lp_add(ip, es, lp_isBoundaryEdge(lv, es - lv->nv) ? 0.5 : 0.375);
  }
  for (uint32_t j = lv->vertFaces.start[u]; j < lv->vertFaces.start[u + 1]; j++) {
    const uint32_t f = lv->vertFaces.idx[j], c0 = lv->faceVerts.start[f];
    for (uint32_t c = 0; c < 3; c++)
      if (lv->faceVerts.idx[c0 + c] == u) {
        const uint32_t es = lv->faceEdges.idx[lv->faceEdges.start[f] + (c + 1) % 3];
        if (!lp_isBoundaryEdge(lv, es - lv->nv)) lp_add(ip, es, 0.125);
      }
  }
}

/* <a, b> summed in a's order, b scattered into the zero dense array (and cleared again). */
static double lp_dotLists(double *dense, const uint32_t *sa, const double *va, uint32_t na, const uint32_t *sb,
                          const double *vb, uint32_t nb) {
  for (uint32_t i = 0; i < nb; i++) dense[sb[i]] += vb[i];
  double s = 0;
  for (uint32_t i = 0; i < na; i++) s += va[i] * dense[sa[i]];
  for (uint32_t i = 0; i < nb; i++) dense[sb[i]] = 0;
  return s;
}
static double lp_dot(lp_Ip *ip, uint32_t a0, uint32_t a1, uint32_t b0, uint32_t b1) {
  return lp_dotLists(ip->dense, &ip->list[a0], &ip->vals[a0], a1 - a0, &ip->list[b0], &ip->vals[b0], b1 - b0);
}

/* Solve G w = r (m <= 4) by Gaussian elimination with partial pivoting; 0 if singular. */
static int lp_solve(double G[4][4], double *r, int m, double *w) {
  for (int c = 0; c < m; c++) {
    int p = c;
    for (int i = c + 1; i < m; i++)
      if ((G[i][c] < 0 ? -G[i][c] : G[i][c]) > (G[p][c] < 0 ? -G[p][c] : G[p][c])) p = i;
    double piv = G[p][c] < 0 ? -G[p][c] : G[p][c];
    if (!(piv > 1e-12)) return 0;
    if (p != c) {
      for (int k = 0; k < m; k++) { double t = G[c][k]; G[c][k] = G[p][k]; G[p][k] = t; }
      double t = r[c]; r[c] = r[p]; r[p] = t;
    }
    for (int i = c + 1; i < m; i++) {
      double f = G[i][c] / G[c][c];
      for (int k = c; k < m; k++) G[i][k] -= f * G[c][k];
      r[i] -= f * r[c];
    }
  }
  for (int i = m - 1; i >= 0; i--) {
    double s = r[i];
    for (int k = i + 1; k < m; k++) s -= G[i][k] * w[k];
    w[i] = s / G[i][i];
  }
  return 1;
}

/* Update vertices of edge e, deduplicated (<= 4); sets ip->restrict1d. */
static int lp_updateVerts(lp_Ip *ip, uint32_t e, uint32_t *U) {
  const lift_Level *lv = ip->lv;
  const uint32_t v0 = lv->edgeVerts[2 * e], v1 = lv->edgeVerts[2 * e + 1];
  uint32_t cand[4] = {v0, v1, lv->edgeWings[2 * e], lv->edgeWings[2 * e + 1]};
  ip->restrict1d = lp_isBoundaryEdge(lv, e);
  if (ip->restrict1d) { /* next boundary vertices along the boundary curve */
    for (int i = 0; i < 2; i++) {
      const uint32_t x = cand[i], other = cand[1 - i];
      const uint32_t a = lv->vertVerts.start[x], b = lv->vertVerts.start[x + 1];
      cand[2 + i] = LIFT_NONE;
      if (b > a) cand[2 + i] = lv->vertVerts.idx[a] != other ? lv->vertVerts.idx[a] : lv->vertVerts.idx[b - 1];
      if (cand[2 + i] == other) cand[2 + i] = LIFT_NONE;
    }
  }
  int m = 0;
  for (int i = 0; i < 4; i++) {
    int dup = cand[i] == LIFT_NONE;
    for (int j = 0; j < m; j++) dup |= U[j] == cand[i];
    if (!dup) U[m++] = cand[i];
  }
  return m;
}

/* lp_dotLists for a b of at most 3 entries with distinct slots (psi_e: the edge slot and its endpoints),
 * comparing slots instead of scattering. The terms it leaves out (slots of a not in b) are +-0 there;
 * dropping them is exact: s starts at +0, a sum of finite doubles is never -0, and s + (+-0) == s. */
static double lp_dotPsi(const uint32_t *sa, const double *va, uint32_t na, const uint32_t *sb, const double *vb,
                        uint32_t nb) {
  const uint32_t s0 = nb > 0 ? sb[0] : LIFT_NONE, s1 = nb > 1 ? sb[1] : LIFT_NONE, s2 = nb > 2 ? sb[2] : LIFT_NONE;
  const double b0 = nb > 0 ? vb[0] : 0, b1 = nb > 1 ? vb[1] : 0, b2 = nb > 2 ? vb[2] : 0;
  double s = 0;
  for (uint32_t i = 0; i < na; i++) {
    const uint32_t x = sa[i];
    if (x == s0 || x == s1 || x == s2) s += va[i] * (x == s0 ? b0 : x == s1 ? b1 : b2);
  }
  return s;
}

/* Builds phi_u into the Gram cache once (ip->list from ip->n on is scratch); 0 if it does not fit
 * (faces with a repeated corner only: the edge is then solved directly). */
static int lp_gramPhi(lp_Ip *ip, uint32_t u) {
  lp_Gram *g = ip->gram;
  if (g->len[u] != UINT32_MAX) return 1;
  const uint32_t n0 = ip->n;
  lp_phi(ip, u);
  lp_flush(ip, n0);
  if (g->used + (ip->n - n0) > g->cap) {
    ip->n = n0;
    return 0;
  }
  const uint32_t at = (uint32_t)g->used, len = ip->n - n0;
  g->at[u] = at;
  g->len[u] = len;
  memcpy(&g->slot[at], &ip->list[n0], len * sizeof *g->slot);
  memcpy(&g->val[at], &ip->vals[n0], len * sizeof *g->val);
  g->used += len;
  ip->n = n0;
  uint8_t clean = 1;
  for (uint32_t i = 0; i < len; i++) clean &= g->val[at + i] != 0;
  g->clean[u] = clean;
  return 1;
}
/* <a, b> as lp_dotLists for a b list without repeated slots or zero values: each slot of b is stored
 * into the zero dense array instead of added to it, which is the same value (+0 + v == v for v != 0). */
static double lp_dotClean(double *dense, const uint32_t *sa, const double *va, uint32_t na, const uint32_t *sb,
                          const double *vb, uint32_t nb) {
  uint32_t i = 0;
  for (; i + 2 <= nb; i += 2) { dense[sb[i]] = vb[i]; dense[sb[i + 1]] = vb[i + 1]; }
  if (i < nb) dense[sb[i]] = vb[i];
  double s = 0;
  for (i = 0; i + 2 <= na; i += 2) { /* unrolled, same order of additions */
    s += va[i] * dense[sa[i]];
    s += va[i + 1] * dense[sa[i + 1]];
  }
  if (i < na) s += va[i] * dense[sa[i]];
  for (i = 0; i + 2 <= nb; i += 2) { dense[sb[i]] = 0; dense[sb[i + 1]] = 0; }
  if (i < nb) dense[sb[i]] = 0;
  return s;
}
/* <phi_a, phi_b> in a's order, as lp_dot of the two lists; both lists are built. *ring: the first entry of
 * a's ring whose vertex is b, UINT32_MAX if none (or a == b). */
static double lp_gramDot(lp_Ip *ip, uint32_t a, uint32_t b, uint32_t *ring) {
  lp_Gram *g = ip->gram;
  double *cache = NULL;
  uint8_t *has = NULL;
  *ring = UINT32_MAX;
  if (a == b) {
    cache = &g->self[a];
    has = &g->hasSelf[a];
  } else {
    const lift_Level *lv = ip->lv;
    for (uint32_t j = lv->vertVerts.start[a]; j < lv->vertVerts.start[a + 1]; j++)
      if (lv->vertVerts.idx[j] == b) { cache = &g->ring[j]; has = &g->hasRing[j]; *ring = j; break; }
  }
  if (has && *has) return *cache;
  const uint32_t *sa = &g->slot[g->at[a]], *sb = &g->slot[g->at[b]];
  const double *va = &g->val[g->at[a]], *vb = &g->val[g->at[b]];
  const double s = g->clean[b] ? lp_dotClean(ip->dense, sa, va, g->len[a], sb, vb, g->len[b])
                               : lp_dotLists(ip->dense, sa, va, g->len[a], sb, vb, g->len[b]);
  if (has) { *cache = s; *has = 1; }
  return s;
}

/* Systems repeat across a mesh (same local configuration, same floating-point inputs), and lp_solve is
 * a pure function of its inputs: solutions are memoized on the exact bits of m, G's lower triangle
 * and r (16 words, unused ones zero). */
static uint32_t lp_sysHash(const uint64_t *key) {
  uint64_t h = 0;
  for (int i = 0; i < 16; i++) h = (h ^ key[i]) * 0x9E3779B97F4A7C15u;
  return (uint32_t)(h ^ h >> 31);
}
/* Doubles the table (load <= 1/2); 0 at the size limit or on memory failure (the system is then just
 * not remembered). */
static int lp_sysGrow(lp_Gram *g) {
  const uint32_t cap = g->capSys ? 2 * g->capSys : 16;
  if (cap > g->maxSys) return 0;
  uint64_t *key = realloc(g->sysKey, 16 * (size_t)cap * sizeof *key);
  if (key) g->sysKey = key;
  double *w = realloc(g->sysW, 4 * (size_t)cap * sizeof *w);
  if (w) g->sysW = w;
  int8_t *m = realloc(g->sysM, cap);
  if (m) g->sysM = m;
  uint32_t *tab = lift_allocZero(cap, sizeof *tab);
  if (!key || !w || !m || !tab) { free(tab); return 0; }
  for (uint32_t id = 0; id < g->nSys; id++) {
    uint32_t t = lp_sysHash(&g->sysKey[16 * (size_t)id]) & (cap - 1);
    while (tab[t]) t = (t + 1) & (cap - 1);
    tab[t] = id + 1;
  }
  free(g->sysTab);
  g->sysTab = tab;
  g->capSys = cap;
  return 1;
}
static int lp_gramSolve(lp_Gram *g, double G[4][4], double *r, int m, double *w) {
  uint64_t key[16] = {(uint64_t)m};
  for (int i = 0, k = 1; i < m; i++) {
    for (int j = 0; j <= i; j++) memcpy(&key[k++], &G[i][j], sizeof *key);
    memcpy(&key[k++], &r[i], sizeof *key);
  }
  const uint32_t h = lp_sysHash(key);
  for (uint32_t t = h & (g->capSys - 1); g->capSys && g->sysTab[t]; t = (t + 1) & (g->capSys - 1)) {
    const uint32_t id = g->sysTab[t] - 1;
    if (!memcmp(&g->sysKey[16 * (size_t)id], key, sizeof key)) {
      memcpy(w, &g->sysW[4 * (size_t)id], (size_t)g->sysM[id] * sizeof *w);
      return g->sysM[id];
    }
  }
  const int res = lp_solve(G, r, m, w) ? m : 0;
  if (2 * ((size_t)g->nSys + 1) > g->capSys && !lp_sysGrow(g)) return res;
  uint32_t t = h & (g->capSys - 1);
  while (g->sysTab[t]) t = (t + 1) & (g->capSys - 1);
  const uint32_t id = g->nSys++;
  g->sysTab[t] = id + 1;
  memcpy(&g->sysKey[16 * (size_t)id], key, sizeof key);
  memcpy(&g->sysW[4 * (size_t)id], w, (size_t)res * sizeof *w);
  g->sysM[id] = (int8_t)res;
  return res;
}

/* lp_dotPsi of u's cached list and psi_e without scanning the list: lp_phi lists u, then its ring entries
 * j as (vertex, edge) at 1 + 2j, 2 + 2j, then the opposite edges of its faces, so where no weight was
 * zero (or an opposite edge on the boundary) each of psi's slots sits at a known position. Every guess is
 * checked against the list, and a clean list holds each slot once, so the terms found are exactly those
 * lp_dotPsi adds; they are added in the list's order. j0, j1: the ring entries of u for e's endpoints
 * (UINT32_MAX where u is that endpoint or has none). Falls back to lp_dotPsi on any mismatch. */
static double lp_psiAt(const lp_Ip *ip, uint32_t e, uint32_t u, uint32_t j0, uint32_t j1, const uint32_t *sb,
                       const double *vb, uint32_t nb) {
  const lift_Level *lv = ip->lv;
  const lp_Gram *g = ip->gram;
  const uint32_t *sa = &g->slot[g->at[u]], len = g->len[u], es = lv->nv + e;
  const double *va = &g->val[g->at[u]];
  const uint32_t v0 = lv->edgeVerts[2 * e], v1 = lv->edgeVerts[2 * e + 1], a = lv->vertVerts.start[u];
  const uint32_t n = lv->vertVerts.start[u + 1] - a;
  uint32_t pe = UINT32_MAX; /* es: u's ring edge towards the other endpoint, or the opposite edge of the face */
  if (u == v0 || u == v1) {
    const uint32_t j = u == v0 ? j1 : j0;
    if (j != UINT32_MAX) pe = 2 + 2 * (j - a);
  } else if (j0 != UINT32_MAX && j1 != UINT32_MAX) {
    const uint32_t d0 = j0 - a, d1 = j1 - a, lo = d0 < d1 ? d0 : d1, hi = d0 < d1 ? d1 : d0;
    /* face k lies between ring edges k and k + 1 */
    const uint32_t k = hi == lo + 1 ? lo : (lo == 0 && hi == n - 1 && n > 2) ? hi : UINT32_MAX;
    if (k != UINT32_MAX) pe = 1 + 2 * n + k;
  }
  /* psi's terms by slot; the edge's sits last in the list (after u and the ring vertices), the endpoints'
   * come in the order of their positions */
  uint32_t p0 = UINT32_MAX, p1 = UINT32_MAX;
  double te = 0, t0 = 0, t1 = 0;
  int ok = g->clean[u] && nb <= 3, hasE = 0;
  for (uint32_t i = 0; i < nb && ok; i++) {
    const uint32_t x = sb[i];
    const uint32_t q = x == es ? pe : x == u ? 0 : x == v0 && j0 != UINT32_MAX ? 1 + 2 * (j0 - a)
                       : x == v1 && j1 != UINT32_MAX ? 1 + 2 * (j1 - a) : UINT32_MAX;
    ok = q < len && sa[q] == x;
    const double tq = ok ? va[q] * vb[i] : 0;
    if (x == es) { te = tq; hasE = 1; }
    else if (x == v0) { p0 = q; t0 = tq; }
    else { p1 = q; t1 = tq; }
  }
  if (!ok || !hasE) return lp_dotPsi(sa, va, len, sb, vb, nb);
  double s = 0;
  if (p0 < p1) {
    s += t0;
    if (p1 != UINT32_MAX) s += t1;
  } else {
    if (p1 != UINT32_MAX) s += t1;
    if (p0 != UINT32_MAX) s += t0;
  }
  s += te;
  return s;
}

/* Update vertices and weights of edge e (true units); returns their count (<= 4), 0 if singular. */
static int lp_omega(lp_Ip *ip, uint32_t e, uint32_t *U, double *w) {
  const lift_Level *lv = ip->lv;
  const uint32_t v0 = lv->edgeVerts[2 * e], v1 = lv->edgeVerts[2 * e + 1], es = lv->nv + e;
  const int m = lp_updateVerts(ip, e, U);
  int cached = ip->gram && !ip->restrict1d;
  uint32_t off[6];
  ip->n = 0;
  for (int i = 0; i < m && cached; i++) cached = lp_gramPhi(ip, U[i]);
  for (int i = 0; i < m; i++) {
    off[i] = ip->n;
    if (!cached) {
      lp_phi(ip, U[i]);
      lp_flush(ip, off[i]);
    }
  }
  off[m] = ip->n;
  /* psi_e: unit at the edge slot plus the S4 update of the endpoints that use this edge */
  lp_add(ip, es, 1.0);
  for (int i = 0; i < 2; i++) {
    const uint32_t x = i ? v1 : v0;
    if (!lv->vertBoundary[x] || ip->restrict1d) lp_add(ip, x, ip->delta[x]);
  }
  lp_flush(ip, off[m]);
  off[m + 1] = ip->n;
  double G[4][4], r[4];
  for (int i = 0; i < m; i++) {
    if (cached) {
      uint32_t jr[4];
      for (int j = 0; j <= i; j++) G[i][j] = G[j][i] = lp_gramDot(ip, U[i], U[j], &jr[j]);
      /* ring entries of U[i] for v0 (U[0]) and v1 (U[1] unless v1 == v0) */
      uint32_t j0 = i > 0 ? jr[0] : UINT32_MAX, j1 = i > 1 && U[1] == v1 ? jr[1] : UINT32_MAX;
      if (U[i] == v0) j1 = ip->gram->ePos[2 * e];
      else if (U[i] == v1) j0 = ip->gram->ePos[2 * e + 1];
      r[i] = -lp_psiAt(ip, e, U[i], j0, j1, &ip->list[off[m]], &ip->vals[off[m]], off[m + 1] - off[m]);
    } else {
      for (int j = 0; j <= i; j++) G[i][j] = G[j][i] = lp_dot(ip, off[i], off[i + 1], off[j], off[j + 1]);
      r[i] = -lp_dot(ip, off[i], off[i + 1], off[m], off[m + 1]);
    }
  }
  if (!cached) return lp_solve(G, r, m, w) ? m : 0;
  return lp_gramSolve(ip->gram, G, r, m, w);
}

/* Gram cache for the edges of lv; lp_gramFree frees it (also after a failed init). */
static int lp_gramInit(lp_Gram *g, const lift_Level *lv) {
  const size_t nv = lv->nv, nr = lv->vertVerts.start[nv];
  const size_t bound = nv + 2 * nr + lv->vertFaces.start[nv]; /* lp_phi's lp_add calls, proper faces */
  memset(g, 0, sizeof *g);
  g->cap = bound;
  for (g->maxSys = 16; g->maxSys < nv / 4 && g->maxSys < (1u << 30); g->maxSys *= 2) {}
  g->at = malloc((nv + 1) * sizeof *g->at);
  g->len = malloc((nv + 1) * sizeof *g->len);
  g->slot = malloc((bound + 1) * sizeof *g->slot);
  g->val = malloc((bound + 1) * sizeof *g->val);
  g->self = malloc((nv + 1) * sizeof *g->self);
  g->ring = malloc((nr + 1) * sizeof *g->ring);
  g->hasSelf = lift_allocZero(nv + 1, 1);
  g->hasRing = lift_allocZero(nr + 1, 1);
  g->clean = malloc(nv + 1);
  g->ePos = malloc((2 * (size_t)lv->ne + 1) * sizeof *g->ePos);
  if (!g->at || !g->len || !g->slot || !g->val || !g->self || !g->ring || !g->hasSelf || !g->hasRing || !g->clean ||
      !g->ePos)
    return LIFT_ERR_MEMORY;
  memset(g->len, 0xff, (nv + 1) * sizeof *g->len);
  memset(g->ePos, 0xff, 2 * (size_t)lv->ne * sizeof *g->ePos);
  for (uint32_t v = (uint32_t)nv; v-- > 0;) /* backwards: the first entry wins */
    for (uint32_t j = lv->vertEdges.start[v + 1]; j-- > lv->vertEdges.start[v];) {
      const uint32_t e = lv->vertEdges.idx[j] - (uint32_t)nv;
      if (e < lv->ne)
        for (int s = 0; s < 2; s++)
          if (lv->edgeVerts[2 * e + s] == v) g->ePos[2 * e + s] = j;
    }
  return LIFT_OK;
}
static void lp_gramFree(lp_Gram *g) {
  free(g->at);
  free(g->len);
  free(g->slot);
  free(g->val);
  free(g->self);
  free(g->ring);
  free(g->hasSelf);
  free(g->hasRing);
  free(g->clean);
  free(g->ePos);
  free(g->sysKey);
  free(g->sysW);
  free(g->sysM);
  free(g->sysTab);
}

/* ---- prepare --------------------------------------------------------------------------------------- */
/* Edges that take the regular weights (SCHEMES.md 4.3): both wings, and endpoints and wings interior, of valence
 * 5 to 9, with interior ring neighbours. The regular weights are the exact solution of the system of an edge in
 * the valence-6 lattice (MATH.md); since format 6 they serve every edge near it too (any weights keep the
 * transform lossless): solving those edges' own systems coded the corpus within 0.2% of the same bytes and took up
 * to 40% of a Loop stream's decoding time. Valences 3 and 4 keep their solve: there the regular weights let the
 * worst-case coefficient gain grow from 17 to 327 (valence 3) or 28 (valence 4) over four levels (tests/t_lift.c,
 * adversarialTest); above 9 the gain climbs with the valence (a valence-16 apex: 9.3 -> 14.0). */
static int lp_isRegularEdge(const lp_State *st, const lift_Level *lv, uint32_t e) {
  const uint32_t *v = &lv->edgeVerts[2 * e], *w = &lv->edgeWings[2 * e];
  return w[0] != LIFT_NONE && w[1] != LIFT_NONE && st->inner[v[0]] && st->inner[v[1]] && st->inner[w[0]] &&
         st->inner[w[1]];
}

/* Scales, beta and delta, and the A1 and A2 rows: cheap, and all that previews and the coarser levels need.
 * The update weights (A3), most of a Loop plan's set-up, follow in lp_finish. */
static int lp_prepare(void **state, const lift_Level *lv, double *sigF, double *sigC) {
  *state = NULL;
  if (lv->topo != LIFT_TOPO_TRI || lv->nFine != lv->nv + lv->ne || !lv->edgeWings) return LIFT_ERR_TOPOLOGY;
  const uint32_t nv = lv->nv, ne = lv->ne;
  for (uint32_t v = 0; v < nv; v++)
    if (lv->vertVerts.start[v + 1] - lv->vertVerts.start[v] > LIFT_MAX_ROW / 2) return LIFT_ERR_TOPOLOGY;
  lp_State *st = calloc(1, sizeof *st);
  if (!st) return LIFT_ERR_MEMORY;
  st->nv = nv;
  st->ne = ne;
  double *wtmp = malloc((2 * LIFT_MAX_ROW + 8) * sizeof *wtmp);
  st->alpha = malloc(((size_t)nv + 1) * sizeof(double));
  st->nbrW = malloc(((size_t)nv + 1) * sizeof(double));
  st->beta = malloc(((size_t)nv + 1) * sizeof(double));
  st->delta = malloc(((size_t)nv + 1) * sizeof(double));
  st->inner = malloc((size_t)nv + 1);
  st->upV = malloc(4 * ((size_t)ne + 1) * sizeof *st->upV);
  st->upW = malloc(4 * ((size_t)ne + 1) * sizeof *st->upW);
  st->chunks = (uint32_t)(((uint64_t)ne + LP_CHUNK - 1) / LP_CHUNK);
  atomic_init(&st->span, (uint64_t)st->chunks << 32);
  atomic_init(&st->left, st->chunks);
  atomic_init(&st->callers, 0);
  int rc = (wtmp && st->alpha && st->nbrW && st->beta && st->delta && st->inner && st->upV && st->upW) ? LIFT_OK
                                                                                                   : LIFT_ERR_MEMORY;
  if (rc == LIFT_OK) rc = lp_rowsAlloc(&st->a1, nv, lv->vertEdges.start[nv]);
  if (rc == LIFT_OK) rc = lp_rowsAlloc(&st->a2, ne, 4 * (size_t)ne);
  if (rc != LIFT_OK) goto done;

  lp_QuantLast qlast = {{0}, {0}, 0, 0};
  double *alpha = st->alpha, *nbrW = st->nbrW;
  /* beta, delta, alpha; coarse scales; A1 rows */
  for (uint32_t v = 0; v < nv; v++) {
    const uint32_t n = lv->vertVerts.start[v + 1] - lv->vertVerts.start[v];
    if (lv->vertBoundary[v]) {
      alpha[v] = 0.75; st->beta[v] = 0.5; st->delta[v] = 0.25;
    } else {
      alpha[v] = n >= 3 ? lp_alpha(n) : 1.0;
      nbrW[v] = (1.0 - alpha[v]) / (double)n;
      st->beta[v] = (8 * alpha[v] - 3) / 5;
      st->delta[v] = n ? (1 - st->beta[v]) / (double)n : 0.0;
    }
    sigC[v] = st->beta[v] * sigF[v];
  }
  for (uint32_t v = 0; v < nv; v++) {
    const uint32_t a = lv->vertVerts.start[v], b = lv->vertVerts.start[v + 1];
    int ok = !lv->vertBoundary[v] && b - a >= 5 && b - a <= 9;
    for (uint32_t j = a; j < b && ok; j++) ok = !lv->vertBoundary[lv->vertVerts.idx[j]];
    st->inner[v] = (uint8_t)ok;
  }
  for (uint32_t e = 0; e < ne; e++) st->solves += !lp_isRegularEdge(st, lv, e);
  for (uint32_t v = 0, k = 0; v < nv && rc == LIFT_OK; v++) {
    const uint32_t a = lv->vertEdges.start[v], b = lv->vertEdges.start[v + 1];
    st->a1.start[v] = k;
    uint32_t m = 0;
    for (uint32_t j = a; j < b; j++) {
      if (lv->vertBoundary[v] && j != a && j != b - 1) continue; /* boundary: the two boundary edges */
      const uint32_t es = lv->vertEdges.idx[j];
      st->a1.slot[k + m] = es;
      wtmp[m++] = st->delta[v] * sigF[v] / sigF[es];
    }
    rc = lp_quantRow(&qlast, wtmp, m, &st->a1.q[k], &st->a1.shift[v]);
    k += m;
    st->a1.start[v + 1] = k;
  }
  /* A2 rows: predict in stored units */
  for (uint32_t e = 0; e < ne && rc == LIFT_OK; e++) {
    const uint32_t es = nv + e, bnd = (uint32_t)lp_isBoundaryEdge(lv, e);
    const uint32_t nb[4] = {lv->edgeVerts[2 * e], lv->edgeVerts[2 * e + 1], lv->edgeWings[2 * e], lv->edgeWings[2 * e + 1]};
    st->a2.start[e] = 4 * e;
    st->a2.start[e + 1] = 4 * e + 4;
    for (int i = 0; i < 4; i++) {
      const double c = bnd ? (i < 2 ? 0.5 : 0.0) : (i < 2 ? 0.375 : 0.125);
      const int use = c != 0 && nb[i] != LIFT_NONE;
      st->a2.slot[4 * e + i] = use ? nb[i] : 0;
      wtmp[i] = use ? sigF[es] * c / sigC[nb[i]] : 0.0;
    }
    rc = lp_quantRow(&qlast, wtmp, 4, &st->a2.q[4 * e], &st->a2.shift[e]);
  }
done:
  free(wtmp);
  if (rc != LIFT_OK) { lp_free(st); return rc; }
  *state = st;
  return LIFT_OK;
}

/* The update weights (lp_omega per edge, MATH.md section 3), computed in chunks of LP_CHUNK edges that any
 * number of lp_finish callers share: the first takes chunks from the front, later ones from the back, so each
 * works through contiguous edges (its Gram cache stays warm). Every caller has its own cache and scratch; the
 * weights of an edge do not depend on who computes them (the caches are exact memos). */
/* Take the next chunk from the front or the back of the span [lo, hi) packed in *span. */
static int lp_takeChunk(_Atomic uint64_t *span, int back, uint32_t *chunk) {
  uint64_t cur = atomic_load(span);
  for (;;) {
    const uint32_t lo = (uint32_t)cur, hi = (uint32_t)(cur >> 32);
    if (lo >= hi) return 0;
    const uint64_t next = back ? ((uint64_t)(hi - 1) << 32) | lo : ((uint64_t)hi << 32) | (lo + 1);
    if (atomic_compare_exchange_weak(span, &cur, next)) {
      *chunk = back ? hi - 1 : lo;
      return 1;
    }
  }
}

static void lp_edgeWeights(lp_State *st, lp_Ip *ip, const lift_Level *lv, uint32_t e0, uint32_t e1) {
  static const double k_regular[4] = {-10164.0 / 35675, -10164.0 / 35675, 2554.0 / 35675, 2554.0 / 35675};
  for (uint32_t e = e0; e < e1; e++) {
    const uint32_t *v = &lv->edgeVerts[2 * e], *w = &lv->edgeWings[2 * e];
    uint32_t *upV = &st->upV[4 * (size_t)e];
    double *upW = &st->upW[4 * (size_t)e];
    int m;
    if (lp_isRegularEdge(st, lv, e)) {
      const uint32_t nb[4] = {v[0], v[1], w[0], w[1]};
      for (int i = 0; i < 4; i++) { upV[i] = nb[i]; upW[i] = k_regular[i]; }
      m = 4;
    } else {
      m = lp_omega(ip, e, upV, upW);
    }
    for (int i = m; i < 4; i++) upV[i] = LIFT_NONE;
  }
}

/* The edges' weights gathered per vertex into the A3 rows, in stored units (sigF NULL: the finest level). */
static int lp_gather(lp_State *st, const lift_Level *lv, const double *sigF, const double *sigC) {
  const uint32_t nv = lv->nv, ne = lv->ne;
  const uint32_t *upV = st->upV;
  size_t total = 0;
  for (size_t i = 0; i < 4 * (size_t)ne; i++) total += upV[i] != LIFT_NONE;
  int rc = lp_rowsAlloc(&st->a3, nv, total);
  if (rc != LIFT_OK) return rc;
  uint32_t *cnt = st->a3.start + 1; /* counting sort by vertex, edges ascending within a row */
  for (size_t i = 0; i < 4 * (size_t)ne; i++)
    if (upV[i] != LIFT_NONE) cnt[upV[i]]++;
  for (uint32_t v = 0; v < nv; v++) st->a3.start[v + 1] += st->a3.start[v];
  uint32_t *fill = malloc(((size_t)nv + 1) * sizeof *fill);
  double *wq = malloc((total + 1) * sizeof *wq);
  lp_QuantLast qlast = {{0}, {0}, 0, 0};
  if (!fill || !wq) rc = LIFT_ERR_MEMORY;
  if (rc == LIFT_OK) {
    memcpy(fill, st->a3.start, (size_t)nv * sizeof *fill);
    for (uint32_t e = 0; e < ne; e++)
      for (int i = 0; i < 4; i++) {
        const uint32_t u = upV[4 * (size_t)e + i];
        if (u == LIFT_NONE) continue;
        st->a3.slot[fill[u]] = nv + e;
        wq[fill[u]++] = st->upW[4 * (size_t)e + i] * sigC[u] / (sigF ? sigF[nv + e] : 1.0);
      }
    for (uint32_t v = 0; v < nv && rc == LIFT_OK; v++) {
      const uint32_t a = st->a3.start[v], m = st->a3.start[v + 1] - a;
      if (m > 2 * LIFT_MAX_ROW) rc = LIFT_ERR_TOPOLOGY;
      else rc = lp_quantRow(&qlast, &wq[a], m, &st->a3.q[a], &st->a3.shift[v]);
    }
  }
  free(fill);
  free(wq);
  return rc;
}

/* lift_SchemeOps.finish: this caller's share of the chunks; the caller that completes the last one gathers the
 * A3 rows (*complete = 1, the step's result). Other callers return LIFT_OK (or LIFT_ERR_MEMORY if their scratch
 * could not be allocated; then they took no chunk). */
static int lp_finish(void *state, const lift_Level *lv, const double *sigF, const double *sigC, const _Atomic int *cancel,
                     int *complete) {
  lp_State *st = state;
  *complete = 0;
  const int back = atomic_fetch_add(&st->callers, 1) > 0;
  const uint64_t span = atomic_load(&st->span);
  if (atomic_load(cancel) || (st->chunks && (uint32_t)span >= (uint32_t)(span >> 32)))
    return LIFT_OK; /* cancelled, or all taken: spare the scratch */
  /* the solves' scratch, only where some edge solves (none on bases of valences 5 to 9 alone) */
  const int solves = st->solves != 0;
  double *dense = solves ? lift_allocZero((size_t)lv->nFine + 1, sizeof *dense) : NULL;
  uint32_t *list = solves ? malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *list) : NULL;
  double *vals = solves ? malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *vals) : NULL;
  lp_Gram gram;
  memset(&gram, 0, sizeof gram);
  int rc = solves ? lp_gramInit(&gram, lv) : LIFT_OK;
  if (solves && (!dense || !list || !vals)) rc = LIFT_ERR_MEMORY;
  int last = 0;
  if (rc == LIFT_OK) {
    lp_Ip ip;
    uint32_t c;
    for (int have = 0; !atomic_load(cancel) && lp_takeChunk(&st->span, back, &c); have = 1) {
      if (!have) { /* st's inputs live until the last chunk completes, so only read them holding one */
        gram.nbrW = st->nbrW;
        ip = (lp_Ip){lv, st->alpha, st->delta, dense, list, vals, 0, 0, &gram};
      }
      const uint32_t e0 = c * LP_CHUNK, e1 = lv->ne - e0 > LP_CHUNK ? e0 + LP_CHUNK : lv->ne;
      lp_edgeWeights(st, &ip, lv, e0, e1);
      last |= atomic_fetch_sub(&st->left, 1) == 1;
    }
    if (st->chunks == 0) last = !atomic_exchange(&st->left, 1); /* no edges: the first caller completes */
  }
  lp_gramFree(&gram);
  free(dense);
  free(list);
  free(vals);
  if (!last) return rc;
  *complete = 1;
  rc = lp_gather(st, lv, sigF, sigC);
  if (rc == LIFT_OK) { /* what only the chunks needed */
    free(st->alpha), free(st->nbrW), free(st->inner), free(st->upV), free(st->upW);
    st->alpha = st->nbrW = st->upW = NULL;
    st->inner = NULL;
    st->upV = NULL;
  }
  return rc;
}

/* ---- kernels --------------------------------------------------------------------------------------- */
/* One lift: each row's target gets sign * its rounded weighted sum. Coordinate c of a row reads only
 * coordinate c of its slots, so summing the three coordinates in one sweep over the row (reading before
 * writing) gives what three sweeps did. */
static int lp_pass(const lp_Rows *r, uint32_t rows, uint32_t first, int sign, int32_t *xyz) {
  int ovf = 0;
  for (uint32_t i = 0; i < rows; i++) {
    int64_t acc[3] = {0, 0, 0};
    for (uint32_t j = r->start[i]; j < r->start[i + 1]; j++) {
      const int64_t q = r->q[j];
      const int32_t *x = &xyz[3 * (size_t)r->slot[j]];
      acc[0] += q * x[0];
      acc[1] += q * x[1];
      acc[2] += q * x[2];
    }
    const int s = r->shift[i];
    int32_t *t = &xyz[3 * ((size_t)first + i)];
    for (int c = 0; c < 3; c++) t[c] = lift_store(t[c] + sign * (s ? lp_roundShift(acc[c], s) : acc[c]), &ovf);
  }
  return ovf;
}

static int lp_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  const lp_State *st = state;
  int ovf = lp_pass(&st->a1, st->nv, 0, -1, xyz);
  ovf |= lp_pass(&st->a2, st->ne, st->nv, -1, xyz);
  ovf |= lp_pass(&st->a3, st->nv, 0, -1, xyz);
  return ovf;
}
static void lp_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  const lp_State *st = state;
  (void)lp_pass(&st->a3, st->nv, 0, +1, xyz);
  (void)lp_pass(&st->a2, st->ne, st->nv, +1, xyz);
  (void)lp_pass(&st->a1, st->nv, 0, +1, xyz);
}

/* Loop subdivision with zero details: S2, S3, S4 in true units. */
static void lp_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const lp_State *st = state;
  const uint32_t nv = lv->nv;
  for (uint32_t e = 0; e < lv->ne; e++) {
    const uint32_t *v = &lv->edgeVerts[2 * e], *w = &lv->edgeWings[2 * e];
    const int bnd = w[0] == LIFT_NONE || w[1] == LIFT_NONE;
    for (int c = 0; c < 3; c++) {
      double s = bnd ? 0.5 * (pos[3 * (size_t)v[0] + c] + pos[3 * (size_t)v[1] + c])
                     : 0.375 * (pos[3 * (size_t)v[0] + c] + pos[3 * (size_t)v[1] + c]) +
                           0.125 * (pos[3 * (size_t)w[0] + c] + pos[3 * (size_t)w[1] + c]);
      pos[3 * ((size_t)nv + e) + c] = s;
    }
  }
  for (uint32_t v = 0; v < nv; v++)
    for (int c = 0; c < 3; c++) {
      double s = 0;
      for (uint32_t j = st->a1.start[v]; j < st->a1.start[v + 1]; j++) s += pos[3 * (size_t)st->a1.slot[j] + c];
      pos[3 * (size_t)v + c] = st->beta[v] * pos[3 * (size_t)v + c] + st->delta[v] * s;
    }
}

const lift_SchemeOps lift_opsLoop = {LIFT_LOOP, LIFT_TOPO_TRI, "loop", lp_prepare, lp_free, lp_fwd, lp_inv, lp_refineZero, NULL, NULL, lp_finish};

/* Test hook (lift_impl.h): true-unit update weights of edge e of a Loop level. */
int lift_loopUpdateWeights(const lift_Level *lv, uint32_t e, uint32_t *verts, double *w) {
  if (!lv || lv->topo != LIFT_TOPO_TRI || e >= lv->ne) return -1;
  const uint32_t nv = lv->nv;
  double *alpha = malloc(((size_t)nv + 1) * sizeof *alpha), *delta = malloc(((size_t)nv + 1) * sizeof *delta);
  double *dense = lift_allocZero((size_t)lv->nFine + 1, sizeof *dense);
  uint32_t *list = malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *list);
  double *vals = malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *vals);
  int m = -1;
  if (alpha && delta && dense && list && vals) {
    for (uint32_t v = 0; v < nv; v++) {
      const uint32_t n = lv->vertVerts.start[v + 1] - lv->vertVerts.start[v];
      if (lv->vertBoundary[v]) { alpha[v] = 0.75; delta[v] = 0.25; continue; }
      alpha[v] = n >= 3 ? lp_alpha(n) : 1.0;
      delta[v] = n ? (1 - (8 * alpha[v] - 3) / 5) / (double)n : 0.0;
    }
    lp_Ip ip = {lv, alpha, delta, dense, list, vals, 0, 0, NULL};
    m = lp_omega(&ip, e, verts, w);
  }
  free(alpha); free(delta); free(dense); free(list); free(vals);
  return m;
}
