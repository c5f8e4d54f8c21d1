/* lift_interp.c -- predict-only interpolating schemes (MATH.md section 7): the coarse level is a subset of
 * the fine vertices, each new vertex is replaced by its residual x - floor(P + 1/2), where P is an
 * interpolatory prediction from values the decoder already has. No update and no scaling, so every level
 * is at true scale and the high-pass barely amplifies quantization noise.
 *
 *  quad (LIFT_INTERP_QUAD): edge points by the 4-point rule (-1, 9, 9, -1)/16 along grid lines, the
 *    one-sided quadratic (-1, 6, 3)/8 where the line continues on one side only, the midpoint where it
 *    continues on neither (extraordinary or boundary vertices); then face points, from the decoded edge
 *    points, by the 4-point rule across the face in both directions (averaged) where the neighbouring
 *    faces are quads, else 2 avg(edge points) - avg(corners).
 *  tri (LIFT_INTERP_TRI): the butterfly (1/2, 1/8, -1/16) with Zorin et al.'s modified rule next to an
 *    extraordinary vertex (averaged when both endpoints are extraordinary), the 4-point rule along
 *    boundaries, and (3, 3, 1, 1)/8 for interior edges between two boundary vertices.
 * Weights are fixed point with IP_SHIFT fraction bits, rounded once at plan time and corrected so that
 * every stencil sums to exactly 1 (constants are predicted exactly). */
#include <stdlib.h>
#include <string.h>
#include "lift_impl.h"

#define IP_SHIFT 16
#define IP_ONE (1 << IP_SHIFT)
#define IP_MAX_TERMS 40

typedef struct {
  uint32_t first, end;  /* target slots [first, end)                */
  uint32_t *start;      /* end - first + 1                           */
  uint32_t *src;
  int32_t *w;
} ip_Group;

typedef struct {
  ip_Group g[2];        /* synthesis order: g[0] first (edge points), then g[1] (face points) */
  int groups;
} ip_State;

typedef struct {
  uint32_t src[IP_MAX_TERMS];
  double w[IP_MAX_TERMS];
  int n, overflow; /* overflow: a rule needed more than IP_MAX_TERMS sources (plan fails) */
} ip_Stencil;

static void st_add(ip_Stencil *s, uint32_t src, double w) {
  for (int i = 0; i < s->n; i++)
    if (s->src[i] == src) {
      s->w[i] += w;
      return;
    }
  if (s->n < IP_MAX_TERMS) {
    s->src[s->n] = src;
    s->w[s->n++] = w;
  } else {
    s->overflow = 1;
  }
}

/* Index of x in row r of csr, or -1. */
static int ring_index(const lift_Csr *c, uint32_t r, uint32_t x) {
  for (uint32_t k = c->start[r]; k < c->start[r + 1]; k++)
    if (c->idx[k] == x) return (int)(k - c->start[r]);
  return -1;
}
static uint32_t ring_len(const lift_Csr *c, uint32_t r) { return c->start[r + 1] - c->start[r]; }
static uint32_t ring_at(const lift_Csr *c, uint32_t r, int j) {
  int n = (int)ring_len(c, r);
  return c->idx[c->start[r] + (uint32_t)(((j % n) + n) % n)];
}

/* The vertex continuing the line b -> a beyond a, or LIFT_NONE. */
static uint32_t continuation(const lift_Level *lv, uint32_t a, uint32_t b, int regularValence) {
  const lift_Csr *vv = &lv->vertVerts;
  uint32_t n = ring_len(vv, a);
  int j = ring_index(vv, a, b);
  if (j < 0) return LIFT_NONE;
  if (lv->vertBoundary[a]) { /* along the boundary: the other boundary neighbour */
    if (j == 0) return ring_at(vv, a, (int)n - 1);
    if ((uint32_t)j == n - 1) return ring_at(vv, a, 0);
    return LIFT_NONE;
  }
  if ((int)n != regularValence) return LIFT_NONE;
  return ring_at(vv, a, j + regularValence / 2);
}

/* 4-point / one-sided quadratic / midpoint for the point halfway between a and b, given the line's
 * continuations a2 (beyond a) and b2 (beyond b). */
static void line_rule(ip_Stencil *s, uint32_t a, uint32_t b, uint32_t a2, uint32_t b2, double scale) {
  if (a2 != LIFT_NONE && b2 != LIFT_NONE) {
    st_add(s, a2, -scale / 16); st_add(s, a, 9 * scale / 16); st_add(s, b, 9 * scale / 16); st_add(s, b2, -scale / 16);
  } else if (a2 != LIFT_NONE) {
    st_add(s, a2, -scale / 8); st_add(s, a, 6 * scale / 8); st_add(s, b, 3 * scale / 8);
  } else if (b2 != LIFT_NONE) {
    st_add(s, b2, -scale / 8); st_add(s, b, 6 * scale / 8); st_add(s, a, 3 * scale / 8);
  } else {
    st_add(s, a, scale / 2); st_add(s, b, scale / 2);
  }
}

/* ---- quad -------------------------------------------------------------------------------------------- */
static void quad_edge(const lift_Level *lv, uint32_t e, ip_Stencil *s) {
  uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
  line_rule(s, a, b, continuation(lv, a, b, 4), continuation(lv, b, a, 4), 1.0);
}

/* Edge point of the edge opposite to edge slot es in the quad face-point slot g, or LIFT_NONE. */
static uint32_t opposite_edge(const lift_Level *lv, uint32_t g, uint32_t es) {
  uint32_t f = g - lv->nv - lv->ne;
  const lift_Csr *fe = &lv->faceEdges;
  if (ring_len(fe, f) != 4) return LIFT_NONE;
  int j = ring_index(fe, f, es);
  return j < 0 ? LIFT_NONE : ring_at(fe, f, j + 2);
}
/* The face on the other side of edge slot es from face-point slot g. */
static uint32_t across(const lift_Level *lv, uint32_t es, uint32_t g) {
  uint32_t e = es - lv->nv, f0 = lv->edgeFaces[2 * e], f1 = lv->edgeFaces[2 * e + 1];
  return f0 == g ? f1 : f0;
}

static void quad_face(const lift_Level *lv, uint32_t f, ip_Stencil *s) {
  const lift_Csr *fe = &lv->faceEdges, *fv = &lv->faceVerts;
  uint32_t n = ring_len(fe, f), g = lv->nv + lv->ne + f;
  if (n == 4) {
    for (int dir = 0; dir < 2; dir++) {
      uint32_t e0 = ring_at(fe, f, dir), e2 = ring_at(fe, f, dir + 2);
      uint32_t g0 = across(lv, e0, g), g2 = across(lv, e2, g);
      uint32_t e0b = g0 == LIFT_NONE ? LIFT_NONE : opposite_edge(lv, g0, e0);
      uint32_t e2b = g2 == LIFT_NONE ? LIFT_NONE : opposite_edge(lv, g2, e2);
      line_rule(s, e0, e2, e0b, e2b, 0.5);
    }
    return;
  }
  for (uint32_t k = 0; k < n; k++) {
    st_add(s, ring_at(fe, f, (int)k), 2.0 / n);
    st_add(s, ring_at(fv, f, (int)k), -1.0 / n);
  }
}

/* ---- tri --------------------------------------------------------------------------------------------- */
/* Zorin et al.'s stencil of an interior vertex a of valence k for its edge towards b. */
static void zorin(const lift_Level *lv, uint32_t a, uint32_t b, double scale, ip_Stencil *s) {
  const lift_Csr *vv = &lv->vertVerts;
  uint32_t k = ring_len(vv, a);
  int j0 = ring_index(vv, a, b);
  st_add(s, a, 0.75 * scale);
  for (uint32_t j = 0; j < k; j++) {
    double w;
    if (k == 3) w = j == 0 ? 5.0 / 12 : -1.0 / 12;
    else if (k == 4) w = j == 0 ? 3.0 / 8 : j == 2 ? -1.0 / 8 : 0.0;
    else w = (0.25 + lift_cos2pi(j, k) + 0.5 * lift_cos2pi(2 * j % k, k)) / k;
    if (w != 0) st_add(s, ring_at(vv, a, j0 + (int)j), w * scale);
  }
}

static void tri_edge(const lift_Level *lv, uint32_t e, ip_Stencil *s) {
  uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
  uint32_t c = lv->edgeWings[2 * e], d = lv->edgeWings[2 * e + 1];
  int ba = lv->vertBoundary[a], bb = lv->vertBoundary[b];
  if (c == LIFT_NONE || d == LIFT_NONE) { /* boundary edge */
    line_rule(s, a, b, continuation(lv, a, b, 6), continuation(lv, b, a, 6), 1.0);
    return;
  }
  if (ba && bb) {
    st_add(s, a, 3.0 / 8); st_add(s, b, 3.0 / 8); st_add(s, c, 1.0 / 8); st_add(s, d, 1.0 / 8);
    return;
  }
  uint32_t ka = ring_len(&lv->vertVerts, a), kb = ring_len(&lv->vertVerts, b);
  int regA = !ba && ka == 6, regB = !bb && kb == 6;
  if (regA && regB) {
    const lift_Csr *vv = &lv->vertVerts;
    int ja = ring_index(vv, a, b), jb = ring_index(vv, b, a);
    st_add(s, a, 0.5); st_add(s, b, 0.5); st_add(s, c, 0.125); st_add(s, d, 0.125);
    st_add(s, ring_at(vv, a, ja + 2), -0.0625); st_add(s, ring_at(vv, a, ja - 2), -0.0625);
    st_add(s, ring_at(vv, b, jb + 2), -0.0625); st_add(s, ring_at(vv, b, jb - 2), -0.0625);
    return;
  }
  /* extraordinary: the rule of each interior extraordinary endpoint, averaged; a boundary endpoint
   * defers to the interior one */
  int useA = !ba && !regA, useB = !bb && !regB;
  if (!useA && !useB) useA = !ba, useB = !bb;
  double sc = 1.0 / (useA + useB);
  if (useA) zorin(lv, a, b, sc, s);
  if (useB) zorin(lv, b, a, sc, s);
}

/* ---- shared machinery --------------------------------------------------------------------------------- */
static int build_group(ip_Group *g, const lift_Level *lv, uint32_t first, uint32_t end,
                       void (*rule)(const lift_Level *, uint32_t, ip_Stencil *), uint32_t base) {
  uint32_t n = end - first;
  g->first = first;
  g->end = end;
  g->start = malloc(((size_t)n + 1) * sizeof *g->start);
  g->src = malloc(((size_t)n * IP_MAX_TERMS + 1) * sizeof *g->src);
  g->w = malloc(((size_t)n * IP_MAX_TERMS + 1) * sizeof *g->w);
  if (!g->start || !g->src || !g->w) return LIFT_ERR_MEMORY;
  uint32_t at = 0;
  for (uint32_t t = 0; t < n; t++) {
    ip_Stencil s;
    s.n = 0;
    s.overflow = 0;
    rule(lv, t + first - base, &s);
    if (s.overflow) return LIFT_ERR_TOPOLOGY; /* valence or face degree too high for these rules */
    g->start[t] = at;
    int64_t sum = 0;
    int big = 0;
    for (int i = 0; i < s.n; i++) {
      double x = s.w[i] * IP_ONE;
      int32_t w = (int32_t)(x < 0 ? -(int64_t)(-x + 0.5) : (int64_t)(x + 0.5));
      if (w == 0) continue;
      g->src[at] = s.src[i];
      g->w[at] = w;
      sum += w;
      if (w > g->w[g->start[t] + big] || at == g->start[t]) big = (int)(at - g->start[t]);
      at++;
    }
    if (at == g->start[t]) return LIFT_ERR_TOPOLOGY;
    g->w[g->start[t] + big] += (int32_t)(IP_ONE - sum); /* exact partition of unity */
  }
  g->start[n] = at;
  return LIFT_OK;
}

static void ip_free(void *state) {
  ip_State *st = state;
  if (!st) return;
  for (int i = 0; i < 2; i++) {
    free(st->g[i].start);
    free(st->g[i].src);
    free(st->g[i].w);
  }
  free(st);
}

static int prepare_common(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse, int quad) {
  *state = NULL;
  if (lv->topo != (quad ? LIFT_TOPO_QUAD : LIFT_TOPO_TRI)) return LIFT_ERR_TOPOLOGY;
  for (uint32_t v = 0; v < lv->nv; v++)
    if (ring_len(&lv->vertVerts, v) > LIFT_MAX_ROW) return LIFT_ERR_TOPOLOGY;
  ip_State *st = calloc(1, sizeof *st);
  if (!st) return LIFT_ERR_MEMORY;
  int rc = build_group(&st->g[0], lv, lv->nv, lv->nv + lv->ne, quad ? quad_edge : tri_edge, lv->nv);
  st->groups = 1;
  if (rc == LIFT_OK && quad) {
    rc = build_group(&st->g[1], lv, lv->nv + lv->ne, lv->nFine, quad_face, lv->nv + lv->ne);
    st->groups = 2;
  }
  if (rc != LIFT_OK) {
    ip_free(st);
    return rc;
  }
  for (uint32_t v = 0; v < lv->nv; v++) sigmaCoarse[v] = sigmaFine[v]; /* no scaling */
  *state = st;
  return LIFT_OK;
}
static int ip_prepareQuad(void **state, const lift_Level *lv, double *sf, double *sc) {
  return prepare_common(state, lv, sf, sc, 1);
}
static int ip_prepareTri(void **state, const lift_Level *lv, double *sf, double *sc) {
  return prepare_common(state, lv, sf, sc, 0);
}

/* floor(P + 1/2) of target t, per axis. Weights are bounded by 2^17 and stencils by IP_MAX_TERMS
 * terms, so the int64 sum of int32 values cannot overflow. */
static inline void predict(const ip_Group *g, uint32_t t, const int32_t *xyz, int64_t p[3]) {
  int64_t s0 = 0, s1 = 0, s2 = 0;
  for (uint32_t k = g->start[t - g->first]; k < g->start[t - g->first + 1]; k++) {
    const int32_t *x = xyz + 3 * (size_t)g->src[k];
    int64_t w = g->w[k];
    s0 += w * x[0];
    s1 += w * x[1];
    s2 += w * x[2];
  }
  p[0] = lift_roundShift(s0, IP_SHIFT);
  p[1] = lift_roundShift(s1, IP_SHIFT);
  p[2] = lift_roundShift(s2, IP_SHIFT);
}

static int ip_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  const ip_State *st = state;
  int ovf = 0;
  (void)lv;
  for (int gi = st->groups - 1; gi >= 0; gi--) { /* face points first: they predict from edge points */
    const ip_Group *g = &st->g[gi];
    for (uint32_t t = g->first; t < g->end; t++) {
      int64_t p[3];
      predict(g, t, xyz, p);
      for (int c = 0; c < 3; c++) xyz[3 * (size_t)t + c] = lift_store(xyz[3 * (size_t)t + c] - p[c], &ovf);
    }
  }
  return ovf;
}

static void ip_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  const ip_State *st = state;
  int ovf = 0;
  (void)lv;
  for (int gi = 0; gi < st->groups; gi++) {
    const ip_Group *g = &st->g[gi];
    for (uint32_t t = g->first; t < g->end; t++) {
      int64_t p[3];
      predict(g, t, xyz, p);
      for (int c = 0; c < 3; c++) xyz[3 * (size_t)t + c] = lift_store(xyz[3 * (size_t)t + c] + p[c], &ovf);
    }
  }
}

static void ip_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const ip_State *st = state;
  (void)lv;
  for (int gi = 0; gi < st->groups; gi++) {
    const ip_Group *g = &st->g[gi];
    for (uint32_t t = g->first; t < g->end; t++)
      for (int c = 0; c < 3; c++) {
        double s = 0;
        for (uint32_t k = g->start[t - g->first]; k < g->start[t - g->first + 1]; k++)
          s += (double)g->w[k] * pos[3 * (size_t)g->src[k] + c];
        pos[3 * (size_t)t + c] = s / IP_ONE;
      }
  }
}

const lift_SchemeOps lift_opsInterpQuad = {LIFT_INTERP_QUAD, LIFT_TOPO_QUAD, "interp-quad", ip_prepareQuad,
                                           ip_free, ip_fwd, ip_inv, ip_refineZero};
const lift_SchemeOps lift_opsInterpTri = {LIFT_INTERP_TRI, LIFT_TOPO_TRI, "interp-tri", ip_prepareTri,
                                          ip_free, ip_fwd, ip_inv, ip_refineZero};
