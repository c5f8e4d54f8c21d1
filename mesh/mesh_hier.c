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

/* Every array of a hierarchy is one allocation recorded here, so mesh_freeHier frees them all. */
typedef struct {
  void **blocks;
  size_t count, cap;
} hier_Store;

static void *store_get(hier_Store *s, size_t n, size_t size, int zero) {
  if (s->count == s->cap) {
    size_t cap = s->cap ? 2 * s->cap : 64;
    void **b = realloc(s->blocks, cap * sizeof *b);
    if (!b) return NULL;
    s->blocks = b;
    s->cap = cap;
  }
  if (n == 0) n = 1;
  void *p = zero ? calloc(n, size) : size && n > SIZE_MAX / size ? NULL : malloc(n * size);
  if (p) s->blocks[s->count++] = p;
  return p;
}
/* Uninitialised: for arrays that are written in full before they are read (most of them). */
static void *store_alloc(hier_Store *s, size_t n, size_t size) { return store_get(s, n, size, 0); }
static void *store_zalloc(hier_Store *s, size_t n, size_t size) { return store_get(s, n, size, 1); }

static void store_free(hier_Store *s) {
  if (!s) return;
  for (size_t i = 0; i < s->count; i++) free(s->blocks[i]);
  free(s->blocks);
  free(s);
}


/* The coarse mesh of one step plus everything derived from it while building the step. */
typedef struct {
  uint32_t nv, nf, nh;      /* vertices, faces, corners (= half-edges)                    */
  const uint32_t *fs, *fi;  /* face CSR                                                   */
  uint32_t ne;
  uint32_t *cornerFace;     /* nh: face of each corner                                     */
  uint32_t *cornerEdge;     /* nh: edge of the half-edge leaving each corner               */
  uint32_t *edgeV;          /* 2*ne: (a, b) as first met                                   */
  uint32_t *edgeHe;         /* 2*ne: corner of a->b, corner of b->a (LIFT_NONE: boundary)  */
  uint32_t deg;             /* 4 or 3 when every face has that degree (split meshes), else 0 */
  const uint32_t *twin;     /* nh: the other half-edge's corner, when known (split meshes)  */
} hier_Coarse;

/* Corners of face f are fs[f] .. fs[f+1]-1; split meshes (deg 4 or 3) need no lookup. */
static inline uint32_t next_corner(const hier_Coarse *c, uint32_t k) {
  if (c->deg == 4) return (k & ~3u) | ((k + 1) & 3u);
  if (c->deg == 3) return k % 3 == 2 ? k - 2 : k + 1;
  uint32_t f = c->cornerFace[k];
  return k + 1 < c->fs[f + 1] ? k + 1 : c->fs[f];
}
static inline uint32_t prev_corner(const hier_Coarse *c, uint32_t k) {
  if (c->deg == 4) return (k & ~3u) | ((k - 1) & 3u);
  if (c->deg == 3) return k % 3 == 0 ? k + 2 : k - 1;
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

/* Twins of the corners of the fine mesh of a quad or triangle split of c, from c's twins (the fine faces'
 * layout is fixed, see the header comment), so the next level's edges need no hashing. NULL: no memory. */
static uint32_t *fine_twins(const hier_Coarse *c, lift_Topology topo) {
  uint32_t nh = c->nh, *t = malloc(4 * (size_t)nh * sizeof *t + 1);
  if (!t) return NULL;
  if (topo == LIFT_TOPO_QUAD) { /* fine face kk = (c_kk, e_kk, f, e_prev(kk)), corners 4kk .. 4kk+3 */
    for (uint32_t kk = 0; kk < nh; kk++) {
      uint32_t ct = twin_corner(c, kk), cp = twin_corner(c, prev_corner(c, kk)), *o = t + 4 * (size_t)kk;
      o[0] = ct == LIFT_NONE ? LIFT_NONE : 4 * next_corner(c, ct) + 3; /* c_kk -> e_kk */
      o[1] = 4 * next_corner(c, kk) + 2;                              /* e_kk -> f    */
      o[2] = 4 * prev_corner(c, kk) + 1;                              /* f -> e_prev  */
      o[3] = cp == LIFT_NONE ? LIFT_NONE : 4 * cp;                    /* e_prev -> c  */
    }
  } else { /* triangle f: fine face 4f+i = (x_i, e_i, e_(i-1)) for i < 3, 4f+3 = (e_0, e_1, e_2) */
    for (uint32_t f = 0; f < c->nf; f++)
      for (uint32_t i = 0; i < 3; i++) {
        uint32_t ct = twin_corner(c, 3 * f + i), cp = twin_corner(c, 3 * f + (i + 2) % 3), *o = t + 12 * (size_t)f;
        /* x_i -> e_i: in the face across e_i, the fine face of x_i holds e_i -> x_i at its third corner */
        o[3 * i] = ct == LIFT_NONE ? LIFT_NONE : 12 * (ct / 3) + 3 * ((ct % 3 + 1) % 3) + 2;
        o[3 * i + 1] = 12 * f + 9 + (i + 2) % 3;                            /* e_i -> e_(i-1)  */
        o[3 * i + 2] = cp == LIFT_NONE ? LIFT_NONE : 12 * (cp / 3) + 3 * (cp % 3); /* e_(i-1) -> x_i */
        o[9 + i] = 12 * f + 3 * ((i + 1) % 3) + 1;                          /* e_i -> e_(i+1)  */
      }
  }
  return t;
}

/* build_edges for a mesh whose corner twins are known (a split of a valid mesh: nothing to validate). The
 * numbering is the same: an edge is first met at the smaller corner of its two half-edges. */
static int edges_from_twins(hier_Coarse *c, hier_Store *s, const uint32_t *twin, mesh_Err *err) {
  uint32_t nh = c->nh, ne = 0;
  c->cornerFace = store_alloc(s, nh, sizeof(uint32_t));
  c->cornerEdge = store_alloc(s, nh, sizeof(uint32_t));
  c->edgeV = store_alloc(s, 2 * (size_t)nh, sizeof(uint32_t));
  c->edgeHe = store_alloc(s, 2 * (size_t)nh, sizeof(uint32_t));
  if (!c->cornerFace || !c->cornerEdge || !c->edgeV || !c->edgeHe)
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory building edges");
  for (uint32_t f = 0; f < c->nf; f++)
    for (uint32_t k = c->fs[f]; k < c->fs[f + 1]; k++) c->cornerFace[k] = f;
  for (uint32_t k = 0; k < nh; k++) {
    uint32_t t = twin[k];
    if (t != LIFT_NONE && t < k) {
      c->cornerEdge[k] = c->cornerEdge[t];
      continue;
    }
    c->edgeV[2 * ne] = c->fi[k];
    c->edgeV[2 * ne + 1] = c->fi[next_corner(c, k)];
    c->edgeHe[2 * ne] = k;
    c->edgeHe[2 * ne + 1] = t;
    c->cornerEdge[k] = ne++;
  }
  c->ne = ne;
  return MESH_OK;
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
      r->face[nf] = faceBase + c->cornerFace[k];
      r->corner[nf++] = k;
      uint32_t kp = prev_corner(c, k), ep = c->cornerEdge[kp];
      /* the face across edge (p, v) holds v -> p; that half-edge's corner is v's corner there */
      uint32_t other = c->twin ? c->twin[kp] : c->edgeHe[2 * ep] == kp ? c->edgeHe[2 * ep + 1] : c->edgeHe[2 * ep];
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
      efc[2 * e] = nv + ne + c->cornerFace[c->edgeHe[2 * e]];
      uint32_t o = c->edgeHe[2 * e + 1];
      efc[2 * e + 1] = o == LIFT_NONE ? LIFT_NONE : nv + ne + c->cornerFace[o];
    }
    lv->edgeFaces = efc;
    lv->nFine = nv + ne + nf;
    if (!csr_alloc(s, &lv->fineFaces, nh, 4 * (uint64_t)nh, &st, &ix))
      return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    for (uint32_t q = 0; q <= nh; q++) st[q] = 4 * q;
    for (uint32_t kk = 0; kk < nh; kk++) {
      uint32_t *o = ix + 4 * (size_t)kk;
      o[0] = c->fi[kk];
      o[1] = nv + c->cornerEdge[kk];
      o[2] = nv + ne + c->cornerFace[kk];
      o[3] = nv + c->cornerEdge[prev_corner(c, kk)];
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
    if (s->blocks[i] == f->start) is = i;
    if (s->blocks[i] == f->idx) ii = i;
  }
  if (is == s->count || ii == s->count || is == ii) return -1;
  *start = s->blocks[is];
  *idx = s->blocks[ii];
  s->blocks[is] = s->blocks[ii] = NULL; /* free(NULL) in store_free */
  return 0;
}

void mesh_freeHier(mesh_Hier *h) {
  if (!h) return;
  store_free(h->priv);
  memset(h, 0, sizeof *h);
}

int mesh_buildHier(mesh_Hier *h, lift_Topology topo, int levels, uint32_t nv, uint32_t nf,
                   const uint32_t *faceStart, const uint32_t *faceIdx, uint64_t maxVertices, mesh_Err *err) {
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

  hier_Store *s = calloc(1, sizeof *s);
  if (!s) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  h->priv = s;
  h->topo = topo;
  h->levels = levels;

  uint32_t *bs, *bi;
  int rc = MESH_OK;
  if (!csr_alloc(s, &h->baseFaces, nf, faceStart[nf], &bs, &bi)) goto fail_mem;
  memcpy(bs, faceStart, ((size_t)nf + 1) * sizeof *bs);
  memcpy(bi, faceIdx, (size_t)faceStart[nf] * sizeof *bi);

  /* Edges and corner tables of each coarse mesh are scratch: they live in a temporary store, freed per level
   * (so are the dual's rings; the primal levels keep theirs). From level 1 on, the edges come from corner
   * twins derived from the previous step (fine_twins) instead of hashing. */
  hier_Coarse c = {nv, nf, faceStart[nf], bs, bi, 0, NULL, NULL, NULL, NULL, 0, NULL};
  uint32_t *twin = NULL; /* corner twins of c when it is a quad or triangle split (levels >= 1) */
  for (int k = 0; k < levels || k == 0; k++) {
    hier_Store *tmp = calloc(1, sizeof *tmp);
    if (!tmp) { free(twin); goto fail_mem; }
    rc = twin ? edges_from_twins(&c, tmp, twin, err) : build_edges(&c, tmp, err);
    c.twin = twin;
    if (rc < 0) { store_free(tmp); free(twin); goto fail_rc; }
    if (k == 0) {
      if (topo == LIFT_TOPO_DUAL)
        for (uint32_t e = 0; e < c.ne && rc >= 0; e++)
          if (c.edgeHe[2 * e + 1] == LIFT_NONE)
            rc = mesh_fail(err, MESH_ERR_INVALID, "edge (%u,%u) is on a boundary; the dual topology needs a closed mesh",
                      c.edgeV[2 * e], c.edgeV[2 * e + 1]);
      if (rc >= 0) rc = predict_counts(h, nv, c.ne, nf, c.nh, maxVertices ? maxVertices : UINT64_MAX, err);
    }
    hier_Rings r;
    memset(&r, 0, sizeof r);
    /* the primal levels keep their rings as vertex tables: build them in the hierarchy's store */
    int keepRings = k < levels && topo != LIFT_TOPO_DUAL;
    uint32_t edgeBase = keepRings ? c.nv : 0, faceBase = keepRings && topo == LIFT_TOPO_QUAD ? c.nv + c.ne : 0;
    if (rc >= 0) rc = build_rings(&c, tmp, keepRings ? s : tmp, edgeBase, faceBase, &r, err); /* also validates the base */
    if (rc >= 0 && k < levels) rc = build_level(h, k, &c, &r, s, err);
    uint32_t *nextTwin = NULL;
    if (rc >= 0 && k + 1 < levels && topo != LIFT_TOPO_DUAL && !(nextTwin = fine_twins(&c, topo)))
      rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    store_free(tmp);
    free(twin);
    twin = nextTwin;
    if (rc < 0) goto fail_rc;
    if (k == levels) break;
    const lift_Level *lv = &h->lev[k];
    uint32_t deg = topo == LIFT_TOPO_QUAD ? 4 : topo == LIFT_TOPO_TRI ? 3 : 0; /* every fine face */
    hier_Coarse nc = {lv->nFine, lv->fineFaces.rows, lv->fineFaces.start[lv->fineFaces.rows],
                      lv->fineFaces.start, lv->fineFaces.idx, 0, NULL, NULL, NULL, NULL, deg, NULL};
    c = nc;
  }
  return MESH_OK;

fail_mem:
  rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
fail_rc:
  mesh_freeHier(h);
  return rc;
}
