/* t_detect.c -- subdivision-connectivity detection: refine base meshes with mesh_buildHier, shuffle
 * vertices/faces and rotate face corner lists, detect, and check that the answer reproduces the input
 * exactly; negative cases (flipped face, merged vertices, edge flips, real irregular meshes).
 * Usage: t_detect [--large]   (--large also times detection on >= 1M-vertex meshes) */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mesh_hier.h"
#include "t_gen.h"
#include "test.h"

static const char *topoName(int t) { return t == LIFT_TOPO_QUAD ? "quad" : t == LIFT_TOPO_TRI ? "tri" : "dual"; }

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The finest level of base refined L times (connectivity only). */
static int refine(mesh_Mesh *out, const mesh_Mesh *base, int topo, int L) {
  mesh_Hier h;
  mesh_Err e;
  memset(out, 0, sizeof *out);
  if (mesh_buildHier(&h, (lift_Topology)topo, L, base->nv, base->nf, base->faceStart, base->faceIdx, 0, &e)) {
    fprintf(stderr, "refine: %s\n", e.msg);
    return -1;
  }
  const lift_Csr *F = mesh_hierFaces(&h, L);
  out->nv = h.nVerts[L];
  out->nf = F->rows;
  out->faceStart = malloc(((size_t)F->rows + 1) * sizeof *out->faceStart);
  out->faceIdx = malloc(((size_t)F->start[F->rows] + 1) * sizeof *out->faceIdx);
  if (!out->faceStart || !out->faceIdx) { mesh_freeHier(&h); mesh_free(out); return -1; }
  memcpy(out->faceStart, F->start, ((size_t)F->rows + 1) * sizeof *out->faceStart);
  memcpy(out->faceIdx, F->idx, (size_t)F->start[F->rows] * sizeof *out->faceIdx);
  mesh_freeHier(&h);
  return 0;
}

static void permute(uint32_t *p, uint32_t n, unsigned long long *s) {
  for (uint32_t i = 0; i < n; i++) p[i] = i;
  for (uint32_t i = n; i > 1; i--) {
    uint32_t j = (uint32_t)(t_rand(s) % i), t = p[i - 1];
    p[i - 1] = p[j];
    p[j] = t;
  }
}

/* Random vertex and face order, each face's corner list rotated; *vpOut (if given) receives the new
 * index of every old vertex (caller frees). */
static int shuffleMap(mesh_Mesh *out, const mesh_Mesh *in, unsigned long long seed, uint32_t **vpOut) {
  uint32_t *vp = malloc(((size_t)in->nv + 1) * sizeof *vp), *fp = malloc(((size_t)in->nf + 1) * sizeof *fp);
  memset(out, 0, sizeof *out);
  out->nv = in->nv;
  out->nf = in->nf;
  out->faceStart = malloc(((size_t)in->nf + 1) * sizeof *out->faceStart);
  out->faceIdx = malloc(((size_t)in->faceStart[in->nf] + 1) * sizeof *out->faceIdx);
  if (!vp || !fp || !out->faceStart || !out->faceIdx) { free(vp); free(fp); mesh_free(out); return -1; }
  permute(vp, in->nv, &seed);
  permute(fp, in->nf, &seed);
  uint32_t pos = 0;
  out->faceStart[0] = 0;
  for (uint32_t j = 0; j < in->nf; j++) {
    uint32_t f = fp[j], b = in->faceStart[f], n = in->faceStart[f + 1] - b, r = (uint32_t)(t_rand(&seed) % n);
    for (uint32_t i = 0; i < n; i++) out->faceIdx[pos++] = vp[in->faceIdx[b + (i + r) % n]];
    out->faceStart[j + 1] = pos;
  }
  if (vpOut) *vpOut = vp;
  else free(vp);
  free(fp);
  return 0;
}
static int shuffle(mesh_Mesh *out, const mesh_Mesh *in, unsigned long long seed) { return shuffleMap(out, in, seed, NULL); }

/* Exact isomorphism of the detected base with the original (quad, tri): base vertex v of the original
 * is fine vertex v (prefix property), input vertex vp[v]; its slot must be a detected base vertex and
 * every original face must map onto a detected base face, rotation allowed. */
static int isoBase(const mesh_Detect *d, const mesh_Mesh *base, const uint32_t *vp) {
  if (d->baseNv != base->nv || d->baseNf != base->nf) return 0;
  uint8_t *used = calloc((size_t)d->baseNf + 1, 1);
  int ok = used != NULL;
  for (uint32_t f = 0; ok && f < base->nf; f++) {
    uint32_t b = base->faceStart[f], n = base->faceStart[f + 1] - b, found = 0;
    for (uint32_t g = 0; g < d->baseNf && !found; g++) {
      uint32_t gb = d->baseFaceStart[g];
      if (used[g] || d->baseFaceStart[g + 1] - gb != n) continue;
      for (uint32_t r = 0; r < n && !found; r++) {
        uint32_t i = 0;
        while (i < n && d->baseFaceIdx[gb + (r + i) % n] == d->vertSlot[vp[base->faceIdx[b + i]]]) i++;
        if (i == n) { found = 1; used[g] = 1; }
      }
    }
    ok = found;
  }
  free(used);
  return ok;
}

/* The base faces of a levels > 0 answer come in traversal order (mesh_hier.h): a face either shares no vertex
 * with the faces before it (it starts a component) or its corners 0, 1 are an edge of an earlier face. */
static int traversalOrder(const mesh_Detect *d) {
  const uint32_t *fs = d->baseFaceStart, *fi = d->baseFaceIdx;
  uint8_t *seen = calloc((size_t)d->baseNv + 1, 1);
  int ok = seen != NULL;
  for (uint32_t f = 0; ok && f < d->baseNf; f++) {
    int shares = 0, edge = 0;
    for (uint32_t k = fs[f]; k < fs[f + 1]; k++) shares |= seen[fi[k]];
    for (uint32_t g = 0; shares && !edge && g < f; g++) /* earlier face with half-edge corner1 -> corner0 */
      for (uint32_t k = fs[g]; k < fs[g + 1] && !edge; k++)
        edge = fi[k] == fi[fs[f] + 1] && fi[k + 1 < fs[g + 1] ? k + 1 : fs[g]] == fi[fs[f]];
    ok = !shares || edge;
    for (uint32_t k = fs[f]; k < fs[f + 1]; k++) seen[fi[k]] = 1;
  }
  free(seen);
  return ok;
}

/* The answer must reproduce the input exactly: rebuild from the detected base, then every input face
 * mapped through vertSlot is fine face faceSlot[j] rotated by faceRot[j]; both maps are bijections. */
static int verifyDetect(const mesh_Mesh *m, const mesh_Detect *d) {
  mesh_Hier h;
  mesh_Err e;
  int ok = 1;
  if (d->levels < 0 || d->levels > MESH_MAX_LEVELS || !d->vertSlot || !d->faceSlot || !d->faceRot) return 0;
  for (uint32_t i = 0; i < d->baseFaceStart[d->baseNf]; i++)
    if (d->baseFaceIdx[i] >= d->baseNv) return 0;
  if (d->levels > 0 && !traversalOrder(d)) {
    fprintf(stderr, "verify: base faces not in traversal order\n");
    return 0;
  }
  /* a 0-level answer is the input itself, under a topology it can be built under */
  if (mesh_buildHier(&h, d->topo, d->levels, d->baseNv, d->baseNf, d->baseFaceStart, d->baseFaceIdx, 0, &e)) {
    fprintf(stderr, "verify: rebuild failed: %s\n", e.msg);
    return 0;
  }
  const lift_Csr *F = mesh_hierFaces(&h, d->levels);
  uint8_t *vu = calloc((size_t)m->nv + 1, 1), *fu = calloc((size_t)m->nf + 1, 1);
  if (!vu || !fu || h.nVerts[d->levels] != m->nv || F->rows != m->nf) ok = 0;
  for (uint32_t v = 0; ok && v < m->nv; v++) {
    if (d->vertSlot[v] >= m->nv || vu[d->vertSlot[v]]) ok = 0;
    else vu[d->vertSlot[v]] = 1;
  }
  for (uint32_t j = 0; ok && j < m->nf; j++) {
    uint32_t s = d->faceSlot[j], b = m->faceStart[j], n = m->faceStart[j + 1] - b;
    if (s >= F->rows || fu[s] || F->start[s + 1] - F->start[s] != n || d->faceRot[j] >= n) { ok = 0; break; }
    fu[s] = 1;
    for (uint32_t i = 0; i < n; i++)
      if (F->idx[F->start[s] + (d->faceRot[j] + i) % n] != d->vertSlot[m->faceIdx[b + i]]) { ok = 0; break; }
  }
  free(vu); free(fu);
  mesh_freeHier(&h);
  return ok;
}

static int sameDetect(const mesh_Detect *a, const mesh_Detect *b, const mesh_Mesh *m) {
  if (a->topo != b->topo || a->levels != b->levels || a->baseNv != b->baseNv || a->baseNf != b->baseNf) return 0;
  if (memcmp(a->baseFaceStart, b->baseFaceStart, ((size_t)a->baseNf + 1) * sizeof(uint32_t))) return 0;
  if (memcmp(a->baseFaceIdx, b->baseFaceIdx, (size_t)a->baseFaceStart[a->baseNf] * sizeof(uint32_t))) return 0;
  if (memcmp(a->vertSlot, b->vertSlot, (size_t)m->nv * sizeof(uint32_t))) return 0;
  if (memcmp(a->faceSlot, b->faceSlot, (size_t)m->nf * sizeof(uint32_t))) return 0;
  return memcmp(a->faceRot, b->faceRot, m->nf) == 0;
}

/* Same counts and face-degree histogram as the original base (the exact match is verifyDetect), or,
 * for a closed base under quad split or Doo-Sabin, as its dual: refine(M) and refine(dual M) are the
 * same mesh, so either is a correct answer. */
static int sameShape(const mesh_Detect *d, const mesh_Mesh *base, int dualOk) {
  uint32_t ha[MESH_MAX_FACE_DEGREE + 1] = {0}, hb[MESH_MAX_FACE_DEGREE + 1] = {0};
  uint32_t *val = calloc((size_t)base->nv + 1, sizeof *val);
  int same = 1, dual = dualOk && d->baseNv == base->nf && d->baseNf == base->nv && val;
  if (d->baseNv != base->nv || d->baseNf != base->nf) same = 0;
  for (uint32_t f = 0; f < d->baseNf; f++) ha[d->baseFaceStart[f + 1] - d->baseFaceStart[f]]++;
  for (uint32_t f = 0; f < base->nf; f++) hb[base->faceStart[f + 1] - base->faceStart[f]]++;
  same = same && memcmp(ha, hb, sizeof ha) == 0;
  if (dual) { /* dual face degrees = vertex valences (face counts of a closed mesh) */
    memset(hb, 0, sizeof hb);
    for (uint32_t i = 0; i < base->faceStart[base->nf]; i++) val[base->faceIdx[i]]++;
    for (uint32_t v = 0; v < base->nv && dual; v++)
      if (val[v] > MESH_MAX_FACE_DEGREE) dual = 0; else hb[val[v]]++;
    dual = dual && memcmp(ha, hb, sizeof ha) == 0;
  }
  free(val);
  return same || dual;
}

typedef struct {
  const char *name;
  int (*gen)(mesh_Mesh *);
  int tri;     /* triangulate before use */
  int closed;
  int maxL;    /* levels to test: 1..maxL */
  int regular; /* all-regular torus: several cosets give equally valid (same-shape) bases */
} Base;

static int genPrism5(mesh_Mesh *m) { return tg_prism(m, 5); }
static int genPrism7(mesh_Mesh *m) { return tg_prism(m, 7); }
static int genGrid(mesh_Mesh *m) { return tg_grid(m, 3, 5); }
static int genTorus(mesh_Mesh *m) { return tg_torus(m, 3, 5); }
static int genPentagon(mesh_Mesh *m) {
  static const int32_t p[] = {0, 0, 0, 2, 0, 0, 3, 2, 0, 1, 3, 0, -1, 2, 0};
  static const uint32_t d[] = {5}, f[] = {0, 1, 2, 3, 4};
  return tg_fromTables(m, 5, p, 1, d, f);
}

/* Bases whose refinements have exactly the tested number of levels (none is itself a refinement). */
static const Base k_quadBases[] = {
  {"cube", tg_cube, 0, 1, 6, 0},         {"tetrahedron", tg_tetra, 0, 1, 6, 0},  {"prism5", genPrism5, 0, 1, 5, 0},
  {"prism7", genPrism7, 0, 1, 4, 0},     {"grid3x5", genGrid, 0, 0, 5, 0},       {"torus3x5", genTorus, 0, 1, 4, 1},
  {"voxel ring", tg_voxelRing, 0, 1, 4, 0}, {"genus2", tg_genus2, 0, 1, 4, 0},  {"pentagon", genPentagon, 0, 0, 6, 0},
};
static const Base k_triBases[] = {
  {"tetrahedron", tg_tetra, 0, 1, 6, 0}, {"octahedron", tg_octa, 0, 1, 6, 0},   {"icosahedron", tg_icosa, 0, 1, 5, 0},
  {"cube/tri", tg_cube, 1, 1, 5, 0},     {"grid3x5/tri", genGrid, 1, 0, 4, 0},   {"torus3x5/tri", genTorus, 1, 1, 4, 1},
  {"genus2/tri", tg_genus2, 1, 1, 3, 0}, {"pentagon/tri", genPentagon, 1, 0, 6, 0},
};
static const Base k_dualBases[] = {
  {"cube", tg_cube, 0, 1, 6, 0},        {"tetrahedron", tg_tetra, 0, 1, 6, 0},  {"prism5", genPrism5, 0, 1, 5, 0},
  {"torus3x5", genTorus, 0, 1, 4, 1},   {"voxel ring", tg_voxelRing, 0, 1, 4, 0}, {"genus2", tg_genus2, 0, 1, 4, 0},
  {"icosahedron", tg_icosa, 0, 1, 4, 0},
};

static int makeBase(mesh_Mesh *out, const Base *b) {
  mesh_Mesh t;
  memset(out, 0, sizeof *out);
  if (b->gen(&t)) return -1;
  if (!b->tri) { *out = t; return 0; }
  int r = tg_triangulate(out, &t);
  mesh_free(&t);
  return r;
}

static void roundTrips(t_Counts *tc, int topo, const Base *bases, size_t nb, unsigned long long *seed) {
  for (size_t i = 0; i < nb; i++) {
    mesh_Mesh base;
    if (makeBase(&base, &bases[i])) { CHECK(tc, 0); continue; }
    for (int L = 1; L <= bases[i].maxL; L++) {
      mesh_Mesh fine, sh;
      mesh_Detect d, d2;
      mesh_Err e;
      if (refine(&fine, &base, topo, L)) { CHECKF(tc, 0, "%s %s L=%d: refine failed", topoName(topo), bases[i].name, L); continue; }
      uint32_t *vp = NULL;
      CHECK(tc, shuffleMap(&sh, &fine, t_rand(seed), &vp) == 0);
      int r = mesh_detect(&d, &sh, topo, MESH_MAX_LEVELS, &e);
      CHECKF(tc, r == 0, "%s %s L=%d: detect returned %d: %s", topoName(topo), bases[i].name, L, r, e.msg);
      if (r == 0) {
        CHECKF(tc, d.levels == L && (int)d.topo == topo, "%s %s L=%d: found %d levels (%s)", topoName(topo),
               bases[i].name, L, d.levels, e.msg);
        CHECKF(tc, verifyDetect(&sh, &d), "%s %s L=%d: answer does not reproduce the input", topoName(topo), bases[i].name, L);
        /* dual: the designated corners depend on the base numbering, so compare shapes only */
        int iso = topo == LIFT_TOPO_DUAL || bases[i].regular ? sameShape(&d, &base, 0) : isoBase(&d, &base, vp);
        int dualOk = bases[i].closed && topo != LIFT_TOPO_TRI;
        CHECKF(tc, iso || (dualOk && sameShape(&d, &base, 1)), "%s %s L=%d: base differs (%u v %u f)",
               topoName(topo), bases[i].name, L, d.baseNv, d.baseNf);
        if (!iso) printf("note: %s %s L=%d: detected the dual base (%u v, %u f): same refinement\n", topoName(topo),
                         bases[i].name, L, d.baseNv, d.baseNf);
        CHECK(tc, e.msg[0] != 0);
        if (L <= 3) { /* determinism */
          int r2 = mesh_detect(&d2, &sh, topo, MESH_MAX_LEVELS, &e);
          CHECK(tc, r2 == 0 && sameDetect(&d, &d2, &sh));
          mesh_freeDetect(&d2);
        }
      }
      uint32_t bnv = d.baseNv, bnf = d.baseNf;
      mesh_freeDetect(&d);
      if (L == 2) { /* unshuffled input (the same base whatever the order), automatic topology */
        r = mesh_detect(&d, &fine, topo, MESH_MAX_LEVELS, &e);
        CHECK(tc, r == 0 && d.levels == L && verifyDetect(&fine, &d));
        CHECKF(tc, d.baseNv == bnv && d.baseNf == bnf, "%s %s: base depends on the input order", topoName(topo),
               bases[i].name);
        mesh_freeDetect(&d);
        r = mesh_detect(&d, &sh, 0, MESH_MAX_LEVELS, &e);
        CHECKF(tc, r == 0 && d.levels >= L && verifyDetect(&sh, &d), "%s %s: topo 0 gave %d levels", topoName(topo),
               bases[i].name, d.levels);
        if (topo != LIFT_TOPO_DUAL || bases[i].gen != genTorus) /* a DS torus is also a quad-split torus */
          CHECKF(tc, (int)d.topo == topo && d.levels == L, "%s %s: topo 0 found %s %d", topoName(topo), bases[i].name,
                 topoName(d.topo), d.levels);
        mesh_freeDetect(&d);
      }
      free(vp);
      mesh_free(&fine);
      mesh_free(&sh);
    }
    mesh_free(&base);
  }
}

/* Input faces and vertices of several meshes side by side. */
static int concat(mesh_Mesh *out, const mesh_Mesh *a, const mesh_Mesh *b) {
  memset(out, 0, sizeof *out);
  out->nv = a->nv + b->nv;
  out->nf = a->nf + b->nf;
  out->faceStart = malloc(((size_t)out->nf + 1) * sizeof *out->faceStart);
  out->faceIdx = malloc(((size_t)a->faceStart[a->nf] + b->faceStart[b->nf] + 1) * sizeof *out->faceIdx);
  if (!out->faceStart || !out->faceIdx) { mesh_free(out); return -1; }
  memcpy(out->faceStart, a->faceStart, ((size_t)a->nf + 1) * sizeof *a->faceStart);
  memcpy(out->faceIdx, a->faceIdx, (size_t)a->faceStart[a->nf] * sizeof *a->faceIdx);
  for (uint32_t f = 0; f < b->nf; f++) out->faceStart[a->nf + f + 1] = a->faceStart[a->nf] + b->faceStart[f + 1];
  for (uint32_t i = 0; i < b->faceStart[b->nf]; i++) out->faceIdx[a->faceStart[a->nf] + i] = a->nv + b->faceIdx[i];
  return 0;
}

static void testComponents(t_Counts *tc, unsigned long long *seed) {
  mesh_Mesh cube, tet, a, b, two, sh;
  mesh_Detect d;
  mesh_Err e;
  CHECK(tc, tg_cube(&cube) == 0 && tg_tetra(&tet) == 0);
  CHECK(tc, refine(&a, &cube, LIFT_TOPO_QUAD, 3) == 0 && refine(&b, &tet, LIFT_TOPO_QUAD, 2) == 0);
  CHECK(tc, concat(&two, &a, &b) == 0 && shuffle(&sh, &two, t_rand(seed)) == 0);
  CHECK(tc, mesh_detect(&d, &sh, LIFT_TOPO_QUAD, MESH_MAX_LEVELS, &e) == 0);
  CHECKF(tc, d.levels == 2 && verifyDetect(&sh, &d), "two components: %d levels (%s)", d.levels, e.msg);
  CHECKF(tc, strstr(e.msg, "component") != NULL, "msg: %s", e.msg);
  /* base: the cube refined once (26 v) next to the tetrahedron (4 v) */
  CHECK(tc, d.baseNv == 26 + 4 && d.baseNf == 24 + 4);
  mesh_freeDetect(&d);
  mesh_free(&sh); mesh_free(&two); mesh_free(&a); mesh_free(&b);
  /* same level count in both components, triangles */
  CHECK(tc, refine(&a, &tet, LIFT_TOPO_TRI, 3) == 0 && refine(&b, &tet, LIFT_TOPO_TRI, 3) == 0);
  CHECK(tc, concat(&two, &a, &b) == 0 && shuffle(&sh, &two, t_rand(seed)) == 0);
  CHECK(tc, mesh_detect(&d, &sh, 0, MESH_MAX_LEVELS, &e) == 0);
  CHECKF(tc, d.topo == LIFT_TOPO_TRI && d.levels == 3 && verifyDetect(&sh, &d) && d.baseNv == 8 && d.baseNf == 8,
         "two tetrahedra: %s %d levels", topoName(d.topo), d.levels);
  mesh_freeDetect(&d);
  mesh_free(&sh); mesh_free(&two); mesh_free(&a); mesh_free(&b);
  mesh_free(&cube); mesh_free(&tet);
}

static void testLimitsAndErrors(t_Counts *tc, unsigned long long *seed) {
  mesh_Mesh cube, fine, sh;
  mesh_Detect d;
  mesh_Err e;
  CHECK(tc, tg_cube(&cube) == 0 && refine(&fine, &cube, LIFT_TOPO_QUAD, 4) == 0);
  CHECK(tc, shuffle(&sh, &fine, t_rand(seed)) == 0);
  CHECK(tc, mesh_detect(&d, &sh, LIFT_TOPO_QUAD, 2, &e) == 0);
  CHECKF(tc, d.levels == 2 && verifyDetect(&sh, &d) && d.baseNv == 98, "maxLevels 2: %d levels, %u base vertices", d.levels, d.baseNv);
  CHECKF(tc, strstr(e.msg, "maximum") != NULL, "msg: %s", e.msg);
  mesh_freeDetect(&d);
  CHECK(tc, mesh_detect(&d, &sh, LIFT_TOPO_QUAD, 0, &e) == 0 && d.levels == 0 && verifyDetect(&sh, &d));
  mesh_freeDetect(&d);
  /* wrong topology: quads are not triangles, valence-3 corners are not dual */
  CHECK(tc, mesh_detect(&d, &sh, LIFT_TOPO_TRI, MESH_MAX_LEVELS, &e) == 0 && d.levels == 0 && verifyDetect(&sh, &d));
  CHECKF(tc, strstr(e.msg, "triangles") != NULL, "msg: %s", e.msg);
  CHECKF(tc, d.topo == LIFT_TOPO_QUAD, "quads asked as triangles: 0-level answer under topology %d", (int)d.topo);
  mesh_freeDetect(&d);
  CHECK(tc, mesh_detect(&d, &sh, LIFT_TOPO_DUAL, MESH_MAX_LEVELS, &e) == 0 && d.levels == 0 && verifyDetect(&sh, &d));
  CHECKF(tc, strstr(e.msg, "valence") != NULL, "msg: %s", e.msg);
  CHECKF(tc, d.topo == LIFT_TOPO_DUAL, "closed mesh asked as dual: 0-level answer under topology %d", (int)d.topo);
  mesh_freeDetect(&d);
  /* an open mesh asked as dual (found by fuzz_mesh): the 0-level answer must be buildable, hence quad */
  {
    mesh_Mesh grid;
    CHECK(tc, tg_grid(&grid, 4, 3) == 0);
    CHECK(tc, mesh_detect(&d, &grid, LIFT_TOPO_DUAL, MESH_MAX_LEVELS, &e) == 0 && d.levels == 0 && verifyDetect(&grid, &d));
    CHECKF(tc, d.topo == LIFT_TOPO_QUAD && strstr(e.msg, "boundary") != NULL, "open grid as dual: topology %d, msg %s",
           (int)d.topo, e.msg);
    mesh_freeDetect(&d);
    mesh_free(&grid);
  }
  /* the cube itself has no structure */
  CHECK(tc, mesh_detect(&d, &cube, 0, MESH_MAX_LEVELS, &e) == 0 && d.levels == 0 && verifyDetect(&cube, &d));
  CHECKF(tc, strstr(e.msg, "quad: ") && strstr(e.msg, "tri: ") && strstr(e.msg, "dual: "), "msg: %s", e.msg);
  mesh_freeDetect(&d);
  /* parameters */
  CHECK(tc, mesh_detect(&d, &sh, 7, 3, &e) == MESH_ERR_PARAM);
  CHECK(tc, mesh_detect(&d, &sh, 1, -1, &e) == MESH_ERR_PARAM);
  CHECK(tc, mesh_detect(NULL, &sh, 1, 3, &e) == MESH_ERR_PARAM);
  /* out-of-range index, degenerate face, unused vertex */
  sh.faceIdx[5] = sh.nv;
  CHECK(tc, mesh_detect(&d, &sh, 0, 3, &e) == MESH_ERR_INVALID && d.vertSlot == NULL);
  sh.faceIdx[5] = sh.faceIdx[4];
  CHECK(tc, mesh_detect(&d, &sh, 0, 3, &e) == MESH_ERR_INVALID);
  mesh_free(&sh);
  CHECK(tc, shuffle(&sh, &fine, 5) == 0);
  sh.nv++;
  CHECK(tc, mesh_detect(&d, &sh, 0, 3, &e) == MESH_ERR_INVALID);
  CHECKF(tc, strstr(e.msg, "not used") != NULL, "msg: %s", e.msg);
  sh.nv--;
  /* one face flipped: inconsistent orientation */
  {
    uint32_t b = sh.faceStart[7], t = sh.faceIdx[b + 1];
    sh.faceIdx[b + 1] = sh.faceIdx[b + 3];
    sh.faceIdx[b + 3] = t;
    CHECK(tc, mesh_detect(&d, &sh, 0, MESH_MAX_LEVELS, &e) == MESH_ERR_INVALID);
    CHECKF(tc, strstr(e.msg, "orientation") != NULL, "msg: %s", e.msg);
  }
  mesh_free(&sh);
  mesh_free(&fine);
  mesh_free(&cube);
}

/* Merge vertex b into a (the last vertex takes b's index): invalid, or fewer levels, never wrong. */
static void testMerged(t_Counts *tc, unsigned long long *seed) {
  static const int topos[3] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  for (int t = 0; t < 3; t++) {
    mesh_Mesh base, fine, sh;
    CHECK(tc, (topos[t] == LIFT_TOPO_TRI ? tg_icosa(&base) : tg_cube(&base)) == 0);
    CHECK(tc, refine(&fine, &base, topos[t], 3) == 0);
    for (int k = 0; k < 6; k++) {
      CHECK(tc, shuffle(&sh, &fine, t_rand(seed)) == 0);
      uint32_t a = (uint32_t)(t_rand(seed) % sh.nv), b = (uint32_t)(t_rand(seed) % sh.nv), last = sh.nv - 1;
      if (a == b) b = (a + 1) % sh.nv;
      if (k & 1) b = sh.faceIdx[sh.faceStart[a % sh.nf] + 1], a = sh.faceIdx[sh.faceStart[a % sh.nf]]; /* adjacent */
      for (uint32_t i = 0; i < sh.faceStart[sh.nf]; i++) {
        if (sh.faceIdx[i] == b) sh.faceIdx[i] = a;
        if (sh.faceIdx[i] == last) sh.faceIdx[i] = b;
      }
      sh.nv--;
      mesh_Detect d;
      mesh_Err e;
      int r = mesh_detect(&d, &sh, topos[t], MESH_MAX_LEVELS, &e);
      CHECKF(tc, r == MESH_ERR_INVALID || (r == 0 && d.levels < 3 && verifyDetect(&sh, &d)),
             "%s merged: r=%d levels=%d (%s)", topoName(topos[t]), r, r == 0 ? d.levels : -1, e.msg);
      mesh_freeDetect(&d);
      mesh_free(&sh);
    }
    mesh_free(&fine);
    mesh_free(&base);
  }
}

/* Flip n random interior edges of a triangle mesh (keeps it an oriented manifold). */
static void flipEdges(mesh_Mesh *m, int n, unsigned long long *seed) {
  for (int k = 0, tries = 0; k < n && tries < 1000; tries++) {
    uint32_t f = (uint32_t)(t_rand(seed) % m->nf), i = (uint32_t)(t_rand(seed) % 3);
    uint32_t *A = m->faceIdx + 3 * f, a = A[i], b = A[(i + 1) % 3], c = A[(i + 2) % 3], g, dd = 0;
    for (g = 0; g < m->nf; g++) {
      uint32_t *B = m->faceIdx + 3 * g, j;
      for (j = 0; j < 3; j++) if (B[j] == b && B[(j + 1) % 3] == a) break;
      if (j < 3) { dd = B[(j + 2) % 3]; break; }
    }
    if (g == m->nf || c == dd) continue;
    int exists = 0; /* the new edge c-d must not exist yet */
    for (uint32_t h = 0; h < m->nf && !exists; h++)
      for (uint32_t j = 0; j < 3; j++) {
        uint32_t x = m->faceIdx[3 * h + j], y = m->faceIdx[3 * h + (j + 1) % 3];
        if ((x == c && y == dd) || (x == dd && y == c)) exists = 1;
      }
    if (exists) continue;
    /* (a,b,c) + (b,a,d) -> (c,a,d) + (d,b,c) */
    A[0] = c; A[1] = a; A[2] = dd;
    uint32_t *B = m->faceIdx + 3 * g;
    B[0] = dd; B[1] = b; B[2] = c;
    k++;
  }
}

static void testIrregular(t_Counts *tc, unsigned long long *seed) {
  mesh_Mesh ico, fine, sh;
  CHECK(tc, tg_icosa(&ico) == 0 && refine(&fine, &ico, LIFT_TOPO_TRI, 3) == 0);
  for (int k = 0; k < 8; k++) {
    mesh_Detect d;
    mesh_Err e;
    CHECK(tc, shuffle(&sh, &fine, t_rand(seed)) == 0);
    flipEdges(&sh, k < 4 ? 1 + k : 40 * k, seed);
    int r = mesh_detect(&d, &sh, 0, MESH_MAX_LEVELS, &e);
    CHECKF(tc, r == 0 && d.levels < 3 && verifyDetect(&sh, &d), "edge flips %d: r=%d levels=%d", k, r, d.levels);
    if (k >= 4) CHECKF(tc, d.levels == 0 && e.msg[0], "many flips: %d levels", d.levels);
    mesh_freeDetect(&d);
    mesh_free(&sh);
  }
  mesh_free(&fine);
  /* one quad of a quad-split mesh split into two triangles */
  mesh_Mesh cube, q;
  CHECK(tc, tg_cube(&cube) == 0 && refine(&fine, &cube, LIFT_TOPO_QUAD, 3) == 0);
  CHECK(tc, tg_alloc(&q, fine.nv, fine.nf + 1, fine.faceStart[fine.nf] + 2) == 0);
  memcpy(q.faceIdx, fine.faceIdx + 4, (size_t)(fine.faceStart[fine.nf] - 4) * sizeof *q.faceIdx);
  for (uint32_t f = 0; f + 1 < fine.nf; f++) q.faceStart[f + 1] = 4 * (f + 1);
  uint32_t p = 4 * (fine.nf - 1), *c = fine.faceIdx;
  uint32_t tri[6] = {c[0], c[1], c[2], c[0], c[2], c[3]};
  memcpy(q.faceIdx + p, tri, sizeof tri);
  q.faceStart[fine.nf] = p + 3;
  q.faceStart[fine.nf + 1] = p + 6;
  mesh_Detect d;
  mesh_Err e;
  CHECK(tc, mesh_detect(&d, &q, 0, MESH_MAX_LEVELS, &e) == 0 && d.levels == 0 && verifyDetect(&q, &d));
  CHECKF(tc, strstr(e.msg, "not all faces are quads") != NULL, "msg: %s", e.msg);
  mesh_freeDetect(&d);
  mesh_free(&q); mesh_free(&fine); mesh_free(&cube); mesh_free(&ico);
}

static void testRealMeshes(t_Counts *tc) {
  const char *tarball = "/usr/share/doc/libcgal-dev/data.tar.gz", *build = getenv("BUILD");
  char dir[512], cmd[1400], path[700];
  FILE *f = fopen(tarball, "rb");
  if (!f) { printf("note: %s missing (apt-get install libcgal-demo): real-mesh cases skipped\n", tarball); return; }
  fclose(f);
  snprintf(dir, sizeof dir, "%s/cgal", build && *build ? build : "build");
  snprintf(cmd, sizeof cmd, "mkdir -p '%s' && tar xzf '%s' -C '%s' data/meshes/bunny00.off data/meshes/elephant.off",
           dir, tarball, dir);
  if (system(cmd) != 0) { printf("note: could not extract CGAL meshes into %s\n", dir); return; }
  static const char *names[2] = {"bunny00.off", "elephant.off"};
  for (int i = 0; i < 2; i++) {
    mesh_Mesh m = {0};
    mesh_Err e;
    snprintf(path, sizeof path, "%s/data/meshes/%s", dir, names[i]);
    int r = mesh_read(&m, path, MESH_FMT_AUTO, &e);
    CHECKF(tc, r == 0, "%s: %s", names[i], e.msg);
    if (r) continue;
    mesh_Detect d;
    r = mesh_detect(&d, &m, 0, MESH_MAX_LEVELS, &e);
    /* an invalid real mesh must be reported as such; a valid one has no structure */
    CHECKF(tc, r == MESH_ERR_INVALID || (r == 0 && d.levels == 0 && verifyDetect(&m, &d) && e.msg[0]),
           "%s: r=%d levels=%d", names[i], r, r == 0 ? d.levels : -1);
    printf("%s (%u v, %u f): %s\n", names[i], m.nv, m.nf, e.msg);
    mesh_freeDetect(&d);
    mesh_free(&m);
  }
}

static void timeLarge(t_Counts *tc, const char *name, int (*gen)(mesh_Mesh *), int topo, int L) {
  mesh_Mesh base, fine, sh;
  mesh_Detect d;
  mesh_Err e;
  CHECK(tc, gen(&base) == 0 && refine(&fine, &base, topo, L) == 0);
  CHECK(tc, shuffle(&sh, &fine, 99) == 0);
  double t0 = now();
  clock_t c0 = clock();
  int r = mesh_detect(&d, &sh, topo, MESH_MAX_LEVELS, &e);
  clock_t c1 = clock();
  double t1 = now();
  CHECKF(tc, r == 0 && d.levels == L, "%s: r=%d levels=%d (%s)", name, r, d.levels, e.msg);
  CHECK(tc, verifyDetect(&sh, &d));
  printf("large: %s %s L=%d: %u vertices, %u faces (shuffled): detect %.2f s wall, %.2f s cpu\n", topoName(topo),
         name, L, sh.nv, sh.nf, t1 - t0, (double)(c1 - c0) / CLOCKS_PER_SEC);
  mesh_freeDetect(&d);
  mesh_free(&sh); mesh_free(&fine); mesh_free(&base);
}

int main(int argc, char **argv) {
  t_Counts tc = {0, 0};
  unsigned long long seed = 12345;
  roundTrips(&tc, LIFT_TOPO_QUAD, k_quadBases, sizeof k_quadBases / sizeof *k_quadBases, &seed);
  roundTrips(&tc, LIFT_TOPO_TRI, k_triBases, sizeof k_triBases / sizeof *k_triBases, &seed);
  roundTrips(&tc, LIFT_TOPO_DUAL, k_dualBases, sizeof k_dualBases / sizeof *k_dualBases, &seed);
  testComponents(&tc, &seed);
  testLimitsAndErrors(&tc, &seed);
  testMerged(&tc, &seed);
  testIrregular(&tc, &seed);
  testRealMeshes(&tc);
  if (argc > 1 && strcmp(argv[1], "--large") == 0) {
    timeLarge(&tc, "cube", tg_cube, LIFT_TOPO_QUAD, 9);
    timeLarge(&tc, "icosahedron", tg_icosa, LIFT_TOPO_TRI, 7);
    timeLarge(&tc, "icosahedron", tg_icosa, LIFT_TOPO_TRI, 8);
    timeLarge(&tc, "cube", tg_cube, LIFT_TOPO_DUAL, 9);
    timeLarge(&tc, "torus3x5", genTorus, LIFT_TOPO_QUAD, 8);
  }
  return t_report("t_detect", &tc);
}
