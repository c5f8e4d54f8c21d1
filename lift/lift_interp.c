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
  uint32_t src;         /* source slot                               */
  int32_t w;            /* fixed-point weight                        */
} ip_Term;

typedef struct {
  uint32_t first, end;  /* target slots [first, end)                */
  uint32_t *start;      /* end - first + 1 offsets into term          */
  ip_Term *term;        /* one array, so synthesis streams through one table */
} ip_Group;

/* Zorin weights by valence k < IP_MAX_TERMS, filled at plan set-up for the valences present: the same
 * doubles as computing them at every edge, where lift_cos2pi's series dominated the time. */
typedef struct {
  double w[IP_MAX_TERMS][IP_MAX_TERMS];
  uint8_t have[IP_MAX_TERMS];
} ip_Zorin;

/* A plan's step. Stored stencils cost more to fault in and stream through than the fast rules cost to
 * evaluate, and a decoder uses each stencil once, so a lazy plan (every rule's stencil provably fits in
 * IP_MAX_TERMS: quad faces of degree <= 20, triangle valences <= 19) keeps no terms and evaluates each
 * stencil where it is used. Other plans store them, as the rules' failure must show at set-up. */
typedef struct {
  ip_Group g[2];        /* synthesis order: g[0] first (edge points), then g[1] (face points) */
  int groups, quad, lazy; /* lazy: g[i].start and term are NULL                                   */
  ip_Zorin zc;          /* tri: the weights of the valences present                              */
} ip_State;

typedef struct {
  uint32_t src[IP_MAX_TERMS];
  double w[IP_MAX_TERMS];
  int n, overflow; /* overflow: a rule needed more than IP_MAX_TERMS sources (plan fails) */
  const ip_Zorin *zc; /* NULL: no cache */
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
  if (j >= n) j = j < 2 * n ? j - n : j % n; /* the callers' offsets stay within one turn: no division */
  else if (j < 0) j = j >= -n ? j + n : ((j % n) + n) % n;
  return c->idx[c->start[r] + (uint32_t)j];
}

/* In a row of four, the entry two places after the first one equal to x, or LIFT_NONE: what
 * ring_at(row, ring_index(row, x) + 2) gives, by selects instead of a search loop, whose exit branch
 * mispredicts (the first match wins as the last select). */
static inline uint32_t opposite4(const uint32_t *r, uint32_t x) {
  uint32_t t = LIFT_NONE;
  t = r[3] == x ? r[1] : t;
  t = r[2] == x ? r[0] : t;
  t = r[1] == x ? r[3] : t;
  t = r[0] == x ? r[2] : t;
  return t;
}

/* The vertex continuing the line b -> a beyond a, or LIFT_NONE. */
static inline uint32_t continuation(const lift_Level *lv, uint32_t a, uint32_t b, uint32_t regularValence) {
  const lift_Csr *vv = &lv->vertVerts;
  const uint32_t *row = vv->idx + vv->start[a];
  uint32_t n = ring_len(vv, a), j = 0;
  if (!lv->vertBoundary[a]) { /* across an interior vertex: the opposite ring entry if regular */
    if (n != regularValence) return LIFT_NONE; /* whether or not b is in the ring */
    if (n == 4) return opposite4(row, b);
  }
  while (j < n && row[j] != b) j++;
  if (j == n) return LIFT_NONE;
  if (lv->vertBoundary[a]) /* along the boundary: the other boundary neighbour */
    return j == 0 ? row[n - 1] : j == n - 1 ? row[0] : LIFT_NONE;
  j += regularValence / 2;
  return row[j >= n ? j - n : j];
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

/* Edge point of the edge opposite to edge slot es in the quad face-point slot g, or LIFT_NONE (also for
 * g == LIFT_NONE). */
static inline uint32_t opposite_edge(const lift_Level *lv, uint32_t g, uint32_t es) {
  if (g == LIFT_NONE) return LIFT_NONE;
  uint32_t f = g - lv->nv - lv->ne;
  const lift_Csr *fe = &lv->faceEdges;
  return ring_len(fe, f) == 4 ? opposite4(fe->idx + fe->start[f], es) : LIFT_NONE;
}
/* The face on the other side of edge slot es from face-point slot g. */
static inline uint32_t across(const lift_Level *lv, uint32_t es, uint32_t g) {
  uint32_t e = es - lv->nv, f0 = lv->edgeFaces[2 * e], f1 = lv->edgeFaces[2 * e + 1];
  return f0 == g ? f1 : f0;
}

static void quad_face(const lift_Level *lv, uint32_t f, ip_Stencil *s) {
  const lift_Csr *fe = &lv->faceEdges, *fv = &lv->faceVerts;
  uint32_t n = ring_len(fe, f), g = lv->nv + lv->ne + f;
  if (n == 4) {
    for (int dir = 0; dir < 2; dir++) {
      uint32_t e0 = ring_at(fe, f, dir), e2 = ring_at(fe, f, dir + 2);
      uint32_t e0b = opposite_edge(lv, across(lv, e0, g), e0);
      uint32_t e2b = opposite_edge(lv, across(lv, e2, g), e2);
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
static double zorin_weight(uint32_t j, uint32_t k) {
  if (k == 3) return j == 0 ? 5.0 / 12 : -1.0 / 12;
  if (k == 4) return j == 0 ? 3.0 / 8 : j == 2 ? -1.0 / 8 : 0.0;
  return (0.25 + lift_cos2pi(j, k) + 0.5 * lift_cos2pi(2 * j % k, k)) / k;
}
static void zorin(const lift_Level *lv, uint32_t a, uint32_t b, double scale, ip_Stencil *s) {
  const lift_Csr *vv = &lv->vertVerts;
  uint32_t k = ring_len(vv, a);
  int j0 = ring_index(vv, a, b);
  const double *cw = NULL;
  if (s->zc && k < IP_MAX_TERMS && s->zc->have[k]) cw = s->zc->w[k];
  st_add(s, a, 0.75 * scale);
  for (uint32_t j = 0; j < k; j++) {
    double w = cw ? cw[j] : zorin_weight(j, k);
    if (w != 0) st_add(s, ring_at(vv, a, j0 + (int)j), w * scale);
  }
}

/* The two ring neighbours of interior valence-6 vertex a that flank edge (a, b) at distance 2 (the
 * butterfly's -1/16 sources). */
static void butterfly_pair(const lift_Level *lv, uint32_t a, uint32_t b, uint32_t *plus, uint32_t *minus) {
  int j = ring_index(&lv->vertVerts, a, b);
  *plus = ring_at(&lv->vertVerts, a, j + 2);
  *minus = ring_at(&lv->vertVerts, a, j - 2);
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
    uint32_t a1, a2, b1, b2;
    butterfly_pair(lv, a, b, &a1, &a2);
    butterfly_pair(lv, b, a, &b1, &b2);
    st_add(s, a, 0.5); st_add(s, b, 0.5); st_add(s, c, 0.125); st_add(s, d, 0.125);
    st_add(s, a1, -0.0625); st_add(s, a2, -0.0625); st_add(s, b1, -0.0625); st_add(s, b2, -0.0625);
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

/* ---- fast paths ----------------------------------------------------------------------------------------
 * Plan set-up time matters (the decoder builds every level's plan), so the common cases skip the generic
 * machinery above. The regular stencils have dyadic weights (exact in double and in fixed point, none
 * rounds to 0) summing to exactly IP_ONE. When their sources are pairwise distinct, st_add merges
 * nothing and the partition-of-unity correction is 0, so the generic path would store exactly these
 * terms in this order: the fast path writes them directly. Otherwise it returns 0 and the generic rule
 * runs. The duplicate tests are straight-line code (as loops they mispredict their exits, and vectorized
 * they stall on store forwarding); a missing source is first replaced by a distinct non-slot value. */
static inline uint32_t no_src(uint32_t v, uint32_t i) { return v == LIFT_NONE ? LIFT_NONE - 1 - i : v; }
static inline int dup4(uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  return (a == b) | (a == c) | (a == d) | (b == c) | (b == d) | (c == d);
}
static inline int in4(uint32_t x, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  return (x == a) | (x == b) | (x == c) | (x == d);
}
/* a..d distinct and e..h distinct: any of a..d among e..h? (scalars: arrays here get vectorized) */
static inline int cross4(uint32_t a, uint32_t b, uint32_t c, uint32_t d, uint32_t e, uint32_t f, uint32_t g,
                         uint32_t h) {
  return in4(a, e, f, g, h) | in4(b, e, f, g, h) | in4(c, e, f, g, h) | in4(d, e, f, g, h);
}

/* line_rule() with scale 1/div (div 1 or 2), written to o; returns the term count. */
static inline int line_put(ip_Term *o, uint32_t a, uint32_t b, uint32_t a2, uint32_t b2, int32_t div) {
  int32_t q16 = IP_ONE / 16 / div, q8 = IP_ONE / 8 / div;
  if (a2 != LIFT_NONE && b2 != LIFT_NONE) {
    o[0] = (ip_Term){a2, -q16}, o[1] = (ip_Term){a, 9 * q16}, o[2] = (ip_Term){b, 9 * q16}, o[3] = (ip_Term){b2, -q16};
    return 4;
  }
  if (a2 != LIFT_NONE) {
    o[0] = (ip_Term){a2, -q8}, o[1] = (ip_Term){a, 6 * q8}, o[2] = (ip_Term){b, 3 * q8};
    return 3;
  }
  if (b2 != LIFT_NONE) {
    o[0] = (ip_Term){b2, -q8}, o[1] = (ip_Term){b, 6 * q8}, o[2] = (ip_Term){a, 3 * q8};
    return 3;
  }
  o[0] = (ip_Term){a, IP_ONE / 2 / div}, o[1] = (ip_Term){b, IP_ONE / 2 / div};
  return 2;
}

/* The fast rules write target i's terms to o and return their count, or 0 (then the generic rule runs). */
static inline int quad_edgeFast(const lift_Level *lv, uint32_t e, ip_Term *o) {
  uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
  uint32_t a2 = continuation(lv, a, b, 4), b2 = continuation(lv, b, a, 4);
  return dup4(a, b, no_src(a2, 0), no_src(b2, 1)) ? 0 : line_put(o, a, b, a2, b2, 1);
}

static inline int quad_faceFast(const lift_Level *lv, uint32_t f, ip_Term *o) {
  const lift_Csr *fe = &lv->faceEdges;
  if (ring_len(fe, f) != 4) return 0;
  const uint32_t *r = fe->idx + fe->start[f];
  uint32_t g = lv->nv + lv->ne + f, e0 = r[0], e1 = r[1], e2 = r[2], e3 = r[3];
  uint32_t o0 = opposite_edge(lv, across(lv, e0, g), e0), o1 = opposite_edge(lv, across(lv, e1, g), e1);
  uint32_t o2 = opposite_edge(lv, across(lv, e2, g), e2), o3 = opposite_edge(lv, across(lv, e3, g), e3);
  uint32_t p0 = no_src(o0, 0), p1 = no_src(o1, 1), p2 = no_src(o2, 2), p3 = no_src(o3, 3);
  if (dup4(e0, e1, e2, e3) | dup4(p0, p1, p2, p3) | cross4(e0, e1, e2, e3, p0, p1, p2, p3)) return 0;
  int n = line_put(o, e0, e2, o0, o2, 2);
  return n + line_put(o + n, e1, e3, o1, o3, 2);
}

/* ring_index(b) in a row of six by selects (an absent b gives 5, which wraps to the same entries at
 * distance 2 as ring_index's -1). */
static inline uint32_t index6(const uint32_t *r, uint32_t b) {
  uint32_t j = 5;
  j = r[4] == b ? 4 : j;
  j = r[3] == b ? 3 : j;
  j = r[2] == b ? 2 : j;
  j = r[1] == b ? 1 : j;
  j = r[0] == b ? 0 : j;
  return j;
}

static inline int tri_edgeFast(const lift_Level *lv, uint32_t e, ip_Term *o) {
  const lift_Csr *vv = &lv->vertVerts;
  uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
  uint32_t c = lv->edgeWings[2 * e], d = lv->edgeWings[2 * e + 1];
  int ba = lv->vertBoundary[a], bb = lv->vertBoundary[b];
  if (c == LIFT_NONE || d == LIFT_NONE) {
    uint32_t a2 = continuation(lv, a, b, 6), b2 = continuation(lv, b, a, 6);
    return dup4(a, b, no_src(a2, 0), no_src(b2, 1)) ? 0 : line_put(o, a, b, a2, b2, 1);
  }
  if (ba && bb) {
    if (dup4(a, b, c, d)) return 0;
    o[0] = (ip_Term){a, IP_ONE / 8 * 3}, o[1] = (ip_Term){b, IP_ONE / 8 * 3};
    o[2] = (ip_Term){c, IP_ONE / 8}, o[3] = (ip_Term){d, IP_ONE / 8};
    return 4;
  }
  if (ba || bb || ring_len(vv, a) != 6 || ring_len(vv, b) != 6) return 0; /* Zorin's rule: not dyadic */
  /* butterfly_pair() of both ends */
  const uint32_t *ra = vv->idx + vv->start[a], *rb = vv->idx + vv->start[b];
  uint32_t ja = index6(ra, b), jb = index6(rb, a);
  uint32_t a1 = ra[ja < 4 ? ja + 2 : ja - 4], a2 = ra[ja >= 2 ? ja - 2 : ja + 4];
  uint32_t b1 = rb[jb < 4 ? jb + 2 : jb - 4], b2 = rb[jb >= 2 ? jb - 2 : jb + 4];
  if (dup4(a, b, c, d) | dup4(a1, a2, b1, b2) | cross4(a, b, c, d, a1, a2, b1, b2)) return 0;
  o[0] = (ip_Term){a, IP_ONE / 2}, o[1] = (ip_Term){b, IP_ONE / 2};
  o[2] = (ip_Term){c, IP_ONE / 8}, o[3] = (ip_Term){d, IP_ONE / 8};
  o[4] = (ip_Term){a1, -IP_ONE / 16}, o[5] = (ip_Term){a2, -IP_ONE / 16};
  o[6] = (ip_Term){b1, -IP_ONE / 16}, o[7] = (ip_Term){b2, -IP_ONE / 16};
  return 8;
}

/* ---- shared machinery --------------------------------------------------------------------------------- */
/* The generic path for one target: the rule's stencil rounded to fixed point, written to o (room for
 * IP_MAX_TERMS); returns the term count or a negative LIFT_ERR_*. */
static int generic(ip_Term *o, const lift_Level *lv, const ip_Zorin *zc, uint32_t i,
                   void (*rule)(const lift_Level *, uint32_t, ip_Stencil *)) {
  ip_Stencil s;
  s.n = 0;
  s.overflow = 0;
  s.zc = zc;
  rule(lv, i, &s);
  if (s.overflow) return LIFT_ERR_TOPOLOGY; /* valence or face degree too high for these rules */
  int64_t sum = 0;
  int big = 0, m = 0;
  for (int k = 0; k < s.n; k++) {
    double x = s.w[k] * IP_ONE;
    int32_t w = (int32_t)(x < 0 ? -(int64_t)(-x + 0.5) : (int64_t)(x + 0.5));
    if (w == 0) continue;
    o[m] = (ip_Term){s.src[k], w};
    sum += w;
    if (w > o[big].w || m == 0) big = m;
    m++;
  }
  if (m == 0) return LIFT_ERR_TOPOLOGY;
  o[big].w += (int32_t)(IP_ONE - sum); /* exact partition of unity */
  return m;
}

enum { IP_QUAD_EDGES, IP_QUAD_FACES, IP_TRI_EDGES };

/* The stencil of target i (0-based in its group) of one kind, written to o: its term count or a negative
 * LIFT_ERR_*. The kind is a constant at each call of this inline function, so each gets its fast rule. */
static inline int rule_terms(ip_Term *o, const lift_Level *lv, const ip_Zorin *zc, uint32_t i, int kind) {
  static void (*const k_rule[3])(const lift_Level *, uint32_t, ip_Stencil *) = {quad_edge, quad_face, tri_edge};
  int k = kind == IP_QUAD_EDGES ? quad_edgeFast(lv, i, o)
        : kind == IP_QUAD_FACES ? quad_faceFast(lv, i, o)
                                : tri_edgeFast(lv, i, o);
  return k ? k : generic(o, lv, zc, i, k_rule[kind]);
}

static inline int group_kind(const ip_State *st, int gi) { return st->quad ? gi : IP_TRI_EDGES; }

/* Targets [first, end) of one kind, stored. */
static int build_group(ip_Group *g, const lift_Level *lv, const ip_Zorin *zc, int kind) {
  uint32_t n = g->end - g->first;
  /* initial capacity: the regular stencils' sizes (4-point edge and tensor face rules, butterfly) */
  size_t cap = (size_t)n * (kind == IP_QUAD_EDGES ? 4 : 8) + IP_MAX_TERMS;
  g->start = malloc(((size_t)n + 1) * sizeof *g->start);
  g->term = malloc(cap * sizeof *g->term);
  if (!g->start || !g->term) return LIFT_ERR_MEMORY;
  uint32_t at = 0;
  for (uint32_t i = 0; i < n; i++) {
    if (cap - at < IP_MAX_TERMS) { /* grow */
      if (at > UINT32_MAX - 2 * IP_MAX_TERMS) return LIFT_ERR_MEMORY;
      size_t nc = cap + cap / 2 + IP_MAX_TERMS;
      ip_Term *t = realloc(g->term, nc * sizeof *t);
      if (!t) return LIFT_ERR_MEMORY;
      g->term = t;
      cap = nc;
    }
    g->start[i] = at;
    int k = kind == IP_QUAD_EDGES ? rule_terms(g->term + at, lv, zc, i, IP_QUAD_EDGES)
          : kind == IP_QUAD_FACES ? rule_terms(g->term + at, lv, zc, i, IP_QUAD_FACES)
                                  : rule_terms(g->term + at, lv, zc, i, IP_TRI_EDGES);
    if (k < 0) return k;
    at += (uint32_t)k;
  }
  g->start[n] = at;
  return LIFT_OK;
}

static void ip_free(void *state) {
  ip_State *st = state;
  if (!st) return;
  for (int i = 0; i < 2; i++) {
    free(st->g[i].start);
    free(st->g[i].term);
  }
  free(st);
}

static int prepare_common(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse, int quad) {
  *state = NULL;
  if (lv->topo != (quad ? LIFT_TOPO_QUAD : LIFT_TOPO_TRI)) return LIFT_ERR_TOPOLOGY;
  ip_State *st = calloc(1, sizeof *st);
  if (!st) return LIFT_ERR_MEMORY;
  uint32_t maxRow = 0;
  for (uint32_t v = 0; v < lv->nv; v++) {
    uint32_t k = ring_len(&lv->vertVerts, v);
    maxRow = k > maxRow ? k : maxRow;
    if (!quad && k < IP_MAX_TERMS && !st->zc.have[k]) {
      for (uint32_t j = 0; j < k; j++) st->zc.w[k][j] = zorin_weight(j, k);
      st->zc.have[k] = 1;
    }
  }
  if (maxRow > LIFT_MAX_ROW) {
    free(st);
    return LIFT_ERR_TOPOLOGY;
  }
  st->quad = quad;
  st->groups = quad ? 2 : 1;
  st->g[0] = (ip_Group){lv->nv, lv->nv + lv->ne, NULL, NULL};
  st->g[1] = (ip_Group){lv->nv + lv->ne, quad ? lv->nFine : lv->nv + lv->ne, NULL, NULL};
  if (quad) {
    st->lazy = 1;
    for (uint32_t f = 0; f < lv->nf && st->lazy; f++) { /* as mesh_buildHier makes them: a stored plan checks */
      const uint32_t d = ring_len(&lv->faceVerts, f);
      st->lazy = d >= 3 && d <= IP_MAX_TERMS / 2 && ring_len(&lv->faceEdges, f) == d;
    }
  } else {
    st->lazy = maxRow <= IP_MAX_TERMS / 2 - 1;
  }
  int rc = LIFT_OK;
  for (int gi = 0; gi < st->groups && rc == LIFT_OK && !st->lazy; gi++)
    rc = build_group(&st->g[gi], lv, &st->zc, group_kind(st, gi));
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

/* floor(s / IP_ONE + 1/2) for |s| < 2^61: the bias, a multiple of IP_ONE, makes the value non-negative, so
 * an unsigned shift is floor division (what lift_roundShift computes, in three instructions). */
static inline int64_t ip_round(int64_t s) {
  const uint64_t bias = (uint64_t)1 << 61;
  return (int64_t)((((uint64_t)s + bias + IP_ONE / 2) >> IP_SHIFT) - (bias >> IP_SHIFT));
}

#if defined(__GNUC__) || defined(__clang__)
#define IP_INLINE static inline __attribute__((always_inline))
#else
#define IP_INLINE static inline
#endif

/* The stencil of target t of group gi (of this kind): the stored terms, or (lazy plans) the rule evaluated into
 * buf, which cannot fail. Returns the term count; *terms points at them. */
IP_INLINE int target_terms(const ip_State *st, const lift_Level *lv, int gi, int kind, uint32_t t, ip_Term *buf,
                           const ip_Term **terms) {
  const ip_Group *g = &st->g[gi];
  if (!st->lazy) {
    *terms = g->term + g->start[t - g->first];
    return (int)(g->start[t - g->first + 1] - g->start[t - g->first]);
  }
  *terms = buf;
  const int n = rule_terms(buf, lv, &st->zc, t - g->first, kind);
  return n > 0 ? n : 0;
}

/* The fixed-point sums S = 2^16 P of target t of group gi, per axis. Weights are bounded by 2^17 and stencils by
 * IP_MAX_TERMS terms, so the int64 sums of int32 values stay below 2^54. */
IP_INLINE void stencil_sums(const ip_State *st, const lift_Level *lv, int gi, int kind, uint32_t t,
                            const int32_t *xyz, int64_t s[3]) {
  ip_Term buf[IP_MAX_TERMS];
  const ip_Term *k;
  const int n = target_terms(st, lv, gi, kind, t, buf, &k);
  int64_t s0 = 0, s1 = 0, s2 = 0;
  for (int i = 0; i < n; i++) {
    const int32_t *x = xyz + 3 * (size_t)k[i].src;
    int64_t w = k[i].w;
    s0 += w * x[0];
    s1 += w * x[1];
    s2 += w * x[2];
  }
  s[0] = s0, s[1] = s1, s[2] = s2;
}

/* What one pass over targets [from, to) of group gi does with each prediction. */
enum { IP_ANALYZE, IP_SYNTHESIZE, IP_PREDICT };

/* src: the values predicted from; dst: where analysis and synthesis update them (src itself), NULL to predict. */
IP_INLINE int pass_kind(const ip_State *st, const lift_Level *lv, int gi, int kind, int mode, uint32_t from,
                        uint32_t to, const int32_t *src, int32_t *dst, int64_t *pred, int32_t *frac) {
  int ovf = 0;
  for (uint32_t t = from; t < to; t++) {
    int64_t s[3];
    stencil_sums(st, lv, gi, kind, t, src, s);
    for (int c = 0; c < 3; c++) {
      const int64_t p = ip_round(s[c]);
      int32_t *x = mode == IP_PREDICT ? NULL : &dst[3 * (size_t)t + c];
      if (mode == IP_ANALYZE) *x = lift_store(*x - p, &ovf);
      else if (mode == IP_SYNTHESIZE) *x = lift_store(*x + p, &ovf);
      else pred[3 * (size_t)(t - from) + c] = p, frac[3 * (size_t)(t - from) + c] = (int32_t)(s[c] - p * IP_ONE);
    }
  }
  return ovf;
}
/* One instance per kind and mode, so each loop has its rule and its store inlined. */
static int pass(const ip_State *st, const lift_Level *lv, int gi, int mode, uint32_t from, uint32_t to,
                const int32_t *src, int32_t *dst, int64_t *pred, int32_t *frac) {
  switch (group_kind(st, gi) * 3 + mode) {
  case IP_QUAD_EDGES * 3 + IP_ANALYZE: return pass_kind(st, lv, gi, IP_QUAD_EDGES, IP_ANALYZE, from, to, src, dst, pred, frac);
  case IP_QUAD_EDGES * 3 + IP_SYNTHESIZE: return pass_kind(st, lv, gi, IP_QUAD_EDGES, IP_SYNTHESIZE, from, to, src, dst, pred, frac);
  case IP_QUAD_EDGES * 3 + IP_PREDICT: return pass_kind(st, lv, gi, IP_QUAD_EDGES, IP_PREDICT, from, to, src, dst, pred, frac);
  case IP_QUAD_FACES * 3 + IP_ANALYZE: return pass_kind(st, lv, gi, IP_QUAD_FACES, IP_ANALYZE, from, to, src, dst, pred, frac);
  case IP_QUAD_FACES * 3 + IP_SYNTHESIZE: return pass_kind(st, lv, gi, IP_QUAD_FACES, IP_SYNTHESIZE, from, to, src, dst, pred, frac);
  case IP_QUAD_FACES * 3 + IP_PREDICT: return pass_kind(st, lv, gi, IP_QUAD_FACES, IP_PREDICT, from, to, src, dst, pred, frac);
  case IP_TRI_EDGES * 3 + IP_ANALYZE: return pass_kind(st, lv, gi, IP_TRI_EDGES, IP_ANALYZE, from, to, src, dst, pred, frac);
  case IP_TRI_EDGES * 3 + IP_SYNTHESIZE: return pass_kind(st, lv, gi, IP_TRI_EDGES, IP_SYNTHESIZE, from, to, src, dst, pred, frac);
  default: return pass_kind(st, lv, gi, IP_TRI_EDGES, IP_PREDICT, from, to, src, dst, pred, frac);
  }
}

static int ip_fwd(const void *state, const lift_Level *lv, int32_t *xyz) {
  const ip_State *st = state;
  int ovf = 0;
  for (int gi = st->groups - 1; gi >= 0; gi--) /* face points first: they predict from edge points */
    ovf |= pass(st, lv, gi, IP_ANALYZE, st->g[gi].first, st->g[gi].end, xyz, xyz, NULL, NULL);
  return ovf;
}

static void ip_inv(const void *state, const lift_Level *lv, int32_t *xyz) {
  const ip_State *st = state;
  for (int gi = 0; gi < st->groups; gi++) pass(st, lv, gi, IP_SYNTHESIZE, st->g[gi].first, st->g[gi].end, xyz, xyz, NULL, NULL);
}

static int ip_predict(const void *state, const lift_Level *lv, const int32_t *xyz, uint32_t from, uint32_t to,
                      int64_t *pred, int32_t *frac) {
  const ip_State *st = state;
  for (int gi = 0; gi < st->groups; gi++) {
    const ip_Group *g = &st->g[gi];
    if (from < g->first || to > g->end || from > to) continue;
    pass(st, lv, gi, IP_PREDICT, from, to, xyz, NULL, pred, frac);
    return LIFT_OK;
  }
  return LIFT_ERR_PARAM;
}

static void ip_invPredicted(const void *state, const lift_Level *lv, int32_t *xyz, const int64_t *pred) {
  int ovf = 0;
  (void)state;
  for (size_t i = 3 * (size_t)lv->nv; i < 3 * (size_t)lv->nFine; i++) xyz[i] = lift_store(xyz[i] + pred[i - 3 * (size_t)lv->nv], &ovf);
}

static void ip_refineZero(const void *state, const lift_Level *lv, double *pos) {
  const ip_State *st = state;
  for (int gi = 0; gi < st->groups; gi++)
    for (uint32_t t = st->g[gi].first; t < st->g[gi].end; t++) {
      ip_Term buf[IP_MAX_TERMS];
      const ip_Term *k;
      const int n = target_terms(st, lv, gi, group_kind(st, gi), t, buf, &k);
      for (int c = 0; c < 3; c++) {
        double s = 0;
        for (int i = 0; i < n; i++) s += (double)k[i].w * pos[3 * (size_t)k[i].src + c];
        pos[3 * (size_t)t + c] = s / IP_ONE;
      }
    }
}

const lift_SchemeOps lift_opsInterpQuad = {LIFT_INTERP_QUAD, LIFT_TOPO_QUAD, "interp-quad", ip_prepareQuad,
                                           ip_free, ip_fwd, ip_inv, ip_refineZero, ip_predict, ip_invPredicted, NULL};
const lift_SchemeOps lift_opsInterpTri = {LIFT_INTERP_TRI, LIFT_TOPO_TRI, "interp-tri", ip_prepareTri,
                                          ip_free, ip_fwd, ip_inv, ip_refineZero, ip_predict, ip_invPredicted, NULL};
