/* mesh_hier.c -- refinement hierarchies: the flat neighbour tables of every level (lift_Level).
 *
 * The numbering implemented here is normative (docs/FORMAT.md, "Hierarchy numbering"): the decoder
 * rebuilds the hierarchy from the decoded base mesh, so encoder and decoder must agree slot by slot.
 *  - Edges are numbered in order of first appearance, walking faces in order and each face's corners in
 *    order; edge e = (a, b) is oriented as first met (a -> b in face edgeFaces[2e]).
 *  - Rings around a vertex start at its first corner in face order (interior vertex) or at its boundary
 *    edge with an outgoing half-edge (boundary vertex) and turn from a face to the face across the face's
 *    edge entering the vertex.
 *  - quad fine faces: per coarse face f, per corner k: (c_k, e_k, f, e_{k-1}), e_k = edge (c_k, c_{k+1}).
 *  - tri fine faces: per triangle (a,b,c) with edges e0=ab, e1=bc, e2=ca: (a,e0,e2) (b,e1,e0) (c,e2,e1)
 *    (e0,e1,e2).
 *  - dual: the designated corner of v is its ring's first corner and gets slot v; the other corners get
 *    slots nv, nv+1, ... in corner order. Fine faces: F-faces (per face, its corners), then E-faces (per
 *    edge (a,b): (a,k2) (b,k2) (b,k1) (a,k1), k1 = face with a->b, k2 = face with b->a), then V-faces (per
 *    vertex in order of first appearance in the face list, its corners in ring order).
 * Renumbering the base vertices therefore only permutes slots below the base vertex count, at every
 * level, for every topology (the encoder relies on this to number the base canonically). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "mesh_hier.h"

/* Every array of a hierarchy is one allocation recorded here, so mesh_freeHier frees them all (or gives them
 * back to the pool they came from). */
typedef struct {
  struct hier_Block { void *p; size_t n, size; } *blocks;
  size_t count, cap;
  lift_Pool *pool; /* NULL: plain malloc / free */
} hier_Store;

static hier_Store *store_new(lift_Pool *pool) {
  hier_Store *s = calloc(1, sizeof *s);
  if (s) s->pool = pool;
  return s;
}
static void *store_get(hier_Store *s, size_t n, size_t size, int zero) {
  if (s->count == s->cap) {
    size_t cap = s->cap ? 2 * s->cap : 64;
    struct hier_Block *b = realloc(s->blocks, cap * sizeof *b);
    if (!b) return NULL;
    s->blocks = b;
    s->cap = cap;
  }
  if (n == 0) n = 1;
  void *p = zero ? lift_poolAllocZero(s->pool, n, size) : lift_poolAlloc(s->pool, n, size);
  if (p) s->blocks[s->count++] = (struct hier_Block){p, n, size};
  return p;
}
/* Uninitialised: for arrays that are written in full before they are read (most of them). */
static void *store_alloc(hier_Store *s, size_t n, size_t size) { return store_get(s, n, size, 0); }
static void *store_zalloc(hier_Store *s, size_t n, size_t size) { return store_get(s, n, size, 1); }

static void store_free(hier_Store *s) {
  if (!s) return;
  for (size_t i = 0; i < s->count; i++) lift_poolRelease(s->pool, s->blocks[i].p, s->blocks[i].n, s->blocks[i].size);
  free(s->blocks);
  free(s);
}


/* The coarse mesh of one step plus everything derived from it while building the step. */
typedef struct {
  uint32_t nv, nf, nh;      /* vertices, faces, corners (= half-edges)                    */
  const uint32_t *fs, *fi;  /* face CSR                                                   */
  uint32_t ne;
  uint32_t *cornerFace;     /* nh: face of each corner (only when deg == 0: see corner_face) */
  uint32_t *cornerEdge;     /* nh: edge of the half-edge leaving each corner               */
  uint32_t *edgeV;          /* 2*ne: (a, b) as first met                                   */
  uint32_t *edgeHe;         /* 2*ne: corner of a->b, corner of b->a (LIFT_NONE: boundary)  */
  uint32_t deg;             /* 4 or 3 when every face has that degree (split meshes), else 0 */
} hier_Coarse;

static inline uint32_t corner_face(const hier_Coarse *c, uint32_t k) {
  return c->deg == 4 ? k >> 2 : c->deg == 3 ? k / 3 : c->cornerFace[k];
}

/* Corners of face f are fs[f] .. fs[f+1]-1; split meshes (deg 4 or 3) need no lookup. */
static inline uint32_t next_corner(const hier_Coarse *c, uint32_t k) {
  if (c->deg == 4) return (k & ~3u) | ((k + 1) & 3u);
  if (c->deg == 3) return k + 1 - 3 * (uint32_t)(k % 3 == 2); /* branch-free: the corner is data-dependent */
  uint32_t f = c->cornerFace[k];
  return k + 1 < c->fs[f + 1] ? k + 1 : c->fs[f];
}
static inline uint32_t prev_corner(const hier_Coarse *c, uint32_t k) {
  if (c->deg == 4) return (k & ~3u) | ((k - 1) & 3u);
  if (c->deg == 3) return k - 1 + 3 * (uint32_t)(k % 3 == 0);
  uint32_t f = c->cornerFace[k];
  return k > c->fs[f] ? k - 1 : c->fs[f + 1] - 1;
}

static uint64_t hash_key(uint32_t a, uint32_t b) {
  uint64_t k = ((uint64_t)(a < b ? a : b) << 32) | (a < b ? b : a);
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  return k;
}

/* Edges, corner tables and manifold checks for one coarse mesh. Scratch goes into the store too (it is
 * small next to the tables and keeps the error paths simple). */
static int build_edges(hier_Coarse *c, hier_Store *s, mesh_Err *err) {
  uint32_t nh = c->nh;
  c->cornerFace = store_alloc(s, nh, sizeof(uint32_t));
  c->cornerEdge = store_alloc(s, nh, sizeof(uint32_t));
  c->edgeV = store_alloc(s, 2 * (size_t)nh, sizeof(uint32_t));
  c->edgeHe = store_alloc(s, 2 * (size_t)nh, sizeof(uint32_t));
  size_t cap = 16;
  while (cap < 2 * (size_t)nh) cap *= 2;
  uint32_t *table = store_zalloc(s, cap, sizeof(uint32_t)); /* edge id + 1, 0 = empty */
  if (!c->cornerFace || !c->cornerEdge || !c->edgeV || !c->edgeHe || !table)
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building edges");
  for (uint32_t f = 0; f < c->nf; f++)
    for (uint32_t k = c->fs[f]; k < c->fs[f + 1]; k++) c->cornerFace[k] = f;
  uint32_t ne = 0;
  for (uint32_t k = 0; k < nh; k++) {
    uint32_t a = c->fi[k], b = c->fi[next_corner(c, k)];
    size_t h = (size_t)hash_key(a, b) & (cap - 1);
    for (;;) {
      uint32_t t = table[h];
      if (t == 0) {
        table[h] = ++ne;
        c->edgeV[2 * (ne - 1)] = a;
        c->edgeV[2 * (ne - 1) + 1] = b;
        c->edgeHe[2 * (ne - 1)] = k;
        c->edgeHe[2 * (ne - 1) + 1] = LIFT_NONE;
        c->cornerEdge[k] = ne - 1;
        break;
      }
      uint32_t e = t - 1, ea = c->edgeV[2 * e], eb = c->edgeV[2 * e + 1];
      if ((ea == a && eb == b) || (ea == b && eb == a)) {
        if (ea == a)
          return mesh_fail(err, MESH_ERR_INVALID, "edge (%u,%u) is used twice in the same direction "
                      "(inconsistent orientation or non-manifold)", a, b);
        if (c->edgeHe[2 * e + 1] != LIFT_NONE)
          return mesh_fail(err, MESH_ERR_INVALID, "edge (%u,%u) has more than two faces", a, b);
        c->edgeHe[2 * e + 1] = k;
        c->cornerEdge[k] = e;
        break;
      }
      h = (h + 1) & (cap - 1);
    }
  }
  c->ne = ne;
  return MESH_OK;
}

/* The other half-edge (its corner) of corner k's edge, LIFT_NONE on a boundary. */
static inline uint32_t twin_corner(const hier_Coarse *c, uint32_t k) {
  uint32_t e = c->cornerEdge[k];
  return c->edgeHe[2 * e] == k ? c->edgeHe[2 * e + 1] : c->edgeHe[2 * e];
}

/* One half-edge (corner j, to corner jn of the same face, twin corner t or LIFT_NONE) of split_edges. */
static inline int split_half(hier_Coarse *c, uint32_t j, uint32_t jn, uint32_t t, uint32_t *ne, uint32_t neSplit) {
  if (t != LIFT_NONE && t < j) {
    c->cornerEdge[j] = c->cornerEdge[t];
    return 1;
  }
  uint32_t e = (*ne)++;
  if (e >= neSplit) return 0; /* cannot happen: the split's edge count is exact */
  c->edgeV[2 * e] = c->fi[j];
  c->edgeV[2 * e + 1] = c->fi[jn];
  c->edgeHe[2 * e] = j;
  c->edgeHe[2 * e + 1] = t;
  c->cornerEdge[j] = e;
  return 1;
}

/* build_edges for the quad or triangle split c of pc (nothing to validate), without hashing: the twin of each
 * fine corner follows from pc's twins (the fine faces' layout is fixed, see the header comment). The numbering
 * is the same: walking the fine corners in order, an edge is new at the smaller corner of its two half-edges. */
static int split_edges(hier_Coarse *c, const hier_Coarse *pc, lift_Topology topo, hier_Store *s, mesh_Err *err) {
  uint32_t neSplit = 2 * pc->ne + (topo == LIFT_TOPO_QUAD ? pc->nh : 3 * pc->nf), ne = 0;
  c->cornerEdge = store_alloc(s, c->nh, sizeof(uint32_t));
  c->edgeV = store_alloc(s, 2 * (size_t)neSplit, sizeof(uint32_t));
  c->edgeHe = store_alloc(s, 2 * (size_t)neSplit, sizeof(uint32_t));
  if (!c->cornerEdge || !c->edgeV || !c->edgeHe) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building edges");
  int ok = 1;
  if (topo == LIFT_TOPO_QUAD) { /* fine face kk = (c_kk, e_kk, f, e_prev(kk)), corners 4kk .. 4kk+3 */
    for (uint32_t kk = 0; kk < pc->nh && ok; kk++) {
      uint32_t ct = twin_corner(pc, kk), pk = prev_corner(pc, kk), cp = twin_corner(pc, pk), j = 4 * kk;
      ok = split_half(c, j, j + 1, ct == LIFT_NONE ? LIFT_NONE : 4 * next_corner(pc, ct) + 3, &ne, neSplit) && /* c -> e_kk */
           split_half(c, j + 1, j + 2, 4 * next_corner(pc, kk) + 2, &ne, neSplit) &&                           /* e_kk -> f */
           split_half(c, j + 2, j + 3, 4 * pk + 1, &ne, neSplit) &&                                            /* f -> e_prev */
           split_half(c, j + 3, j, cp == LIFT_NONE ? LIFT_NONE : 4 * cp, &ne, neSplit);                        /* e_prev -> c */
    }
  } else { /* triangle f: fine face 4f+i = (x_i, e_i, e_(i-1)) for i < 3, 4f+3 = (e_0, e_1, e_2); corners 12f .. */
    for (uint32_t f = 0; f < pc->nf && ok; f++) {
      uint32_t o = 12 * f;
      for (uint32_t i = 0; i < 3 && ok; i++) {
        uint32_t ct = twin_corner(pc, 3 * f + i), cp = twin_corner(pc, 3 * f + (i + 2) % 3), j = o + 3 * i;
        /* x_i -> e_i: in the face across e_i, the fine face of x_i holds e_i -> x_i at its third corner */
        ok = split_half(c, j, j + 1, ct == LIFT_NONE ? LIFT_NONE : 12 * (ct / 3) + 3 * ((ct % 3 + 1) % 3) + 2, &ne, neSplit) &&
             split_half(c, j + 1, j + 2, o + 9 + (i + 2) % 3, &ne, neSplit) &&                      /* e_i -> e_(i-1) */
             split_half(c, j + 2, j, cp == LIFT_NONE ? LIFT_NONE : 12 * (cp / 3) + 3 * (cp % 3), &ne, neSplit); /* e_(i-1) -> x_i */
      }
      for (uint32_t i = 0; i < 3 && ok; i++) /* e_i -> e_(i+1) */
        ok = split_half(c, o + 9 + i, o + 9 + (i + 1) % 3, o + 3 * ((i + 1) % 3) + 1, &ne, neSplit);
    }
  }
  c->ne = ne;
  return ok && ne == neSplit ? MESH_OK : mesh_fail(err, MESH_ERR_INVALID, "internal error: split edge count");
}

/* Rings in rotation order: ringEdge (edge ids), ringVert, ringFace (coarse faces) and ringCorner (the corner
 * of v in ringFace). Row v has deg(v) edges; faces: deg(v) (interior) or deg(v) - 1 (boundary).
 * The primal levels keep the rings as their vertex tables, so build_rings writes them into the level's store
 * with the slot offsets already added (edge slot = edgeBase + edge, face entry = faceBase + face). */
typedef struct {
  uint32_t *start;    /* nv+1, edges per vertex                */
  uint32_t *edge, *vert;
  uint32_t *fstart;   /* nv+1, faces per vertex                */
  uint32_t *face, *corner;
  uint8_t *boundary;
} hier_Rings;

/* build_edges for the Doo-Sabin step c of pc (closed, nothing to validate), without hashing: the twins of c's
 * corners follow from pc's edges and rings pr (the fine faces' layout is fixed, see the header comment):
 *  - F-face corner kk (k1 = its face, along pc's edge (a, b)) <-> its E-face: (a,k1) -> (b,k1) is E corner 2,
 *    (b,k2) -> (a,k2) is E corner 0;
 *  - E corner 1, (b,k2) -> (b,k1) <-> b's V-face edge leaving (b,k1) = next(he1), E corner 3 <-> a's V-face
 *    edge leaving (a,k2) = next(he2) (a V-face turns from corner kk to the twin of prev(kk), build_rings).
 * Also c's rings, as far as build_level uses them for the dual (fstart, corner): every fine vertex, corner kk of
 * pc (slot[kk]), has valence 4; its ring starts at its smallest corner, F-face corner kk, then turns to its
 * E-face corner of the edge entering kk (the twin of prev(kk)), its V-face corner, and its E-face corner of the
 * edge leaving kk (E corner 3 if kk is that edge's first half-edge, else 1): what build_rings would find. */
static int dual_edges(hier_Coarse *c, const hier_Coarse *pc, const hier_Rings *pr, const uint32_t *slot, hier_Store *s,
                      hier_Rings *r, mesh_Err *err) {
  uint32_t pnh = pc->nh, pne = pc->ne, nh = c->nh, ne = 0, neSplit = 2 * pnh;
  uint32_t *tw = store_alloc(s, nh, sizeof(uint32_t)), *vpos = store_alloc(s, pnh, sizeof(uint32_t));
  c->cornerFace = store_alloc(s, nh, sizeof(uint32_t));
  c->cornerEdge = store_alloc(s, nh, sizeof(uint32_t));
  c->edgeV = store_alloc(s, 2 * (size_t)neSplit, sizeof(uint32_t));
  c->edgeHe = store_alloc(s, 2 * (size_t)neSplit, sizeof(uint32_t));
  r->fstart = store_alloc(s, (size_t)c->nv + 1, sizeof(uint32_t));
  r->corner = store_alloc(s, nh, sizeof(uint32_t));
  if (!tw || !vpos || !c->cornerFace || !c->cornerEdge || !c->edgeV || !c->edgeHe || !r->fstart || !r->corner)
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building edges");
  uint32_t at = pnh + 4 * pne; /* V-faces: in order of their vertex's first corner, corners in ring order */
  for (uint32_t kk = 0; kk < pnh; kk++) {
    uint32_t v = pc->fi[kk];
    if (pr->corner[pr->fstart[v]] != kk) continue;
    for (uint32_t i = pr->fstart[v]; i < pr->fstart[v + 1]; i++) vpos[pr->corner[i]] = at++;
  }
  for (uint32_t kk = 0; kk < pnh; kk++) {
    uint32_t e = pc->cornerEdge[kk], pk = prev_corner(pc, kk), ep = pc->cornerEdge[pk], *o = r->corner + 4 * (size_t)slot[kk];
    int first = pc->edgeHe[2 * e] == kk;
    tw[kk] = pnh + 4 * e + (first ? 2 : 0);
    tw[vpos[kk]] = pnh + 4 * ep + (pc->edgeHe[2 * ep] == pk ? 1 : 3);
    o[0] = kk;
    o[1] = pnh + 4 * ep + (pc->edgeHe[2 * ep] == pk ? 2 : 0); /* = tw[pk] */
    o[2] = vpos[kk];
    o[3] = pnh + 4 * e + (first ? 3 : 1);
  }
  for (uint32_t v = 0; v <= c->nv; v++) r->fstart[v] = 4 * v;
  for (uint32_t e = 0; e < pne; e++) {
    uint32_t he1 = pc->edgeHe[2 * e], he2 = pc->edgeHe[2 * e + 1], *o = tw + pnh + 4 * (size_t)e;
    o[0] = he2;
    o[1] = vpos[next_corner(pc, he1)];
    o[2] = he1;
    o[3] = vpos[next_corner(pc, he2)];
  }
  for (uint32_t f = 0; f < c->nf; f++)
    for (uint32_t k = c->fs[f]; k < c->fs[f + 1]; k++) c->cornerFace[k] = f;
  int ok = 1;
  for (uint32_t j = 0; j < nh && ok; j++) ok = split_half(c, j, next_corner(c, j), tw[j], &ne, neSplit);
  c->ne = ne;
  return ok && ne == neSplit ? MESH_OK : mesh_fail(err, MESH_ERR_INVALID, "internal error: split edge count");
}

static int build_rings(const hier_Coarse *c, hier_Store *s, hier_Store *keep, uint32_t edgeBase, uint32_t faceBase,
                       hier_Rings *r, mesh_Err *err) {
  uint32_t nv = c->nv, nh = c->nh;
  uint32_t *firstCorner = store_alloc(s, nv, sizeof(uint32_t));
  uint32_t *cornerCount = store_zalloc(s, nv, sizeof(uint32_t));
  uint32_t *bstart = store_alloc(s, nv, sizeof(uint32_t)); /* corner whose outgoing edge is boundary */
  r->start = store_alloc(keep, (size_t)nv + 1, sizeof(uint32_t));
  r->fstart = store_alloc(keep, (size_t)nv + 1, sizeof(uint32_t));
  r->boundary = store_alloc(keep, nv, 1);
  if (!firstCorner || !cornerCount || !bstart || !r->start || !r->fstart || !r->boundary)
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building rings");
  for (uint32_t v = 0; v < nv; v++) firstCorner[v] = bstart[v] = LIFT_NONE;
  for (uint32_t k = 0; k < nh; k++) {
    uint32_t v = c->fi[k], e = c->cornerEdge[k];
    if (firstCorner[v] == LIFT_NONE) firstCorner[v] = k;
    cornerCount[v]++;
    if (c->edgeHe[2 * e + 1] == LIFT_NONE) {
      if (bstart[v] != LIFT_NONE)
        return mesh_fail(err, MESH_ERR_INVALID, "vertex %u is non-manifold (several boundary fans)", v);
      bstart[v] = k;
    }
  }
  uint32_t edges = 0, faces = 0;
  for (uint32_t v = 0; v < nv; v++) {
    if (firstCorner[v] == LIFT_NONE)
      return mesh_fail(err, MESH_ERR_INVALID, "vertex %u is not used by any face", v);
    r->boundary[v] = bstart[v] != LIFT_NONE;
    r->start[v] = edges;
    r->fstart[v] = faces;
    edges += cornerCount[v] + r->boundary[v];
    faces += cornerCount[v];
  }
  r->start[nv] = edges;
  r->fstart[nv] = faces;
  r->edge = store_alloc(keep, edges, sizeof(uint32_t));
  r->vert = store_alloc(keep, edges, sizeof(uint32_t));
  r->face = store_alloc(keep, faces, sizeof(uint32_t));
  r->corner = store_alloc(s, faces, sizeof(uint32_t));
  if (!r->edge || !r->vert || !r->face || !r->corner)
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building rings");
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t k0 = r->boundary[v] ? bstart[v] : firstCorner[v], k = k0;
    uint32_t ne = r->start[v], nf = r->fstart[v], nfEnd = r->fstart[v + 1];
    for (;;) {
      if (nf == nfEnd)
        return mesh_fail(err, MESH_ERR_INVALID, "vertex %u is non-manifold (its faces form several fans)", v);
      r->edge[ne] = edgeBase + c->cornerEdge[k];
      r->vert[ne++] = c->fi[next_corner(c, k)];
      r->face[nf] = faceBase + corner_face(c, k);
      r->corner[nf++] = k;
      uint32_t kp = prev_corner(c, k), ep = c->cornerEdge[kp];
      /* the face across edge (p, v) holds v -> p; that half-edge's corner is v's corner there */
      uint32_t other = c->edgeHe[2 * ep] == kp ? c->edgeHe[2 * ep + 1] : c->edgeHe[2 * ep];
      if (other == LIFT_NONE) { /* reached the closing boundary edge */
        r->edge[ne] = edgeBase + ep;
        r->vert[ne++] = c->fi[kp];
        break;
      }
      k = other;
      if (k == k0) break;
    }
    if (nf != nfEnd || ne != r->start[v + 1])
      return mesh_fail(err, MESH_ERR_INVALID, "vertex %u is non-manifold (its faces form several fans)", v);
  }
  return MESH_OK;
}

/* Rings of the quad or triangle split c of pc, in closed form from pc's rings pr: the rows build_rings would
 * find by walking c, without the walk's scattered reads (checked against it by tests/t_fastpath.c).
 *  - Old vertex v: its fine corners are those of its coarse corners, in the same ring order and with the
 *    same start; its neighbours are the edge points of its coarse ring edges.
 *  - Quad edge point E of edge (a, b), he1 = a's corner in face f1 (a -> b), he2 = b's corner in f2, nx = next
 *    corner: E's corners, in ring order, are 4 he1 + 1 (to F1, fine face he1), 4 nx2 + 3 (to a, face nx2),
 *    4 he2 + 1 (to F2, face he2), 4 nx1 + 3 (to b, face nx1); the ring starts at the smallest. On a boundary:
 *    4 nx1 + 3, 4 he1 + 1, then the closing edge of corner 4 he1 (to a).
 *  - Quad face point of f: corners 4 kk + 2 for f's corners kk in order, to the edge point of prev(kk).
 *  - Triangle edge point: with he = 3 f + i, P = 12 f + 3 i + 1 (to the edge point of prev(he), fine face
 *    4 f + i), Q = 12 f + 3 ((i + 1) % 3) + 2 (to the edge's other end, face 4 f + (i + 1) % 3) and M = 12 f
 *    + 9 + i (to the edge point of next(he), face 4 f + 3), the ring is P1 Q2 M2 P2 Q1 M1 from the smallest;
 *    on a boundary Q1 M1 P1, then the closing edge of corner 12 f1 + 3 i1 (to a). */
static int split_rings(const hier_Coarse *c, const hier_Coarse *pc, const hier_Rings *pr, lift_Topology topo,
                       hier_Store *s, hier_Store *keep, hier_Rings *r, mesh_Err *err) {
  uint32_t nv = pc->nv, ne = pc->ne, nf = pc->nf, nh = pc->nh, nb = 2 * ne - nh; /* nb: boundary edges */
  int quad = topo == LIFT_TOPO_QUAD;
  uint32_t fnv = c->nv, edgeBase = c->nv, faceBase = quad ? c->nv + c->ne : 0, faceSlot = nv + ne;
  const uint32_t *ce = c->cornerEdge, *pce = pc->cornerEdge;
  size_t edges = (size_t)pr->start[nv] + (quad ? 4 * (size_t)ne - nb + nh : 6 * (size_t)ne - 2 * (size_t)nb);
  r->start = store_alloc(keep, (size_t)fnv + 1, sizeof(uint32_t));
  r->fstart = store_alloc(keep, (size_t)fnv + 1, sizeof(uint32_t));
  r->boundary = store_alloc(keep, fnv, 1);
  r->edge = store_alloc(keep, edges, sizeof(uint32_t));
  r->vert = store_alloc(keep, edges, sizeof(uint32_t));
  r->face = store_alloc(keep, c->nh, sizeof(uint32_t));
  r->corner = store_alloc(s, c->nh, sizeof(uint32_t));
  if (!r->start || !r->fstart || !r->boundary || !r->edge || !r->vert || !r->face || !r->corner)
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building rings");

  /* old vertices: same rows as the coarse rings */
  memcpy(r->start, pr->start, (size_t)nv * sizeof *r->start);
  memcpy(r->fstart, pr->fstart, (size_t)nv * sizeof *r->fstart);
  memcpy(r->boundary, pr->boundary, nv);
  memcpy(r->vert, pr->edge, (size_t)pr->start[nv] * sizeof *r->vert); /* coarse edge slots = edge points */
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t ek = pr->start[v], j = pr->fstart[v], fk = 0;
    for (; j < pr->fstart[v + 1]; j++, ek++) {
      uint32_t kk = pr->corner[j], q = quad ? kk : kk + kk / 3; /* v's fine face and corner */
      fk = quad ? 4 * kk : 3 * q;
      r->corner[j] = fk;
      r->face[j] = faceBase + q;
      r->edge[ek] = edgeBase + ce[fk];
    }
    if (pr->boundary[v]) r->edge[ek] = edgeBase + ce[fk + (quad ? 3 : 2)]; /* the closing edge entering v */
  }

  /* edge points */
  uint32_t eo = pr->start[nv], fo = pr->fstart[nv];
  for (uint32_t e = 0; e < ne; e++) {
    uint32_t he1 = pc->edgeHe[2 * e], he2 = pc->edgeHe[2 * e + 1], a = pc->edgeV[2 * e], b = pc->edgeV[2 * e + 1];
    uint32_t nx1 = next_corner(pc, he1), cor[6], vert[6], face[6], n;
    r->start[nv + e] = eo;
    r->fstart[nv + e] = fo;
    r->boundary[nv + e] = he2 == LIFT_NONE;
    if (quad) {
      uint32_t f1 = faceSlot + corner_face(pc, he1);
      if (he2 == LIFT_NONE) {
        uint32_t t[3][3] = {{4 * nx1 + 3, b, nx1}, {4 * he1 + 1, f1, he1}, {4 * he1, a, 0}};
        for (int i = 0; i < 3; i++) {
          r->edge[eo + i] = edgeBase + ce[t[i][0]];
          r->vert[eo + i] = t[i][1];
        }
        for (int i = 0; i < 2; i++) {
          r->corner[fo + i] = t[i][0];
          r->face[fo + i] = faceBase + t[i][2];
        }
        eo += 3;
        fo += 2;
        continue;
      }
      uint32_t nx2 = next_corner(pc, he2), f2 = faceSlot + corner_face(pc, he2);
      uint32_t t[4][3] = {{4 * he1 + 1, f1, he1}, {4 * nx2 + 3, a, nx2}, {4 * he2 + 1, f2, he2}, {4 * nx1 + 3, b, nx1}};
      for (int i = 0; i < 4; i++) cor[i] = t[i][0], vert[i] = t[i][1], face[i] = t[i][2];
      n = 4;
    } else {
      uint32_t f1 = he1 / 3, i1 = he1 % 3, j1 = (i1 + 1) % 3, pv1 = nv + pce[3 * f1 + (i1 + 2) % 3],
               nx1e = nv + pce[3 * f1 + j1];
      if (he2 == LIFT_NONE) {
        uint32_t t[4][3] = {{12 * f1 + 3 * j1 + 2, b, 4 * f1 + j1}, {12 * f1 + 9 + i1, nx1e, 4 * f1 + 3},
                            {12 * f1 + 3 * i1 + 1, pv1, 4 * f1 + i1}, {12 * f1 + 3 * i1, a, 0}};
        for (int i = 0; i < 4; i++) {
          r->edge[eo + i] = edgeBase + ce[t[i][0]];
          r->vert[eo + i] = t[i][1];
        }
        for (int i = 0; i < 3; i++) {
          r->corner[fo + i] = t[i][0];
          r->face[fo + i] = t[i][2];
        }
        eo += 4;
        fo += 3;
        continue;
      }
      uint32_t f2 = he2 / 3, i2 = he2 % 3, j2 = (i2 + 1) % 3, pv2 = nv + pce[3 * f2 + (i2 + 2) % 3],
               nx2e = nv + pce[3 * f2 + j2];
      uint32_t t[6][3] = {{12 * f1 + 3 * i1 + 1, pv1, 4 * f1 + i1}, {12 * f2 + 3 * j2 + 2, a, 4 * f2 + j2},
                          {12 * f2 + 9 + i2, nx2e, 4 * f2 + 3},     {12 * f2 + 3 * i2 + 1, pv2, 4 * f2 + i2},
                          {12 * f1 + 3 * j1 + 2, b, 4 * f1 + j1},   {12 * f1 + 9 + i1, nx1e, 4 * f1 + 3}};
      for (int i = 0; i < 6; i++) cor[i] = t[i][0], vert[i] = t[i][1], face[i] = t[i][2];
      n = 6;
    }
    uint32_t m = 0; /* interior: the ring starts at the smallest corner */
    for (uint32_t i = 1; i < n; i++) m = cor[i] < cor[m] ? i : m;
    for (uint32_t i = 0; i < n; i++, m = m + 1 == n ? 0 : m + 1) {
      r->edge[eo + i] = edgeBase + ce[cor[m]];
      r->vert[eo + i] = vert[m];
      r->corner[fo + i] = cor[m];
      r->face[fo + i] = faceBase + face[m];
    }
    eo += n;
    fo += n;
  }

  /* quad face points */
  for (uint32_t f = 0; quad && f < nf; f++) {
    r->start[faceSlot + f] = eo;
    r->fstart[faceSlot + f] = fo;
    r->boundary[faceSlot + f] = 0;
    for (uint32_t kk = pc->fs[f]; kk < pc->fs[f + 1]; kk++, eo++, fo++) {
      r->edge[eo] = edgeBase + ce[4 * kk + 2];
      r->vert[eo] = nv + pce[prev_corner(pc, kk)];
      r->corner[fo] = 4 * kk + 2;
      r->face[fo] = faceBase + kk;
    }
  }
  r->start[fnv] = eo;
  r->fstart[fnv] = fo;
  if (eo != edges || fo != c->nh) return mesh_fail(err, MESH_ERR_INVALID, "internal error: split ring sizes");
  return MESH_OK;
}

static int csr_alloc(hier_Store *s, lift_Csr *out, uint32_t rows, uint64_t entries, uint32_t **start,
                     uint32_t **idx) {
  *start = store_alloc(s, (size_t)rows + 1, sizeof(uint32_t));
  *idx = store_alloc(s, (size_t)entries, sizeof(uint32_t));
  out->rows = rows;
  out->start = *start;
  out->idx = *idx;
  return *start && *idx;
}

static int build_level(mesh_Hier *h, int k, const hier_Coarse *c, const hier_Rings *r, hier_Store *s,
                       mesh_Err *err) {
  lift_Level *lv = &h->lev[k];
  uint32_t nv = c->nv, ne = c->ne, nf = c->nf, nh = c->nh;
  memset(lv, 0, sizeof *lv);
  lv->topo = h->topo;
  lv->nv = nv;
  lv->ne = ne;
  lv->nf = nf;
  uint32_t *st, *ix;
  int ok = 1;

  /* tables shared by the primal topologies */
  if (h->topo != LIFT_TOPO_DUAL) {
    uint32_t *ev = store_alloc(s, 2 * (size_t)ne, sizeof(uint32_t));
    ok = ok && ev;
    if (ok) memcpy(ev, c->edgeV, 2 * (size_t)ne * sizeof *ev);
    lv->edgeVerts = ev;
    /* the coarse faces (the base copy or the previous level's fine faces) and the rings live in this
     * hierarchy's store already: the level shares them */
    lift_Csr fv = {nf, c->fs, c->fi}, ve = {nv, r->start, r->edge}, vv = {nv, r->start, r->vert},
             vf = {nv, r->fstart, r->face};
    lv->faceVerts = fv;
    lv->vertEdges = ve;
    lv->vertVerts = vv;
    lv->vertFaces = vf;
    lv->vertBoundary = r->boundary;
    ix = ok ? store_alloc(s, nh, sizeof(uint32_t)) : NULL;
    ok = ok && ix;
    if (ok) {
      for (uint32_t i = 0; i < nh; i++) ix[i] = nv + c->cornerEdge[i];
      lift_Csr fe = {nf, c->fs, ix};
      lv->faceEdges = fe;
    }
  }
  if (!ok) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building level %d", k);

  if (h->topo == LIFT_TOPO_QUAD) {
    uint32_t *efc = store_alloc(s, 2 * (size_t)ne, sizeof(uint32_t));
    if (!efc) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    for (uint32_t e = 0; e < ne; e++) {
      efc[2 * e] = nv + ne + corner_face(c, c->edgeHe[2 * e]);
      uint32_t o = c->edgeHe[2 * e + 1];
      efc[2 * e + 1] = o == LIFT_NONE ? LIFT_NONE : nv + ne + corner_face(c, o);
    }
    lv->edgeFaces = efc;
    lv->nFine = nv + ne + nf;
    if (!csr_alloc(s, &lv->fineFaces, nh, 4 * (uint64_t)nh, &st, &ix))
      return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    for (uint32_t q = 0; q <= nh; q++) st[q] = 4 * q;
    for (uint32_t f = 0; f < nf; f++) { /* per face, so that the previous corner needs no lookup */
      uint32_t kk = c->fs[f], end = c->fs[f + 1], prevEdge = nv + c->cornerEdge[end - 1];
      for (; kk < end; kk++) {
        uint32_t *o = ix + 4 * (size_t)kk;
        o[0] = c->fi[kk];
        o[1] = nv + c->cornerEdge[kk];
        o[2] = nv + ne + f;
        o[3] = prevEdge;
        prevEdge = o[1];
      }
    }
  } else if (h->topo == LIFT_TOPO_TRI) {
    uint32_t *w = store_alloc(s, 2 * (size_t)ne, sizeof(uint32_t));
    if (!w) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    for (uint32_t e = 0; e < ne; e++)
      for (int side = 0; side < 2; side++) {
        uint32_t he = c->edgeHe[2 * e + side];
        w[2 * e + side] = he == LIFT_NONE ? LIFT_NONE : c->fi[prev_corner(c, he)];
      }
    lv->edgeWings = w;
    lv->nFine = nv + ne;
    if (!csr_alloc(s, &lv->fineFaces, 4 * nf, 12 * (uint64_t)nf, &st, &ix))
      return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    for (uint32_t q = 0; q <= 4 * nf; q++) st[q] = 3 * q;
    for (uint32_t f = 0; f < nf; f++) {
      const uint32_t *cv = c->fi + 3 * (size_t)f;
      uint32_t e0 = nv + c->cornerEdge[3 * f], e1 = nv + c->cornerEdge[3 * f + 1],
               e2 = nv + c->cornerEdge[3 * f + 2];
      uint32_t t[12] = {cv[0], e0, e2, cv[1], e1, e0, cv[2], e2, e1, e0, e1, e2};
      memcpy(ix + 12 * (size_t)f, t, sizeof t);
    }
  } else { /* dual */
    uint32_t *slot = store_alloc(s, nh, sizeof(uint32_t));
    if (!slot) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    for (uint32_t kk = 0; kk < nh; kk++) slot[kk] = LIFT_NONE;
    for (uint32_t v = 0; v < nv; v++) slot[r->corner[r->fstart[v]]] = v;
    uint32_t next = nv;
    for (uint32_t kk = 0; kk < nh; kk++)
      if (slot[kk] == LIFT_NONE) slot[kk] = next++;
    lv->nFine = nh;
    lift_Csr fv = {nf, c->fs, c->fi}, fc = {nf, c->fs, slot}; /* shared, as for the primal levels */
    lv->faceVerts = fv;
    lv->faceCorners = fc;
    int okd = csr_alloc(s, &lv->vertCorners, nv, r->fstart[nv], &st, &ix); /* the dual's rings are scratch */
    if (okd) {
      memcpy(st, r->fstart, ((size_t)nv + 1) * sizeof *st);
      for (uint32_t i = 0; i < r->fstart[nv]; i++) ix[i] = slot[r->corner[i]];
    }
    uint32_t nFaces = nf + ne + nv;
    uint64_t entries = (uint64_t)nh + 4 * (uint64_t)ne + r->fstart[nv];
    okd = okd && csr_alloc(s, &lv->fineFaces, nFaces, entries, &st, &ix);
    if (!okd) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    uint32_t q = 0, pos = 0;
    for (uint32_t f = 0; f < nf; f++) {
      st[q++] = pos;
      for (uint32_t kk = c->fs[f]; kk < c->fs[f + 1]; kk++) ix[pos++] = slot[kk];
    }
    for (uint32_t e = 0; e < ne; e++) {
      /* k1 holds a->b at corner he1 (a's corner); k2 holds b->a at corner he2 (b's corner) */
      uint32_t he1 = c->edgeHe[2 * e], he2 = c->edgeHe[2 * e + 1];
      st[q++] = pos;
      ix[pos++] = slot[next_corner(c, he2)]; /* (a, k2) */
      ix[pos++] = slot[he2];                 /* (b, k2) */
      ix[pos++] = slot[next_corner(c, he1)]; /* (b, k1) */
      ix[pos++] = slot[he1];                 /* (a, k1) */
    }
    /* V-faces in order of their vertex's first corner, so that the face order (and with it every
     * finer numbering) does not depend on how the coarse vertices are labelled */
    for (uint32_t kk = 0; kk < nh; kk++) {
      uint32_t v = c->fi[kk];
      if (r->corner[r->fstart[v]] != kk) continue;
      st[q++] = pos;
      for (uint32_t i = r->fstart[v]; i < r->fstart[v + 1]; i++) ix[pos++] = slot[r->corner[i]];
    }
    st[q] = pos;
  }
  return MESH_OK;
}

/* Vertex counts of every level from the base counts, before anything is allocated. */
static int predict_counts(mesh_Hier *h, uint32_t nv, uint32_t ne, uint32_t nf, uint32_t nh,
                          uint64_t maxVertices, mesh_Err *err) {
  uint64_t V = nv, E = ne, F = nf, H = nh;
  h->nVerts[0] = nv;
  h->nFaces[0] = nf;
  for (int k = 0; k < h->levels; k++) {
    uint64_t V2, E2, F2, H2;
    if (h->topo == LIFT_TOPO_QUAD) { V2 = V + E + F; E2 = 2 * E + H; F2 = H; H2 = 4 * H; }
    else if (h->topo == LIFT_TOPO_TRI) { V2 = V + E; E2 = 2 * E + 3 * F; F2 = 4 * F; H2 = 4 * H; }
    else { V2 = H; E2 = 2 * H; F2 = F + E + V; H2 = 2 * H + 4 * E; }
    V = V2; E = E2; F = F2; H = H2;
    if (V > maxVertices || V > MESH_MAX_VERTICES || H > UINT32_MAX / 4)
      return mesh_fail(err, MESH_ERR_LIMIT, "level %u would have more vertices than the limit (%u)",
                  (unsigned)(k + 1), (unsigned)(maxVertices < MESH_MAX_VERTICES ? maxVertices : MESH_MAX_VERTICES));
    h->nVerts[k + 1] = (uint32_t)V;
    h->nFaces[k + 1] = (uint32_t)F;
  }
  return MESH_OK;
}

const lift_Csr *mesh_hierFaces(const mesh_Hier *h, int k) {
  if (!h || k < 0 || k > h->levels) return NULL;
  return k == 0 ? &h->baseFaces : &h->lev[k - 1].fineFaces;
}

int mesh_hierTakeFaces(mesh_Hier *h, uint32_t **start, uint32_t **idx) {
  const lift_Csr *f = mesh_hierFaces(h, h ? h->levels : 0);
  hier_Store *s = h ? h->priv : NULL;
  if (!f || !s) return -1;
  size_t is = s->count, ii = s->count;
  for (size_t i = 0; i < s->count; i++) {
    if (s->blocks[i].p == f->start) is = i;
    if (s->blocks[i].p == f->idx) ii = i;
  }
  if (is == s->count || ii == s->count || is == ii) return -1;
  *start = s->blocks[is].p;
  *idx = s->blocks[ii].p;
  s->blocks[is].p = s->blocks[ii].p = NULL; /* nothing to free in store_free */
  return 0;
}

void mesh_freeHier(mesh_Hier *h) {
  if (!h) return;
  store_free(h->priv);
  memset(h, 0, sizeof *h);
}

int mesh_buildHier(mesh_Hier *h, lift_Topology topo, int levels, uint32_t nv, uint32_t nf,
                   const uint32_t *faceStart, const uint32_t *faceIdx, uint64_t maxVertices, mesh_Err *err) {
  return mesh_buildHierExpect(h, topo, levels, nv, nf, faceStart, faceIdx, maxVertices, NULL, NULL, NULL, err);
}

int mesh_buildHierExpect(mesh_Hier *h, lift_Topology topo, int levels, uint32_t nv, uint32_t nf,
                         const uint32_t *faceStart, const uint32_t *faceIdx, uint64_t maxVertices,
                         const uint32_t *expectVerts, const uint32_t *expectFaces, lift_Pool *pool, mesh_Err *err) {
  if (!h) return mesh_fail(err, MESH_ERR_PARAM, "no hierarchy given");
  memset(h, 0, sizeof *h);
  if (topo != LIFT_TOPO_QUAD && topo != LIFT_TOPO_TRI && topo != LIFT_TOPO_DUAL)
    return mesh_fail(err, MESH_ERR_PARAM, "unknown topology %d", (int)topo);
  if (levels < 0 || levels > MESH_MAX_LEVELS)
    return mesh_fail(err, MESH_ERR_PARAM, "level count %u outside 0..%u", (unsigned)levels, MESH_MAX_LEVELS);
  if (!faceStart || (!faceIdx && nf) || nv == 0 || nf == 0)
    return mesh_fail(err, MESH_ERR_PARAM, "empty base mesh (%u vertices, %u faces)", nv, nf);
  if (nv > MESH_MAX_VERTICES || faceStart[0] != 0)
    return mesh_fail(err, MESH_ERR_LIMIT, "base mesh too large or malformed (%u vertices)", nv);
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t a = faceStart[f], b = faceStart[f + 1];
    if (b < a || b - a < 3 || b - a > MESH_MAX_FACE_DEGREE)
      return mesh_fail(err, MESH_ERR_INVALID, "face %u has %u corners", f, b >= a ? b - a : 0);
    if (topo == LIFT_TOPO_TRI && b - a != 3)
      return mesh_fail(err, MESH_ERR_INVALID, "face %u has %u corners; the triangle topology needs triangles", f, b - a);
    for (uint32_t i = a; i < b; i++) {
      if (faceIdx[i] >= nv) return mesh_fail(err, MESH_ERR_INVALID, "face %u: vertex index %u out of range", f, faceIdx[i]);
      for (uint32_t j = a; j < i; j++)
        if (faceIdx[j] == faceIdx[i]) return mesh_fail(err, MESH_ERR_INVALID, "face %u repeats vertex %u", f, faceIdx[i]);
    }
  }
  if ((uint64_t)faceStart[nf] > UINT32_MAX / 4)
    return mesh_fail(err, MESH_ERR_LIMIT, "base mesh too large (%u corners)", faceStart[nf]);

  hier_Store *s = store_new(pool);
  if (!s) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  h->priv = s;
  h->topo = topo;
  h->levels = levels;

  uint32_t *bs, *bi;
  int rc = MESH_OK;
  if (!csr_alloc(s, &h->baseFaces, nf, faceStart[nf], &bs, &bi)) goto fail_mem;
  memcpy(bs, faceStart, ((size_t)nf + 1) * sizeof *bs);
  memcpy(bi, faceIdx, (size_t)faceStart[nf] * sizeof *bi);

  /* Edges and corner tables of each coarse mesh are scratch: they live in a temporary store, kept through the
   * next step (which derives its edges and rings from them) and then freed (so are the dual's rings; the primal
   * levels keep theirs). Only the base is hashed and walked (build_edges, build_rings: they validate it); the
   * refined levels' edges and rings follow from the previous level's (split_edges and split_rings, dual_edges). */
  hier_Coarse c = {nv, nf, faceStart[nf], bs, bi, 0, NULL, NULL, NULL, NULL, 0}, pc = c;
  hier_Rings pr = {NULL, NULL, NULL, NULL, NULL, NULL, NULL};
  hier_Store *ptmp = NULL; /* pc's scratch, pr's corners */
  for (int k = 0; k < levels || k == 0; k++) {
    hier_Store *tmp = store_new(pool);
    if (!tmp) { store_free(ptmp); goto fail_mem; }
    /* the primal levels keep their rings as vertex tables (and edge ends): build them in the hierarchy's store */
    int split = k > 0 && topo != LIFT_TOPO_DUAL, keepRings = k < levels && topo != LIFT_TOPO_DUAL;
    hier_Rings r;
    memset(&r, 0, sizeof r);
    if (split) rc = split_edges(&c, &pc, topo, tmp, err);
    else if (k > 0) rc = dual_edges(&c, &pc, &pr, h->lev[k - 1].faceCorners.idx, tmp, &r, err); /* and rings */
    else rc = build_edges(&c, tmp, err);
    if (k == 0 && rc >= 0) {
      if (topo == LIFT_TOPO_DUAL)
        for (uint32_t e = 0; e < c.ne && rc >= 0; e++)
          if (c.edgeHe[2 * e + 1] == LIFT_NONE)
            rc = mesh_fail(err, MESH_ERR_INVALID, "edge (%u,%u) is on a boundary; the dual topology needs a closed mesh",
                      c.edgeV[2 * e], c.edgeV[2 * e + 1]);
      if (rc >= 0) rc = predict_counts(h, nv, c.ne, nf, c.nh, maxVertices ? maxVertices : UINT64_MAX, err);
      for (int j = 0; rc >= 0 && expectVerts && expectFaces && j <= levels; j++)
        if (h->nVerts[j] != expectVerts[j] || h->nFaces[j] != expectFaces[j])
          rc = mesh_fail(err, MESH_ERR_INVALID, "level %d would have %u vertices and %u faces, not %u and %u", j,
                         h->nVerts[j], h->nFaces[j], expectVerts[j], expectFaces[j]);
    }
    uint32_t edgeBase = keepRings ? c.nv : 0, faceBase = keepRings && topo == LIFT_TOPO_QUAD ? c.nv + c.ne : 0;
    if (rc >= 0 && split) rc = split_rings(&c, &pc, &pr, topo, tmp, s, &r, err);
    else if (rc >= 0 && k == 0) rc = build_rings(&c, tmp, keepRings ? s : tmp, edgeBase, faceBase, &r, err); /* validates the base */
    store_free(ptmp); /* pc and pr are done with: free them before the level's tables take their place */
    ptmp = NULL;
    if (rc >= 0 && k < levels) rc = build_level(h, k, &c, &r, s, err);
    ptmp = tmp;
    if (rc < 0) { store_free(ptmp); goto fail_rc; }
    if (k == levels) break;
    const lift_Level *lv = &h->lev[k];
    uint32_t deg = topo == LIFT_TOPO_QUAD ? 4 : topo == LIFT_TOPO_TRI ? 3 : 0; /* every fine face */
    hier_Coarse nc = {lv->nFine, lv->fineFaces.rows, lv->fineFaces.start[lv->fineFaces.rows],
                      lv->fineFaces.start, lv->fineFaces.idx, 0, NULL, NULL, NULL, NULL, deg};
    pc = c;
    pr = r;
    c = nc;
  }
  store_free(ptmp);
  return MESH_OK;

fail_mem:
  rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
fail_rc:
  mesh_freeHier(h);
  return rc;
}
