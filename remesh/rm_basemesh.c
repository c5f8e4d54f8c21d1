/* rm_basemesh.c -- rm_autoBase: an automatic coarse base mesh for any field.
 *
 * Manifold surface nets on a uniform grid of spacing h (cubic cells, world units):
 *  - Grid nodes are classified inside (F > iso) or outside; nodes outside f->bbox are forced outside, so the
 *    surface is closed. Every grid edge whose ends differ gives one quad (the dual quad around that edge,
 *    whose corners are the 4 cells sharing it), oriented with its normal from the inside node to the outside
 *    node.
 *  - Ambiguous grid squares (corners alternate in/out) are resolved by sampling F at the square centre: the
 *    inside corners are joined through the square when F(centre) > iso, separated otherwise. Both cells
 *    sharing a square derive the same decision, so every surface edge gets exactly two faces.
 *  - Within a cell, the surface-crossing edges form cycles (each crossing edge lies on two of the cell's
 *    squares); each cycle becomes its own vertex, placed at the mean of its edges' crossing points (found by
 *    bisection on F, so they lie on the surface even where F is far from linear across a coarse cell). So a
 *    cell with several surface sheets gets several vertices and every vertex has one disc of faces.
 *  - The remaining failure, two surface edges between the same two vertices (a tunnel one cell thin), is
 *    detected and the grid is retried with a slightly different spacing.
 * h is searched so the quad count is near targetFaces (count ~ area / h^2). If every crossing comes from the
 * forced outside layer (F > iso on the whole domain), or none exists, there is no surface. Then vertices are
 * Newton-projected with rm_project and relaxed tangentially (better angles) three times; a vertex whose
 * projection fails or jumps more than 2h keeps its last on-surface position (initially its nearest crossing).
 * Nets are built at five spacings around the target's and the one with the fewest folds (faces flipped against
 * the gradient, then corners turning the wrong way) is kept. For LIFT_TOPO_TRI each quad is split
 * along its shorter diagonal (the other one if that edge already exists). Components and genus are those
 * of the surface nets at the chosen h. Deterministic: no randomness, all loops in index order. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "remesh.h"

#define BASE_MAX_NODES (12u << 20)   /* grid samples per attempt */
#define BASE_DEFAULT_FACES 300
#define BASE_MAX_FACES (1u << 22)

typedef struct {
  double h, org[3];
  uint32_t n[3];        /* nodes per axis */
  double *val;          /* node values (forced-outside nodes keep their value; crossing uses t = 0.5) */
  uint8_t *in;          /* 1 inside */
  uint64_t nCross;      /* crossing edges = quads */
} bm_Grid;

static int bmErr(mesh_Err *err, int code, const char *msg) {
  if (err) snprintf(err->msg, sizeof err->msg, "%s", msg);
  return code;
}

static void gridFree(bm_Grid *g) {
  free(g->val);
  free(g->in);
  memset(g, 0, sizeof *g);
}

static inline size_t nodeIdx(const bm_Grid *g, long i, long j, long k) {
  return (size_t)i + (size_t)g->n[0] * ((size_t)j + (size_t)g->n[1] * (size_t)k);
}

/* Grid size for spacing h: centred on the bbox with at least one node layer outside it on each side. */
static uint64_t gridNodes(const rm_Field *f, double h, uint32_t n[3], double org[3]) {
  uint64_t tot = 1;
  for (int a = 0; a < 3; a++) {
    double e = f->bbox[3 + a] - f->bbox[a], cells = ceil(e / h) + 2;
    if (cells > 1e6) cells = 1e6;
    n[a] = (uint32_t)cells + 1;
    org[a] = 0.5 * (f->bbox[a] + f->bbox[3 + a]) - 0.5 * cells * h;
    tot *= n[a];
  }
  return tot;
}

static int gridSample(const rm_Field *f, double iso, double h, bm_Grid *g, mesh_Err *err) {
  memset(g, 0, sizeof *g);
  g->h = h;
  uint64_t tot = gridNodes(f, h, g->n, g->org);
  if (tot > BASE_MAX_NODES) return bmErr(err, MESH_ERR_LIMIT, "base mesh grid too fine");
  g->val = malloc((size_t)tot * sizeof *g->val);
  g->in = malloc((size_t)tot);
  if (!g->val || !g->in) {
    gridFree(g);
    return bmErr(err, MESH_ERR_MEMORY, "out of memory sampling the base mesh grid");
  }
  const double eps = 1e-9 * h;
  for (uint32_t k = 0; k < g->n[2]; k++)
    for (uint32_t j = 0; j < g->n[1]; j++)
      for (uint32_t i = 0; i < g->n[0]; i++) {
        const size_t id = nodeIdx(g, i, j, k);
        double p[3] = {g->org[0] + i * h, g->org[1] + j * h, g->org[2] + k * h}, v = 0, gr[3];
        int inside = 0;
        if (!f->eval(f, p, &v, gr) && isfinite(v)) {
          inside = v > iso;
          for (int a = 0; a < 3; a++)
            if (p[a] < f->bbox[a] - eps || p[a] > f->bbox[3 + a] + eps) inside = 0;
        } else {
          v = iso;
        }
        g->val[id] = v;
        g->in[id] = (uint8_t)inside;
      }
  uint64_t c = 0, genuine = 0;
  for (uint32_t k = 0; k < g->n[2]; k++)
    for (uint32_t j = 0; j < g->n[1]; j++)
      for (uint32_t i = 0; i < g->n[0]; i++) {
        const size_t id = nodeIdx(g, i, j, k);
        const size_t nb[3] = {1, g->n[0], (size_t)g->n[0] * g->n[1]};
        const uint32_t ijk[3] = {i, j, k};
        for (int a = 0; a < 3; a++) {
          if (ijk[a] + 1 >= g->n[a] || g->in[id] == g->in[id + nb[a]]) continue;
          c++;
          genuine += (g->val[id] > iso) != (g->val[id + nb[a]] > iso);
        }
      }
  /* crossings made only by the forced outside layer mean F > iso all over the domain: no surface */
  g->nCross = genuine ? c : 0;
  return 0;
}

/* ---- cell topology ------------------------------------------------------------------------------------ */
/* Corner c of a cell: offsets (c & 1, c >> 1 & 1, c >> 2 & 1). Local edge 4a + ob + 2 oc runs along axis a
 * with offsets ob, oc on axes (a+1)%3, (a+2)%3. */
static int edgeOfCorners(int c1, int c2) {
  int d = c1 ^ c2, a = d == 1 ? 0 : d == 2 ? 1 : 2;
  int b = (a + 1) % 3, c = (a + 2) % 3;
  return 4 * a + ((c1 >> b) & 1) + 2 * ((c1 >> c) & 1);
}
static void edgeCorners(int e, int *c0, int *c1) {
  int a = e / 4, ob = e & 1, oc = (e >> 1) & 1, b = (a + 1) % 3, c = (a + 2) % 3;
  *c0 = (ob << b) | (oc << c);
  *c1 = *c0 | (1 << a);
}

typedef struct {
  int nCyc;
  int cyc[12];        /* cycle index of each local edge, -1 if not crossing */
  int nBad;
  uint64_t bad[6];    /* ambiguous squares whose two edge pairs ended in the same cycle of this cell */
} bm_CellTopo;

/* Decisions of ambiguous squares to invert (sorted square ids 3 * min corner node + normal axis). */
typedef struct {
  uint64_t *id;
  size_t n, cap;
} bm_Flips;

static int cmpU64(const void *a, const void *b);
static int isFlipped(const bm_Flips *fl, uint64_t id) {
  return fl->n && bsearch(&id, fl->id, fl->n, sizeof id, cmpU64) != NULL;
}

/* Decides pairings for the 6 squares of the cell with min corner node (i,j,k) and labels its cycles. */
static int cellCycles(const rm_Field *f, double iso, const bm_Grid *g, const bm_Flips *fl, long i, long j, long k,
                      bm_CellTopo *ct) {
  int st[8], amb[6][3], nAmb = 0; /* ambiguous squares: square slot (a, s) and one edge of each pair */
  for (int c = 0; c < 8; c++) st[c] = g->in[nodeIdx(g, i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1))];
  int link[12][2], nl[12];
  for (int e = 0; e < 12; e++) nl[e] = 0;
  for (int a = 0; a < 3; a++)
    for (int s = 0; s < 2; s++) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      const int q[4] = {s << a, (s << a) | (1 << b), (s << a) | (1 << b) | (1 << c), (s << a) | (1 << c)};
      int E[4], cross[4], nc = 0;
      for (int t = 0; t < 4; t++) {
        E[t] = edgeOfCorners(q[t], q[(t + 1) & 3]);
        cross[t] = st[q[t]] != st[q[(t + 1) & 3]];
        nc += cross[t];
      }
      int pairs[2][2], np = 0;
      if (nc == 2) {
        int x = -1, y = -1;
        for (int t = 0; t < 4; t++)
          if (cross[t]) { if (x < 0) x = E[t]; else y = E[t]; }
        pairs[0][0] = x;
        pairs[0][1] = y;
        np = 1;
      } else if (nc == 4) {
        double ctr[3], pc[3] = {0, 0, 0}; /* square centre: mean of its 4 corners */
        for (int t = 0; t < 4; t++) {
          pc[0] += (double)(i + (q[t] & 1));
          pc[1] += (double)(j + (q[t] >> 1 & 1));
          pc[2] += (double)(k + (q[t] >> 2 & 1));
        }
        for (int d = 0; d < 3; d++) ctr[d] = g->org[d] + 0.25 * pc[d] * g->h;
        double v = iso, gr[3];
        int joinIn = !f->eval(f, ctr, &v, gr) && isfinite(v) && v > iso;
        const long sq[3] = {i + (a == 0 ? s : 0), j + (a == 1 ? s : 0), k + (a == 2 ? s : 0)};
        const uint64_t sqId = 3 * (uint64_t)nodeIdx(g, sq[0], sq[1], sq[2]) + (uint64_t)a;
        if (isFlipped(fl, sqId)) joinIn = !joinIn;
        /* Pair the two edges at each corner of the kind that gets separated. */
        const int sepState = joinIn ? 0 : 1;
        for (int t = 0; t < 4; t++)
          if (st[q[t]] == sepState) {
            pairs[np][0] = E[(t + 3) & 3];
            pairs[np][1] = E[t];
            np++;
          }
        amb[nAmb][0] = 2 * a + s;
        amb[nAmb][1] = pairs[0][0];
        amb[nAmb][2] = pairs[1][0];
        nAmb++;
      }
      for (int pi = 0; pi < np; pi++) {
        const int x = pairs[pi][0], y = pairs[pi][1];
        if (nl[x] >= 2 || nl[y] >= 2) return -1; /* cannot happen: each edge lies on two squares */
        link[x][nl[x]++] = y;
        link[y][nl[y]++] = x;
      }
    }
  ct->nCyc = 0;
  for (int e = 0; e < 12; e++) ct->cyc[e] = -1;
  for (int e = 0; e < 12; e++) {
    if (nl[e] == 0 || ct->cyc[e] >= 0) continue;
    if (nl[e] != 2) return -1;
    int prev = -1, cur = e;
    while (ct->cyc[cur] < 0) {
      if (nl[cur] != 2) return -1;
      ct->cyc[cur] = ct->nCyc;
      int nxt = link[cur][0] != prev ? link[cur][0] : link[cur][1];
      if (link[cur][0] == link[cur][1]) nxt = link[cur][0];
      prev = cur;
      cur = nxt;
    }
    ct->nCyc++;
  }
  ct->nBad = 0;
  for (int t = 0; t < nAmb; t++)
    if (ct->cyc[amb[t][1]] == ct->cyc[amb[t][2]]) {
      const int a = amb[t][0] / 2, s = amb[t][0] % 2;
      const long sq[3] = {i + (a == 0 ? s : 0), j + (a == 1 ? s : 0), k + (a == 2 ? s : 0)};
      ct->bad[ct->nBad++] = 3 * (uint64_t)nodeIdx(g, sq[0], sq[1], sq[2]) + (uint64_t)a;
    }
  return 0;
}

static int cmpU64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

/* Sorted (min, max, face) edge records: checks every undirected edge has exactly two faces using it in
 * opposite directions. */
typedef struct { uint32_t u, v, dir; } bm_Edge;
static int cmpEdge(const void *a, const void *b) {
  const bm_Edge *x = a, *y = b;
  if (x->u != y->u) return x->u < y->u ? -1 : 1;
  if (x->v != y->v) return x->v < y->v ? -1 : 1;
  return x->dir < y->dir ? -1 : x->dir > y->dir;
}

static int edgesManifold(uint32_t nf, const uint32_t *fs, const uint32_t *fi) {
  const uint32_t ne = fs[nf];
  bm_Edge *e = malloc((size_t)(ne ? ne : 1) * sizeof *e);
  if (!e) return -1;
  for (uint32_t f = 0; f < nf; f++) {
    const uint32_t d = fs[f + 1] - fs[f];
    for (uint32_t c = 0; c < d; c++) {
      uint32_t a = fi[fs[f] + c], b = fi[fs[f] + (c + 1) % d];
      bm_Edge *x = &e[fs[f] + c];
      x->u = a < b ? a : b;
      x->v = a < b ? b : a;
      x->dir = a < b;
    }
  }
  qsort(e, ne, sizeof *e, cmpEdge);
  int ok = ne % 2 == 0;
  for (uint32_t k = 0; ok && k < ne; k += 2)
    ok = e[k].u == e[k + 1].u && e[k].v == e[k + 1].v && e[k].dir != e[k + 1].dir &&
         (k + 2 >= ne || e[k + 2].u != e[k].u || e[k + 2].v != e[k].v) && e[k].u != e[k].v;
  free(e);
  return ok ? 0 : 1;
}

/* Crossing parameter in [0,1] along the grid edge n0 -> n1 (axis a, grid-space start p): bisection on F,
 * so that the point lies on the surface even where F is far from linear across a coarse cell. */
static double edgeCrossing(const rm_Field *f, double iso, const bm_Grid *g, size_t n0, size_t n1,
                           const double p[3], int a) {
  double v0 = g->val[n0], v1 = g->val[n1];
  if ((v0 > iso) == (v1 > iso)) return 0.5; /* a node forced outside the bbox: no bracket */
  double lo = 0, hi = 1, flo = v0 - iso;
  for (int it = 0; it < 40; it++) {
    const double mid = 0.5 * (lo + hi);
    double q[3] = {g->org[0] + p[0] * g->h, g->org[1] + p[1] * g->h, g->org[2] + p[2] * g->h}, v, gr[3];
    q[a] += mid * g->h;
    if (f->eval(f, q, &v, gr) || !isfinite(v)) break;
    if (((v - iso) > 0) == (flo > 0)) { lo = mid; flo = v - iso; }
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

/* Builds the surface-nets quads of g. Returns 0, 1 if the result is not manifold, <0 on error. When it is
 * not manifold because two surface edges join the same two vertices (an ambiguous square whose two edge
 * pairs fall into one cycle on both sides), those squares are toggled in *fl so that a retry decides them the
 * other way; *toggled counts them. */
static int buildNets(const rm_Field *f, double iso, const bm_Grid *g, bm_Flips *fl, size_t *toggled, mesh_Mesh *m,
                     double **anchorOut, mesh_Err *err) {
  memset(m, 0, sizeof *m);
  *anchorOut = NULL;
  *toggled = 0;
  uint64_t *bad = NULL;
  size_t nBad = 0;
  const uint64_t nq = g->nCross;
  if (nq == 0) return bmErr(err, MESH_ERR_INVALID, "no surface: F = iso does not cross the sampling grid");
  if (nq > BASE_MAX_FACES) return bmErr(err, MESH_ERR_LIMIT, "base mesh too large");
  const size_t sy = g->n[0], sz = (size_t)g->n[0] * g->n[1];
  /* crossing edges (node id * 3 + axis), in index order */
  uint64_t *edges = malloc((size_t)nq * sizeof *edges), *cells = malloc((size_t)nq * 4 * sizeof *cells);
  int rc = 0;
  if (!edges || !cells) { rc = bmErr(err, MESH_ERR_MEMORY, "out of memory building the base mesh"); goto done0; }
  size_t ne = 0;
  for (uint32_t k = 0; k < g->n[2]; k++)
    for (uint32_t j = 0; j < g->n[1]; j++)
      for (uint32_t i = 0; i < g->n[0]; i++) {
        const size_t id = nodeIdx(g, i, j, k);
        if (i + 1 < g->n[0] && g->in[id] != g->in[id + 1]) edges[ne++] = 3 * (uint64_t)id + 0;
        if (j + 1 < g->n[1] && g->in[id] != g->in[id + sy]) edges[ne++] = 3 * (uint64_t)id + 1;
        if (k + 1 < g->n[2] && g->in[id] != g->in[id + sz]) edges[ne++] = 3 * (uint64_t)id + 2;
      }
  /* the 4 cells around each crossing edge, in counter-clockwise order about its axis */
  static const int k_ring[4][2] = {{0, 0}, {-1, 0}, {-1, -1}, {0, -1}};
  for (size_t e = 0; e < ne; e++) {
    const size_t id = (size_t)(edges[e] / 3);
    const int a = (int)(edges[e] % 3), b = (a + 1) % 3, c = (a + 2) % 3;
    long ijk[3] = {(long)(id % sy), (long)((id / sy) % g->n[1]), (long)(id / sz)};
    for (int r = 0; r < 4; r++) {
      long q[3] = {ijk[0], ijk[1], ijk[2]};
      q[b] += k_ring[r][0];
      q[c] += k_ring[r][1];
      cells[4 * e + r] = nodeIdx(g, q[0], q[1], q[2]); /* inside nodes never touch the grid border */
    }
  }
  uint64_t *act = malloc(4 * ne * sizeof *act);
  if (!act) { rc = bmErr(err, MESH_ERR_MEMORY, "out of memory building the base mesh"); goto done0; }
  memcpy(act, cells, 4 * ne * sizeof *act);
  qsort(act, 4 * ne, sizeof *act, cmpU64);
  size_t na = 0;
  for (size_t t = 0; t < 4 * ne; t++)
    if (na == 0 || act[na - 1] != act[t]) act[na++] = act[t];
  int32_t *cellVert = malloc(na * 12 * sizeof *cellVert);
  double *pos = malloc(na * 4 * 3 * sizeof *pos); /* at most 4 cycles per cell */
  double *anchor = malloc(na * 4 * 3 * sizeof *anchor);
  bad = malloc(na * 6 * sizeof *bad);
  uint32_t nv = 0;
  if (!cellVert || !pos || !anchor || !bad) { rc = bmErr(err, MESH_ERR_MEMORY, "out of memory building the base mesh"); goto done1; }
  for (size_t t = 0; t < na; t++) {
    const size_t id = (size_t)act[t];
    const long i = (long)(id % sy), j = (long)((id / sy) % g->n[1]), k = (long)(id / sz);
    bm_CellTopo ct;
    if (cellCycles(f, iso, g, fl, i, j, k, &ct) || ct.nCyc > 4 || ct.nCyc == 0) { rc = 1; goto done1; }
    for (int b = 0; b < ct.nBad; b++) bad[nBad++] = ct.bad[b];
    double acc[4][4], cross[36];
    memset(acc, 0, sizeof acc);
    for (int e = 0; e < 12; e++) {
      cellVert[12 * t + e] = ct.cyc[e] < 0 ? -1 : (int32_t)(nv + (uint32_t)ct.cyc[e]);
      if (ct.cyc[e] < 0) continue;
      int c0, c1;
      edgeCorners(e, &c0, &c1);
      const size_t n0 = nodeIdx(g, i + (c0 & 1), j + (c0 >> 1 & 1), k + (c0 >> 2 & 1));
      const size_t n1 = nodeIdx(g, i + (c1 & 1), j + (c1 >> 1 & 1), k + (c1 >> 2 & 1));
      double p[3] = {(double)i + (c0 & 1), (double)j + (c0 >> 1 & 1), (double)k + (c0 >> 2 & 1)};
      p[e / 4] += edgeCrossing(f, iso, g, n0, n1, p, e / 4);
      double *A = acc[ct.cyc[e]];
      for (int d = 0; d < 3; d++) A[d] += p[d];
      A[3] += 1;
      /* remember, per cycle, the crossing nearest to the cycle's grid-space centre later: keep all */
      for (int d = 0; d < 3; d++) cross[3 * e + d] = g->org[d] + p[d] * g->h;
    }
    for (int cy = 0; cy < ct.nCyc; cy++) {
      double *P = pos + 3 * (nv + (uint32_t)cy), *Q = anchor + 3 * (nv + (uint32_t)cy), best = HUGE_VAL;
      for (int d = 0; d < 3; d++) P[d] = g->org[d] + acc[cy][d] / acc[cy][3] * g->h;
      for (int e = 0; e < 12; e++) { /* the crossing nearest to the mean: a point on the surface */
        if (ct.cyc[e] != cy) continue;
        double d2 = 0;
        for (int d = 0; d < 3; d++) d2 += (cross[3 * e + d] - P[d]) * (cross[3 * e + d] - P[d]);
        if (d2 < best) {
          best = d2;
          for (int d = 0; d < 3; d++) Q[d] = cross[3 * e + d];
        }
      }
    }
    nv += (uint32_t)ct.nCyc;
  }
  m->nv = nv;
  m->nf = (uint32_t)ne;
  m->fpos = pos;
  pos = NULL;
  m->faceStart = malloc((ne + 1) * sizeof *m->faceStart);
  m->faceIdx = malloc(4 * ne * sizeof *m->faceIdx);
  if (!m->faceStart || !m->faceIdx) { rc = bmErr(err, MESH_ERR_MEMORY, "out of memory building the base mesh"); goto done1; }
  for (size_t e = 0; e < ne; e++) {
    const size_t id = (size_t)(edges[e] / 3);
    const int a = (int)(edges[e] % 3);
    uint32_t vq[4];
    for (int r = 0; r < 4; r++) {
      const uint64_t cell = cells[4 * e + r];
      const uint64_t *hit = bsearch(&cell, act, na, sizeof *act, cmpU64);
      const size_t t = (size_t)(hit - act);
      const int local = 4 * a + (-k_ring[r][0]) + 2 * (-k_ring[r][1]); /* the edge's offsets in that cell */
      const int32_t v = cellVert[12 * t + local];
      if (v < 0) { rc = 1; goto done1; }
      vq[r] = (uint32_t)v;
    }
    const int outward = g->in[id]; /* inside -> outside along +axis: ring order is outward */
    m->faceStart[e] = (uint32_t)(4 * e);
    for (int r = 0; r < 4; r++) m->faceIdx[4 * e + r] = outward ? vq[r] : vq[3 - r];
  }
  m->faceStart[ne] = (uint32_t)(4 * ne);
  {
    int mr = edgesManifold(m->nf, m->faceStart, m->faceIdx);
    if (mr < 0) rc = bmErr(err, MESH_ERR_MEMORY, "out of memory checking the base mesh");
    else if (mr) rc = 1;
  }
  if (rc == 1) { /* squares bad in both cells: toggle them */
    qsort(bad, nBad, sizeof *bad, cmpU64);
    for (size_t t = 0; t + 1 < nBad; t++) {
      if (bad[t] != bad[t + 1] || (t > 0 && bad[t - 1] == bad[t])) continue;
      if (fl->n == fl->cap) {
        size_t nc = fl->cap ? 2 * fl->cap : 64;
        uint64_t *ni = realloc(fl->id, nc * sizeof *ni);
        if (!ni) { rc = bmErr(err, MESH_ERR_MEMORY, "out of memory building the base mesh"); break; }
        fl->id = ni;
        fl->cap = nc;
      }
      uint64_t *hit = fl->n ? bsearch(&bad[t], fl->id, fl->n, sizeof *hit, cmpU64) : NULL;
      if (hit) { /* toggled before: drop it again */
        memmove(hit, hit + 1, (size_t)(fl->id + fl->n - hit - 1) * sizeof *hit);
        fl->n--;
      } else {
        fl->id[fl->n++] = bad[t];
        qsort(fl->id, fl->n, sizeof *fl->id, cmpU64);
      }
      (*toggled)++;
    }
  }
done1:
  free(bad);
  if (rc == 0) *anchorOut = anchor;
  else free(anchor);
  free(act);
  free(cellVert);
  free(pos);
done0:
  free(edges);
  free(cells);
  if (rc) mesh_free(m);
  return rc;
}

/* ---- smoothing, projection, triangulation ------------------------------------------------------------------ */
/* Projects every vertex; a vertex whose projection fails or jumps further than 2h (to another sheet, or
 * stuck where F is flat, as around label volumes) falls back to `fallback` (a point on the surface). Then
 * `rounds` tangential Laplacian steps, each re-projected with the same fallback to the previous position. */
static int relaxAndProject(const rm_Field *f, double iso, double h, mesh_Mesh *m, const double *anchor, int rounds) {
  rm_ProjectOpts po;
  rm_defaultProjectOpts(&po, f);
  po.maxStep = h;
  po.maxIter = 40;
  double *acc = malloc((size_t)m->nv * 4 * sizeof *acc), *prev = malloc((size_t)m->nv * 3 * sizeof *prev);
  if (!acc || !prev) {
    free(acc);
    free(prev);
    return -1;
  }
  memcpy(prev, anchor, (size_t)m->nv * 3 * sizeof *prev);
  for (int r = 0; r <= rounds; r++) {
    if (r > 0) { /* move towards the neighbour mean within the tangent plane */
      memset(acc, 0, (size_t)m->nv * 4 * sizeof *acc);
      for (uint32_t fc = 0; fc < m->nf; fc++) {
        const uint32_t s = m->faceStart[fc], d = m->faceStart[fc + 1] - s;
        for (uint32_t c = 0; c < d; c++) { /* closed manifold: a's outgoing edges reach each neighbour once */
          const uint32_t a = m->faceIdx[s + c], b = m->faceIdx[s + (c + 1) % d];
          for (int k = 0; k < 3; k++) acc[4 * a + k] += prev[3 * b + k];
          acc[4 * a + 3] += 1;
        }
      }
      for (uint32_t v = 0; v < m->nv; v++) {
        double *p = m->fpos + 3 * v, val, g[3], d[3];
        for (int k = 0; k < 3; k++) p[k] = prev[3 * v + k];
        if (acc[4 * v + 3] == 0 || f->eval(f, p, &val, g)) continue;
        double gn2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2], dn = 0;
        for (int k = 0; k < 3; k++) d[k] = acc[4 * v + k] / acc[4 * v + 3] - p[k];
        if (gn2 > 0) {
          for (int k = 0; k < 3; k++) dn += d[k] * g[k];
          for (int k = 0; k < 3; k++) d[k] -= dn / gn2 * g[k];
        }
        for (int k = 0; k < 3; k++) p[k] += 0.5 * d[k];
      }
    }
    for (uint32_t v = 0; v < m->nv; v++) {
      double *p = m->fpos + 3 * v, q[3] = {p[0], p[1], p[2]}, res;
      const int ok = rm_project(f, iso, &po, q, &res);
      double d2 = 0;
      for (int k = 0; k < 3; k++) d2 += (q[k] - p[k]) * (q[k] - p[k]);
      const double *src = ok && d2 <= 4 * h * h ? q : prev + 3 * v;
      for (int k = 0; k < 3; k++) p[k] = src[k];
    }
    memcpy(prev, m->fpos, (size_t)m->nv * 3 * sizeof *prev);
  }
  free(acc);
  free(prev);
  return 0;
}

/* Faces that will fold under subdivision: a corner whose turn (next - p) x (prev - p) does not point against
 * grad F at p (outward faces are counter-clockwise seen from outside). bad[] gets 1 per such face. */
static uint32_t markTangles(const mesh_Mesh *m, const double *grad, uint8_t *bad) {
  uint32_t n = 0;
  for (uint32_t fc = 0; fc < m->nf; fc++) {
    const uint32_t s = m->faceStart[fc], d = m->faceStart[fc + 1] - s;
    bad[fc] = 0;
    for (uint32_t c = 0; c < d && !bad[fc]; c++) {
      const double *p = m->fpos + 3 * m->faceIdx[s + c], *pn = m->fpos + 3 * m->faceIdx[s + (c + 1) % d],
                   *pp = m->fpos + 3 * m->faceIdx[s + (c + d - 1) % d], *g = grad + 3 * m->faceIdx[s + c];
      const double u[3] = {pn[0] - p[0], pn[1] - p[1], pn[2] - p[2]}, w[3] = {pp[0] - p[0], pp[1] - p[1], pp[2] - p[2]};
      const double x[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
      if (x[0] * g[0] + x[1] * g[1] + x[2] * g[2] >= 0) bad[fc] = 1;
    }
    n += bad[fc];
  }
  return n;
}

/* Faces whose (Newell) normal has a positive dot product with grad F at the centroid, as rm_Report counts
 * them: each such base face becomes 4^L flipped faces after L levels. */
static uint32_t countFlips(const rm_Field *f, const mesh_Mesh *m) {
  uint32_t n = 0;
  for (uint32_t fc = 0; fc < m->nf; fc++) {
    const uint32_t s = m->faceStart[fc], d = m->faceStart[fc + 1] - s;
    double nr[3] = {0, 0, 0}, c[3] = {0, 0, 0}, v, g[3];
    for (uint32_t j = 0; j < d; j++) {
      const double *p = m->fpos + 3 * m->faceIdx[s + j], *pn = m->fpos + 3 * m->faceIdx[s + (j + 1) % d];
      nr[0] += (p[1] - pn[1]) * (p[2] + pn[2]);
      nr[1] += (p[2] - pn[2]) * (p[0] + pn[0]);
      nr[2] += (p[0] - pn[0]) * (p[1] + pn[1]);
      for (int k = 0; k < 3; k++) c[k] += p[k] / d;
    }
    n += f->eval(f, c, &v, g) == 0 && nr[0] * g[0] + nr[1] * g[1] + nr[2] * g[2] > 0;
  }
  return n;
}

/* Tangled faces of m (markTangles); UINT32_MAX when out of memory. */
static uint32_t countTangles(const rm_Field *f, const mesh_Mesh *m) {
  double *grad = malloc((size_t)m->nv * 3 * sizeof *grad + 1);
  uint8_t *bad = malloc((size_t)m->nf + 1);
  uint32_t n = UINT32_MAX;
  if (grad && bad) {
    for (uint32_t v = 0; v < m->nv; v++) {
      double val, *g = grad + 3 * v;
      if (f->eval(f, m->fpos + 3 * v, &val, g)) g[0] = g[1] = g[2] = 0;
    }
    n = markTangles(m, grad, bad);
  }
  free(grad);
  free(bad);
  return n;
}

/* Connected components of a mesh's vertices (faces join their corners). -1 when out of memory. */
static long countComponents(const mesh_Mesh *m) {
  uint32_t *par = malloc((size_t)m->nv * sizeof *par + 1);
  if (!par) return -1;
  for (uint32_t v = 0; v < m->nv; v++) par[v] = v;
  for (uint32_t fc = 0; fc < m->nf; fc++)
    for (uint32_t c = m->faceStart[fc] + 1; c < m->faceStart[fc + 1]; c++) {
      uint32_t x = m->faceIdx[c - 1], y = m->faceIdx[c];
      while (par[x] != x) x = par[x] = par[par[x]];
      while (par[y] != y) y = par[y] = par[par[y]];
      if (x != y) par[x < y ? y : x] = x < y ? x : y;
    }
  long n = 0;
  for (uint32_t v = 0; v < m->nv; v++) n += par[v] == v;
  free(par);
  return n;
}

static int cmpPair(const void *a, const void *b) {
  const uint64_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return x[1] < y[1] ? -1 : x[1] > y[1];
}

static uint64_t edgeKey(uint32_t a, uint32_t b) { return a < b ? (uint64_t)a << 32 | b : (uint64_t)b << 32 | a; }

/* Splits each quad along its shorter diagonal; a face whose diagonal would duplicate an existing edge (or
 * another face's diagonal) takes its other diagonal. */
static int triangulateQuads(mesh_Mesh *m, mesh_Err *err) {
  const uint32_t nf = m->nf;
  uint8_t *alt = malloc(nf ? nf : 1);
  uint32_t *fs = malloc(((size_t)2 * nf + 1) * sizeof *fs), *fi = malloc((size_t)6 * nf * sizeof *fi);
  uint64_t *tagged = malloc((size_t)nf * 5 * 2 * sizeof *tagged); /* pairs (edge key << 1 | isDiagonal, face) */
  int rc = alt && fs && fi && tagged ? 0 : bmErr(err, MESH_ERR_MEMORY, "out of memory triangulating the base mesh");
  for (uint32_t f = 0; !rc && f < nf; f++) {
    const uint32_t *q = m->faceIdx + 4 * f;
    double d02 = 0, d13 = 0;
    for (int k = 0; k < 3; k++) {
      double x = m->fpos[3 * q[0] + k] - m->fpos[3 * q[2] + k], y = m->fpos[3 * q[1] + k] - m->fpos[3 * q[3] + k];
      d02 += x * x;
      d13 += y * y;
    }
    alt[f] = d13 < d02; /* 1: split along 1-3 */
  }
  for (int pass = 0; !rc && pass < 4; pass++) {
    size_t n = 0;
    for (uint32_t f = 0; f < nf; f++) {
      const uint32_t *q = m->faceIdx + 4 * f;
      for (int c = 0; c < 4; c++) {
        tagged[2 * n] = edgeKey(q[c], q[(c + 1) % 4]) << 1;
        tagged[2 * n + 1] = f;
        n++;
      }
      tagged[2 * n] = (alt[f] ? edgeKey(q[1], q[3]) : edgeKey(q[0], q[2])) << 1 | 1;
      tagged[2 * n + 1] = f;
      n++;
    }
    qsort(tagged, n, 2 * sizeof *tagged, cmpPair); /* equal keys: quad edges first, then diagonals by face */
    int conflicts = 0;
    for (size_t i = 0; i + 1 < n; i++) {
      if ((tagged[2 * i] >> 1) != (tagged[2 * i + 2] >> 1)) continue;
      if (tagged[2 * i + 2] & 1) { /* a diagonal equal to an edge or an earlier diagonal: flip it */
        alt[tagged[2 * i + 3]] ^= 1;
        conflicts++;
      }
    }
    if (!conflicts) break;
    if (pass == 3) rc = bmErr(err, MESH_ERR_INVALID, "base mesh cannot be triangulated without a duplicate edge");
  }
  for (uint32_t f = 0; !rc && f < nf; f++) {
    const uint32_t *q = m->faceIdx + 4 * f;
    uint32_t *t = fi + 6 * f;
    if (alt[f]) { t[0] = q[1]; t[1] = q[2]; t[2] = q[3]; t[3] = q[1]; t[4] = q[3]; t[5] = q[0]; }
    else { t[0] = q[0]; t[1] = q[1]; t[2] = q[2]; t[3] = q[0]; t[4] = q[2]; t[5] = q[3]; }
  }
  free(alt);
  free(tagged);
  if (rc) {
    free(fs);
    free(fi);
    return rc;
  }
  for (uint32_t k = 0; k <= 2 * nf; k++) fs[k] = 3 * k;
  free(m->faceStart);
  free(m->faceIdx);
  m->faceStart = fs;
  m->faceIdx = fi;
  m->nf = 2 * nf;
  return 0;
}

int rm_autoBase(const rm_Field *f, double iso, int topo, int targetFaces, mesh_Mesh *base, mesh_Err *err) {
  if (!f || !f->eval || !base) return bmErr(err, MESH_ERR_PARAM, "rm_autoBase: NULL argument");
  memset(base, 0, sizeof *base);
  if (topo != LIFT_TOPO_QUAD && topo != LIFT_TOPO_TRI && topo != LIFT_TOPO_DUAL)
    return bmErr(err, MESH_ERR_PARAM, "rm_autoBase: unknown topology");
  if (!isfinite(iso)) return bmErr(err, MESH_ERR_PARAM, "rm_autoBase: iso value must be finite");
  double ext[3], maxExt = 0;
  for (int a = 0; a < 3; a++) {
    ext[a] = f->bbox[3 + a] - f->bbox[a];
    if (!(ext[a] >= 0) || !isfinite(ext[a])) return bmErr(err, MESH_ERR_PARAM, "rm_autoBase: bad field bbox");
    if (ext[a] > maxExt) maxExt = ext[a];
  }
  if (!(maxExt > 0)) return bmErr(err, MESH_ERR_PARAM, "rm_autoBase: empty field bbox");
  double target = targetFaces > 0 ? targetFaces : BASE_DEFAULT_FACES;
  if (topo == LIFT_TOPO_TRI) target *= 0.5; /* each quad becomes two triangles */
  if (target < 6) target = 6;
  if (target > BASE_MAX_FACES / 4) target = BASE_MAX_FACES / 4;

  /* Search h: quad count ~ area / h^2. Keep the attempt closest to the target in log ratio. */
  double h = maxExt / 12, bestH = 0, bestScore = HUGE_VAL;
  int rc = 0;
  for (int it = 0; it < 14; it++) {
    uint32_t n[3];
    double org[3];
    while (gridNodes(f, h, n, org) > BASE_MAX_NODES) h *= 1.25;
    bm_Grid g;
    rc = gridSample(f, iso, h, &g, err);
    if (rc) return rc;
    const double cnt = (double)g.nCross;
    gridFree(&g);
    if (cnt == 0) {
      uint32_t n2[3];
      if (gridNodes(f, h * 0.5, n2, org) > BASE_MAX_NODES) break;
      h *= 0.5;
      continue;
    }
    const double score = fabs(log(cnt / target));
    if (score < bestScore) { bestScore = score; bestH = h; }
    if (score < 0.08) break;
    double r = sqrt(cnt / target);
    if (r > 3) r = 3;
    if (r < 1.0 / 3) r = 1.0 / 3;
    h *= r;
  }
  if (bestH == 0) return bmErr(err, MESH_ERR_INVALID, "no surface: F = iso does not cross the field's domain");

  /* Build at nearby spacings; a non-manifold net (a tunnel one cell thin) first gets its ambiguous squares
   * decided the other way. Of the manifold nets with the topology of the first one (components, Euler
   * characteristic), keep the one with the fewest flipped faces, then the fewest tangled corners (folds that
   * subdivision carries to every level: a flipped base face is 4^L flipped faces), preferring the spacing
   * nearest the target; a net without either ends the search. */
  static const double k_jitter[] = {1.0, 1.037, 0.963, 1.081, 0.927, 1.131, 0.889, 1.19};
  const size_t nChoose = 5; /* spacings within +-8% (faces within ~+-15%) compete; the rest are fallbacks */
  mesh_Mesh best;
  memset(&best, 0, sizeof best);
  uint64_t bestTangles = UINT64_MAX;
  long refComp = -1, refChi = 0;
  int have = 0;
  for (size_t t = 0; t < sizeof k_jitter / sizeof k_jitter[0] && bestTangles > 0 && (t < nChoose || !have); t++) {
    const double hh = bestH * k_jitter[t];
    bm_Grid g;
    rc = gridSample(f, iso, hh, &g, err);
    if (rc == MESH_ERR_LIMIT) { rc = 0; continue; }
    if (rc) break;
    if (g.nCross == 0) { gridFree(&g); continue; }
    bm_Flips fl = {NULL, 0, 0};
    double *anchor = NULL;
    mesh_Mesh cand;
    memset(&cand, 0, sizeof cand);
    for (int pass = 0; pass < 6; pass++) {
      size_t toggled = 0;
      rc = buildNets(f, iso, &g, &fl, &toggled, &cand, &anchor, err);
      if (rc != 1 || toggled == 0) break;
    }
    free(fl.id);
    gridFree(&g);
    if (rc < 0) break;
    if (rc) continue;
    rc = relaxAndProject(f, iso, hh, &cand, anchor, 3);
    free(anchor);
    const long comp = rc ? -1 : countComponents(&cand), chi = (long)cand.nv - (long)cand.nf; /* quads: E = 2F */
    const uint32_t corners = comp < 0 ? UINT32_MAX : countTangles(f, &cand);
    if (corners == UINT32_MAX) {
      mesh_free(&cand);
      rc = bmErr(err, MESH_ERR_MEMORY, "out of memory projecting the base mesh");
      break;
    }
    const uint64_t tangles = (uint64_t)countFlips(f, &cand) << 32 | corners;
    if (!have) { refComp = comp; refChi = chi; }
    if ((!have || (comp == refComp && chi == refChi)) && tangles < bestTangles) {
      mesh_free(&best);
      best = cand;
      bestTangles = tangles;
      have = 1;
    } else {
      mesh_free(&cand);
    }
  }
  if (rc < 0) {
    mesh_free(&best);
    return rc;
  }
  if (have) {
    *base = best;
    if (topo == LIFT_TOPO_TRI && (rc = triangulateQuads(base, err))) {
      mesh_free(base);
      return rc;
    }
    return 0;
  }
  return bmErr(err, MESH_ERR_INVALID, "base mesh cannot be made manifold (surface features thinner than the grid)");
}
