/* lift_loop.c -- Loop wavelets (MATH.md section 3) with scale tracking (R3) and the orthogonalizing
 * update. Synthesis per level: S1 update v_i += w_i(e) d_e, S2 predict e = d + 3/8(v0+v1) + 1/8(w0+w1),
 * S3 scaling v <- beta v (dropped: tracked in sigma), S4 v += delta * sum of v's edges. Boundary:
 * e = (v0+v1)/2 on boundary edges, boundary vertices beta = 1/2, delta = 1/4 over their two boundary
 * edges (= 3/4 v + 1/8 (vl+vr)); boundary-edge update weights come from the 1D boundary-curve system.
 *
 * Integer form: three rounded lifts A1 (undo S4), A2 (undo S2), A3 (undo S1), each a row of fixed-point
 * weights q_j with its own shift s: term = floor(sum q_j x_j / 2^s + 1/2). Rows keep sum |q_j| < 2^30,
 * so with int32 values every accumulator stays below 2^61. */
#include <stdlib.h>
#include <string.h>
#include "lift_impl.h"

typedef struct {
  uint32_t *start;  /* rows + 1 */
  uint32_t *slot;
  int32_t *q;
  uint8_t *shift;   /* per row */
} lp_Rows;

typedef struct {
  uint32_t nv, ne;
  double *beta, *delta; /* per coarse vertex, for the float refinement */
  lp_Rows a1;           /* nv rows: v from its update edges            */
  lp_Rows a2;           /* ne rows of 4 (slot 0 / weight 0 padding)    */
  lp_Rows a3;           /* nv rows: v from the details it is updated by */
} lp_State;

static double lp_alpha(uint32_t n) {
  const double t = 0.375 + 0.25 * lift_cos2pi(1, n);
  return 0.375 + t * t;
}

/* Quantize one row of m weights: the largest shift s <= 40 with max|w| 2^s < 2^(29 - lg), lg = ceil(log2 m),
 * so every |q_j| <= 2^(29 - lg) and sum |q_j| <= 2^29. Powers of two scale exactly: the search is exact. */
static const double k_pow2[41] = {0x1p0, 0x1p1, 0x1p2, 0x1p3, 0x1p4, 0x1p5, 0x1p6, 0x1p7, 0x1p8, 0x1p9, 0x1p10, 0x1p11, 0x1p12, 0x1p13, 0x1p14, 0x1p15, 0x1p16, 0x1p17, 0x1p18, 0x1p19, 0x1p20, 0x1p21, 0x1p22, 0x1p23, 0x1p24, 0x1p25, 0x1p26, 0x1p27, 0x1p28, 0x1p29, 0x1p30, 0x1p31, 0x1p32, 0x1p33, 0x1p34, 0x1p35, 0x1p36, 0x1p37, 0x1p38, 0x1p39, 0x1p40};
static int lp_quant(const double *w, uint32_t m, int32_t *q, uint8_t *shift) {
  uint32_t lg = 0;
  while ((1u << lg) < m) lg++;
  const double lim = k_pow2[29 - lg];
  double mx = 0;
  for (uint32_t j = 0; j < m; j++) mx = w[j] < 0 ? (-w[j] > mx ? -w[j] : mx) : (w[j] > mx ? w[j] : mx);
  if (!(mx < lim)) return LIFT_ERR_RANGE; /* also rejects NaN */
  int lo = 0, hi = 40; /* invariant: mx * 2^lo < lim; find the largest such s */
  while (lo < hi) {
    const int mid = (lo + hi + 1) / 2;
    if (mx * k_pow2[mid] < lim) lo = mid;
    else hi = mid - 1;
  }
  const double scale = k_pow2[lo];
  for (uint32_t j = 0; j < m; j++) {
    double v = w[j] * scale + 0.5;
    double f = (double)(int64_t)v;
    if (f > v) f -= 1.0; /* floor */
    q[j] = (int32_t)f;
  }
  *shift = (uint8_t)lo;
  return LIFT_OK;
}

static inline int64_t lp_row(const lp_Rows *r, uint32_t row, const int32_t *xyz, int c) {
  int64_t acc = 0;
  for (uint32_t j = r->start[row]; j < r->start[row + 1]; j++) acc += (int64_t)r->q[j] * xyz[3 * (size_t)r->slot[j] + c];
  const int s = r->shift[row];
  return s ? lift_roundShift(acc, s) : acc;
}

static int lp_rowsAlloc(lp_Rows *r, uint32_t rows, size_t entries) {
  r->start = calloc((size_t)rows + 1, sizeof *r->start);
  r->slot = malloc((entries + 1) * sizeof *r->slot);
  r->q = calloc(entries + 1, sizeof *r->q);
  r->shift = calloc((size_t)rows + 1, 1);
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
typedef struct {
  const lift_Level *lv;
  const double *alpha;    /* per coarse vertex: fine self weight (interior alpha, boundary 3/4) */
  const double *delta;
  double *dense;          /* nFine scratch, kept zero between uses */
  uint32_t *list;         /* touched slots */
  double *vals;
  uint32_t n;
  int restrict1d;         /* only boundary fine slots (boundary-curve system) */
} lp_Ip;

static int lp_slotOn(const lp_Ip *ip, uint32_t slot) {
  if (!ip->restrict1d) return 1;
  const lift_Level *lv = ip->lv;
  return slot < lv->nv ? lv->vertBoundary[slot] != 0 : lp_isBoundaryEdge(lv, slot - lv->nv);
}
static void lp_add(lp_Ip *ip, uint32_t slot, double v) {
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
  lp_add(ip, u, ip->alpha[u]);
  for (uint32_t j = lv->vertVerts.start[u]; j < lv->vertVerts.start[u + 1]; j++) {
    const uint32_t x = lv->vertVerts.idx[j], es = lv->vertEdges.idx[j];
    if (lv->vertBoundary[x]) lp_add(ip, x, lp_isBoundaryNbr(lv, x, u) ? 0.125 : 0.0);
    else lp_add(ip, x, (1.0 - ip->alpha[x]) / (double)(lv->vertVerts.start[x + 1] - lv->vertVerts.start[x]));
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

static double lp_dot(lp_Ip *ip, uint32_t a0, uint32_t a1, uint32_t b0, uint32_t b1) {
  for (uint32_t i = b0; i < b1; i++) ip->dense[ip->list[i]] += ip->vals[i];
  double s = 0;
  for (uint32_t i = a0; i < a1; i++) s += ip->vals[i] * ip->dense[ip->list[i]];
  for (uint32_t i = b0; i < b1; i++) ip->dense[ip->list[i]] = 0;
  return s;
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

/* Update vertices and weights of edge e (true units); returns their count (<= 4). */
static int lp_omega(lp_Ip *ip, uint32_t e, uint32_t *U, double *w) {
  const lift_Level *lv = ip->lv;
  const uint32_t v0 = lv->edgeVerts[2 * e], v1 = lv->edgeVerts[2 * e + 1], es = lv->nv + e;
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
  uint32_t off[6];
  ip->n = 0;
  for (int i = 0; i < m; i++) {
    off[i] = ip->n;
    lp_phi(ip, U[i]);
    lp_flush(ip, off[i]);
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
    for (int j = 0; j <= i; j++) G[i][j] = G[j][i] = lp_dot(ip, off[i], off[i + 1], off[j], off[j + 1]);
    r[i] = -lp_dot(ip, off[i], off[i + 1], off[m], off[m + 1]);
  }
  if (!lp_solve(G, r, m, w)) return 0;
  return m;
}

/* ---- prepare --------------------------------------------------------------------------------------- */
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
  double *alpha = malloc(((size_t)nv + 1) * sizeof *alpha);
  double *dense = calloc((size_t)lv->nFine + 1, sizeof *dense);
  uint32_t *list = malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *list);
  double *vals = malloc(8 * (LIFT_MAX_ROW + 8) * sizeof *vals);
  uint32_t *upV = malloc(4 * ((size_t)ne + 1) * sizeof *upV);
  double *upW = malloc(4 * ((size_t)ne + 1) * sizeof *upW);
  double *wtmp = malloc((2 * LIFT_MAX_ROW + 8) * sizeof *wtmp);
  st->beta = malloc(((size_t)nv + 1) * sizeof(double));
  st->delta = malloc(((size_t)nv + 1) * sizeof(double));
  int rc = (alpha && dense && list && vals && upV && upW && wtmp && st->beta && st->delta) ? LIFT_OK : LIFT_ERR_MEMORY;
  if (rc == LIFT_OK) rc = lp_rowsAlloc(&st->a1, nv, lv->vertEdges.start[nv]);
  if (rc == LIFT_OK) rc = lp_rowsAlloc(&st->a2, ne, 4 * (size_t)ne);
  if (rc != LIFT_OK) goto done;

  /* beta, delta, alpha; coarse scales; A1 rows */
  for (uint32_t v = 0; v < nv; v++) {
    const uint32_t n = lv->vertVerts.start[v + 1] - lv->vertVerts.start[v];
    if (lv->vertBoundary[v]) {
      alpha[v] = 0.75; st->beta[v] = 0.5; st->delta[v] = 0.25;
    } else {
      alpha[v] = n >= 3 ? lp_alpha(n) : 1.0;
      st->beta[v] = (8 * alpha[v] - 3) / 5;
      st->delta[v] = n ? (1 - st->beta[v]) / (double)n : 0.0;
    }
    sigC[v] = st->beta[v] * sigF[v];
  }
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
    rc = lp_quant(wtmp, m, &st->a1.q[k], &st->a1.shift[v]);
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
    rc = lp_quant(wtmp, 4, &st->a2.q[4 * e], &st->a2.shift[e]);
  }
  /* update weights per edge, then gathered per vertex into A3 rows */
  if (rc == LIFT_OK) {
    lp_Ip ip = {lv, alpha, st->delta, dense, list, vals, 0, 0};
    size_t total = 0;
    /* Fast path (most edges of fine levels): when both endpoints and wings are interior vertices of
     * valence 6 whose neighbours are all interior of valence 6, the system is the regular one, whose
     * exact solution MATH.md gives; it is used as is (any weights keep the transform lossless). */
    uint8_t *reg = malloc((size_t)nv + 1), *regEdge = malloc((size_t)ne + 1);
    if (!reg || !regEdge) rc = LIFT_ERR_MEMORY;
    for (uint32_t v = 0; v < nv && reg; v++) {
      const uint32_t a = lv->vertVerts.start[v], b = lv->vertVerts.start[v + 1];
      int ok = !lv->vertBoundary[v] && b - a == 6;
      for (uint32_t j = a; j < b && ok; j++) {
        const uint32_t x = lv->vertVerts.idx[j];
        ok = !lv->vertBoundary[x] && lv->vertVerts.start[x + 1] - lv->vertVerts.start[x] == 6;
      }
      reg[v] = (uint8_t)ok;
    }
    static const double k_regular[4] = {-10164.0 / 35675, -10164.0 / 35675, 2554.0 / 35675, 2554.0 / 35675};
    for (uint32_t e = 0; e < ne && rc == LIFT_OK; e++) {
      const uint32_t *v = &lv->edgeVerts[2 * e], *w = &lv->edgeWings[2 * e];
      regEdge[e] = (uint8_t)(w[0] != LIFT_NONE && w[1] != LIFT_NONE && reg[v[0]] && reg[v[1]] && reg[w[0]] && reg[w[1]]);
    }
    for (uint32_t e = 0; e < ne && rc == LIFT_OK; e++) {
      int m;
      if (regEdge[e]) {
        const uint32_t nb[4] = {lv->edgeVerts[2 * e], lv->edgeVerts[2 * e + 1], lv->edgeWings[2 * e], lv->edgeWings[2 * e + 1]};
        for (int i = 0; i < 4; i++) { upV[4 * (size_t)e + i] = nb[i]; upW[4 * (size_t)e + i] = k_regular[i]; }
        m = 4;
      } else {
        m = lp_omega(&ip, e, &upV[4 * (size_t)e], &upW[4 * (size_t)e]);
      }
      for (int i = m; i < 4; i++) upV[4 * (size_t)e + i] = LIFT_NONE;
      total += (size_t)m;
    }
    free(reg);
    free(regEdge);
    if (rc == LIFT_OK) rc = lp_rowsAlloc(&st->a3, nv, total);
    if (rc == LIFT_OK) {
      uint32_t *cnt = st->a3.start + 1; /* counting sort by vertex, edges ascending within a row */
      for (size_t i = 0; i < 4 * (size_t)ne; i++)
        if (upV[i] != LIFT_NONE) cnt[upV[i]]++;
      for (uint32_t v = 0; v < nv; v++) st->a3.start[v + 1] += st->a3.start[v];
      uint32_t *fill = malloc(((size_t)nv + 1) * sizeof *fill);
      double *wq = malloc((total + 1) * sizeof *wq);
      if (!fill || !wq) rc = LIFT_ERR_MEMORY;
      if (rc == LIFT_OK) {
        memcpy(fill, st->a3.start, (size_t)nv * sizeof *fill);
        for (uint32_t e = 0; e < ne; e++)
          for (int i = 0; i < 4; i++) {
            const uint32_t u = upV[4 * (size_t)e + i];
            if (u == LIFT_NONE) continue;
            st->a3.slot[fill[u]] = nv + e;
            wq[fill[u]++] = upW[4 * (size_t)e + i] * sigC[u] / sigF[nv + e];
          }
        for (uint32_t v = 0; v < nv && rc == LIFT_OK; v++) {
          const uint32_t a = st->a3.start[v], m = st->a3.start[v + 1] - a;
          if (m > 2 * LIFT_MAX_ROW) rc = LIFT_ERR_TOPOLOGY;
          else rc = lp_quant(&wq[a], m, &st->a3.q[a], &st->a3.shift[v]);
        }
      }
      free(fill);
      free(wq);
    }
  }
done:
  free(alpha);
  free(dense);
  free(list);
  free(vals);
  free(upV);
  free(upW);
  free(wtmp);
  if (rc != LIFT_OK) { lp_free(st); return rc; }
  *state = st;
  return LIFT_OK;
}

/* ---- kernels --------------------------------------------------------------------------------------- */
static int lp_pass(const lp_Rows *r, uint32_t rows, uint32_t first, int sign, int32_t *xyz) {
  int ovf = 0;
  for (uint32_t i = 0; i < rows; i++)
    for (int c = 0; c < 3; c++) {
      int32_t *t = &xyz[3 * ((size_t)first + i) + c];
      *t = lift_store(*t + sign * lp_row(r, i, xyz, c), &ovf);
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

const lift_SchemeOps lift_opsLoop = {LIFT_LOOP, LIFT_TOPO_TRI, "loop", lp_prepare, lp_free, lp_fwd, lp_inv, lp_refineZero};

/* Test hook (lift_impl.h): true-unit update weights of edge e of a Loop level. */
int lift_loopUpdateWeights(const lift_Level *lv, uint32_t e, uint32_t *verts, double *w) {
  if (!lv || lv->topo != LIFT_TOPO_TRI || e >= lv->ne) return -1;
  const uint32_t nv = lv->nv;
  double *alpha = malloc(((size_t)nv + 1) * sizeof *alpha), *delta = malloc(((size_t)nv + 1) * sizeof *delta);
  double *dense = calloc((size_t)lv->nFine + 1, sizeof *dense);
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
    lp_Ip ip = {lv, alpha, delta, dense, list, vals, 0, 0};
    m = lp_omega(&ip, e, verts, w);
  }
  free(alpha); free(delta); free(dense); free(list); free(vals);
  return m;
}
