/* t_fastpath.c -- the decoder's shortcuts agree with the definitions they replace:
 *  - sl_bucket (division-free) against min(bitlength(min(floor(2 sum / n), 2^24 - 1)), B - 1);
 *  - mesh_buildHier's refinement levels, whose edges come from corner twins derived from the coarser level,
 *    against the same level rebuilt from scratch (its fine mesh given as a base: edges by hashing), table by
 *    table, for quad and triangle splits of closed meshes, meshes with boundary and polygons. */
#include <string.h>
#include "mesh_hier.h"
#include "sl_internal.h"
#include "test.h"
#include "t_gen.h"

static uint32_t bucket_ref(uint64_t sum, uint32_t n, uint32_t maxBucket) {
  if (n == 0) return 0;
  uint64_t a = 2 * sum / n;
  uint32_t b = sl_bitlen(a > 0xffffffu ? 0xffffffu : (uint32_t)a);
  return b > maxBucket ? maxBucket : b;
}

static void test_bucket(t_Counts *tc) {
  int bad = 0;
  long cases = 0;
  for (uint32_t maxB = 1; maxB <= 7; maxB += 6) {
    for (uint32_t n = 0; n <= 80; n++)
      for (uint64_t s = 0; s <= 6000; s++, cases++) bad += sl_bucket(s, n, maxB) != bucket_ref(s, n, maxB);
    unsigned long long seed = 42 + maxB;
    for (int i = 0; i < 200000; i++, cases++) { /* wide ranges, and both sides of every power-of-two boundary */
      uint64_t r = t_rand(&seed);
      uint32_t n = (uint32_t)(r >> (32 + (r & 31))) | 1;
      uint64_t s = t_rand(&seed) >> (24 + (r >> 8) % 40);
      if (i & 1) s = ((uint64_t)n << ((r >> 16) % 26)) / 2 - (r >> 20) % 3;
      bad += sl_bucket(s, n, maxB) != bucket_ref(s, n, maxB);
    }
  }
  CHECKF(tc, bad == 0, "%d of %ld bucket values differ", bad, cases);
}

static int same_csr(const lift_Csr *a, const lift_Csr *b) {
  if (a->rows != b->rows || (!a->start) != (!b->start)) return 0;
  if (!a->start) return 1;
  return !memcmp(a->start, b->start, ((size_t)a->rows + 1) * 4) && !memcmp(a->idx, b->idx, (size_t)a->start[a->rows] * 4);
}
static int same_arr(const uint32_t *a, const uint32_t *b, size_t n) {
  return (!a) == (!b) && (!a || !memcmp(a, b, n * 4));
}

/* Every table of step k of h equals step 0 of a hierarchy built on level k's mesh. */
static void test_levels(t_Counts *tc, const char *name, const mesh_Mesh *base, lift_Topology topo, int L) {
  mesh_Hier h;
  mesh_Err err;
  int rc = mesh_buildHier(&h, topo, L, base->nv, base->nf, base->faceStart, base->faceIdx, 0, &err);
  CHECKF(tc, rc == MESH_OK, "%s: %s", name, err.msg);
  if (rc != MESH_OK) return;
  for (int k = 1; k < L; k++) {
    const lift_Csr *f = mesh_hierFaces(&h, k);
    mesh_Hier g;
    rc = mesh_buildHier(&g, topo, 1, h.nVerts[k], f->rows, f->start, f->idx, 0, &err);
    CHECKF(tc, rc == MESH_OK, "%s level %d: %s", name, k, err.msg);
    if (rc != MESH_OK) continue;
    const lift_Level *a = &h.lev[k], *b = &g.lev[0];
    int ok = a->nv == b->nv && a->ne == b->ne && a->nf == b->nf && a->nFine == b->nFine;
    ok = ok && same_arr(a->edgeVerts, b->edgeVerts, 2 * (size_t)a->ne) && same_arr(a->edgeFaces, b->edgeFaces, 2 * (size_t)a->ne) &&
         same_arr(a->edgeWings, b->edgeWings, 2 * (size_t)a->ne);
    ok = ok && same_csr(&a->faceVerts, &b->faceVerts) && same_csr(&a->faceEdges, &b->faceEdges) &&
         same_csr(&a->vertEdges, &b->vertEdges) && same_csr(&a->vertVerts, &b->vertVerts) &&
         same_csr(&a->vertFaces, &b->vertFaces) && same_csr(&a->fineFaces, &b->fineFaces) && same_csr(&a->faceCorners, &b->faceCorners) &&
         same_csr(&a->vertCorners, &b->vertCorners);
    ok = ok && (!a->vertBoundary) == (!b->vertBoundary) && (!a->vertBoundary || !memcmp(a->vertBoundary, b->vertBoundary, a->nv));
    CHECKF(tc, ok, "%s: level %d tables differ from a rebuild", name, k);
    mesh_freeHier(&g);
  }
  mesh_freeHier(&h);
}

int main(void) {
  t_Counts tc = {0, 0};
  test_bucket(&tc);
  mesh_Mesh m, t;
  if (!tg_cube(&m)) {
    test_levels(&tc, "cube quad", &m, LIFT_TOPO_QUAD, 4);
    test_levels(&tc, "cube dual", &m, LIFT_TOPO_DUAL, 4);
    if (!tg_triangulate(&t, &m)) { test_levels(&tc, "cube tri", &t, LIFT_TOPO_TRI, 4); mesh_free(&t); }
    mesh_free(&m);
  }
  if (!tg_grid(&m, 3, 2)) { /* boundary */
    test_levels(&tc, "grid quad", &m, LIFT_TOPO_QUAD, 4);
    if (!tg_triangulate(&t, &m)) { test_levels(&tc, "grid tri", &t, LIFT_TOPO_TRI, 4); mesh_free(&t); }
    mesh_free(&m);
  }
  if (!tg_prism(&m, 5)) { /* pentagons */
    test_levels(&tc, "prism quad", &m, LIFT_TOPO_QUAD, 3);
    test_levels(&tc, "prism dual", &m, LIFT_TOPO_DUAL, 3);
    mesh_free(&m);
  }
  if (!tg_icosa(&m)) {
    test_levels(&tc, "icosa tri", &m, LIFT_TOPO_TRI, 4);
    test_levels(&tc, "icosa dual", &m, LIFT_TOPO_DUAL, 4);
    mesh_free(&m);
  }
  if (!tg_genus2(&m)) {
    test_levels(&tc, "genus2 quad", &m, LIFT_TOPO_QUAD, 3);
    test_levels(&tc, "genus2 dual", &m, LIFT_TOPO_DUAL, 3);
    mesh_free(&m);
  }
  return t_report("t_fastpath", &tc);
}
