/* t_hier.c -- refinement hierarchies: counts, prefix numbering, manifold output, ring order, limits. */
#include <string.h>
#include "mesh_hier.h"
#include "test.h"

static const uint32_t k_cubeStart[] = {0, 4, 8, 12, 16, 20, 24};
static const uint32_t k_cubeIdx[] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
static const uint32_t k_tetStart[] = {0, 3, 6, 9, 12};
static const uint32_t k_tetIdx[] = {0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3};
/* two triangles forming an open square (boundary) */
static const uint32_t k_sqStart[] = {0, 3, 6};
static const uint32_t k_sqIdx[] = {0, 1, 2, 0, 2, 3};

/* two-blobs base (CORPUS.md): 16 V / 14 F */
static void twoBlobs(uint32_t *start, uint32_t *idx) {
  static const uint32_t A[5][4] = {{0, 1, 3, 2}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  static const uint32_t T[4][4] = {{4, 12, 13, 5}, {5, 13, 15, 7}, {7, 15, 14, 6}, {6, 14, 12, 4}};
  uint32_t n = 0, f = 0;
  for (int i = 0; i < 5; i++, f++) { start[f] = n; for (int j = 0; j < 4; j++) idx[n++] = A[i][j]; }
  for (int i = 0; i < 5; i++, f++) { start[f] = n; for (int j = 3; j >= 0; j--) idx[n++] = A[i][j] + 8; }
  for (int i = 0; i < 4; i++, f++) { start[f] = n; for (int j = 0; j < 4; j++) idx[n++] = T[i][j]; }
  start[f] = n;
}

/* Every level's faces form a valid oriented manifold (rebuild with 0 levels) and every vertex is used. */
static void checkLevels(t_Counts *tc, const mesh_Hier *h) {
  for (int k = 0; k <= h->levels; k++) {
    const lift_Csr *f = mesh_hierFaces(h, k);
    CHECK(tc, f && f->rows == h->nFaces[k]);
    mesh_Hier g;
    mesh_Err err = {{0}};
    int rc = mesh_buildHier(&g, h->topo == LIFT_TOPO_DUAL ? LIFT_TOPO_QUAD : h->topo, 0, h->nVerts[k], f->rows,
                            f->start, f->idx, 0, &err);
    CHECKF(tc, rc == 0, "level %d invalid: %s", k, err.msg);
    mesh_freeHier(&g);
  }
  for (int k = 0; k < h->levels; k++) {
    const lift_Level *lv = &h->lev[k];
    CHECK(tc, lv->nFine == h->nVerts[k + 1] && lv->nv == h->nVerts[k]);
    if (h->topo == LIFT_TOPO_DUAL) {
      /* designated corners: slot v is the first ring corner of v; corners are a permutation */
      int ok = 1;
      for (uint32_t v = 0; v < lv->nv; v++) ok &= lv->vertCorners.idx[lv->vertCorners.start[v]] == v;
      CHECK(tc, ok);
      continue;
    }
    /* ring order: face j lies between ring edges j and j+1 */
    int ok = 1;
    for (uint32_t v = 0; v < lv->nv && ok; v++) {
      uint32_t e0 = lv->vertEdges.start[v], e1 = lv->vertEdges.start[v + 1];
      uint32_t f0 = lv->vertFaces.start[v], f1 = lv->vertFaces.start[v + 1];
      ok &= (e1 - e0) == (f1 - f0) + (lv->vertBoundary[v] ? 1u : 0u);
      for (uint32_t j = 0; j < f1 - f0 && ok; j++) {
        uint32_t face = lv->vertFaces.idx[f0 + j] - (h->topo == LIFT_TOPO_QUAD ? lv->nv + lv->ne : 0);
        uint32_t a = lv->vertVerts.idx[e0 + j], b = lv->vertVerts.idx[e0 + (j + 1) % (e1 - e0)];
        int hasA = 0, hasB = 0;
        for (uint32_t i = lv->faceVerts.start[face]; i < lv->faceVerts.start[face + 1]; i++) {
          hasA |= lv->faceVerts.idx[i] == a;
          hasB |= lv->faceVerts.idx[i] == b;
        }
        ok &= hasA && hasB;
      }
    }
    CHECK(tc, ok);
  }
}

static void testCounts(t_Counts *tc) {
  uint32_t st[15], ix[56];
  twoBlobs(st, ix);
  mesh_Hier h;
  mesh_Err err = {{0}};
  CHECKF(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 5, 16, 14, st, ix, 0, &err) == 0, "%s", err.msg);
  static const uint32_t expect[6] = {16, 58, 226, 898, 3586, 14338};
  for (int k = 0; k <= 5; k++) CHECK(tc, h.nVerts[k] == expect[k]);
  checkLevels(tc, &h);
  mesh_freeHier(&h);

  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 4, 4, 4, k_tetStart, k_tetIdx, 0, &err) == 0);
  CHECK(tc, h.nVerts[1] == 10 && h.nFaces[1] == 16 && h.nVerts[4] == 2 + 2 * 256);
  checkLevels(tc, &h);
  mesh_freeHier(&h);

  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 3, 4, 2, k_sqStart, k_sqIdx, 0, &err) == 0);
  CHECK(tc, h.nVerts[1] == 9 && h.nFaces[3] == 128);
  checkLevels(tc, &h);
  mesh_freeHier(&h);

  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_DUAL, 3, 8, 6, k_cubeStart, k_cubeIdx, 0, &err) == 0);
  /* DS on a cube: 24 corners; then 26 faces (6 F + 12 E + 8 V), 48 edges */
  CHECK(tc, h.nVerts[1] == 24 && h.nFaces[1] == 26 && h.nVerts[2] == 96);
  checkLevels(tc, &h);
  mesh_freeHier(&h);

  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 3, 4, 2, k_sqStart, k_sqIdx, 0, &err) == 0);
  checkLevels(tc, &h);
  mesh_freeHier(&h);
}

static void testErrors(t_Counts *tc) {
  mesh_Hier h;
  mesh_Err err = {{0}};
  static const uint32_t badIdx[] = {0, 1, 2, 0, 1, 3}; /* edge 0->1 twice in the same direction */
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 1, 4, 2, k_sqStart, badIdx, 0, &err) == MESH_ERR_INVALID);
  CHECK(tc, strstr(err.msg, "same direction") != NULL);
  static const uint32_t oob[] = {0, 1, 9, 0, 2, 3};
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 1, 4, 2, k_sqStart, oob, 0, &err) == MESH_ERR_INVALID);
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 1, 8, 6, k_cubeStart, k_cubeIdx, 0, &err) == MESH_ERR_INVALID);
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_DUAL, 1, 4, 2, k_sqStart, k_sqIdx, 0, &err) == MESH_ERR_INVALID);
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 1, 5, 2, k_sqStart, k_sqIdx, 0, &err) == MESH_ERR_INVALID);
  CHECK(tc, strstr(err.msg, "not used") != NULL);
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 12, 8, 6, k_cubeStart, k_cubeIdx, 1u << 20, &err) == MESH_ERR_LIMIT);
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 13, 8, 6, k_cubeStart, k_cubeIdx, 0, &err) == MESH_ERR_PARAM);
  /* bow-tie: two triangles sharing only vertex 0 -> non-manifold vertex */
  static const uint32_t bt[] = {0, 1, 2, 0, 3, 4};
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 1, 5, 2, k_sqStart, bt, 0, &err) == MESH_ERR_INVALID);
  CHECK(tc, strstr(err.msg, "non-manifold") != NULL);
}

int main(void) {
  t_Counts tc = {0, 0};
  testCounts(&tc);
  testErrors(&tc);
  return t_report("t_hier", &tc);
}
