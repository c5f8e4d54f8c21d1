/* bitexact_dump.c -- prints every lifting coefficient and every plan scale of a few hierarchies, for
 * tests/sh_bitexact.sh to compare between compilers and optimization levels (not a t_ program). */
#include <stdio.h>
#include <string.h>
#include "lift_impl.h"
#include "mesh_hier.h"
#include "test.h"

static void dump(const char *name, lift_Topology topo, int L, lift_Scheme s, uint32_t nv, uint32_t nf,
                 const uint32_t *start, const uint32_t *idx) {
  mesh_Hier h;
  mesh_Err err = {{0}};
  if (mesh_buildHier(&h, topo, L, nv, nf, start, idx, 1u << 24, &err) != 0) { printf("%s: %s\n", name, err.msg); return; }
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) sch[k] = s;
  lift_Plan *plan = NULL;
  int rc = lift_planCreate(&plan, h.lev, L, sch);
  printf("%s %s L=%d plan %d\n", name, lift_schemeName(s), L, rc);
  if (rc == 0) {
    uint32_t n = h.nVerts[L];
    int32_t *x = malloc(3 * (size_t)n * sizeof *x);
    double *sc = malloc((size_t)n * sizeof *sc), *pos = calloc(3 * (size_t)n, sizeof *pos);
    unsigned long long seed = 99;
    for (size_t i = 0; i < 3 * (size_t)n; i++) x[i] = (int32_t)(t_rand(&seed) % 4001) - 2000 + (int32_t)(i % 7) * 1000;
    printf("analyze %d\n", lift_analyze(plan, x));
    for (size_t i = 0; i < 3 * (size_t)n; i++) printf("%d%c", x[i], i % 12 == 11 ? '\n' : ' ');
    for (int k = 0; k <= L; k++) {
      lift_levelScale(plan, k, sc);
      for (uint32_t i = 0; i < h.nVerts[k]; i++) printf("%a%c", sc[i], i % 8 == 7 ? '\n' : ' ');
      printf("\n");
    }
    for (uint32_t i = 0; i < 3 * nv; i++) pos[i] = (double)(i % 5) * 0.3 - (double)(i % 3);
    for (int k = 0; k < L; k++) lift_refineZero(plan, k, pos);
    for (size_t i = 0; i < 3 * (size_t)n; i++) printf("%a%c", pos[i], i % 6 == 5 ? '\n' : ' ');
    printf("\n");
    free(x); free(sc); free(pos);
    lift_planFree(plan);
  }
  mesh_freeHier(&h);
}

int main(void) {
  static const uint32_t cubeS[] = {0, 4, 8, 12, 16, 20, 24};
  static const uint32_t cubeI[] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  static const uint32_t boxS[] = {0, 4, 8, 12, 16, 20};
  static const uint32_t boxI[] = {0, 3, 2, 1, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  static const uint32_t pyrS[] = {0, 5, 8, 11, 14, 17, 20};  /* pentagon + 5 triangles */
  static const uint32_t pyrI[] = {4, 3, 2, 1, 0, 0, 1, 5, 1, 2, 5, 2, 3, 5, 3, 4, 5, 4, 0, 5};
  static const uint32_t icoS[] = {0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 33, 36, 39, 42, 45, 48, 51, 54, 57, 60};
  static const uint32_t icoI[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2,
                                  10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11,
                                  6, 2, 10, 8, 6, 7, 9, 8, 1};
  static const uint32_t fanS[] = {0, 3, 6, 9, 12, 15};      /* open fan, centre 5 of valence 5 */
  static const uint32_t fanI[] = {5, 0, 1, 5, 1, 2, 5, 2, 3, 5, 3, 4, 5, 4, 0};
  const lift_Scheme quad[3] = {LIFT_LINEAR, LIFT_CUBIC, LIFT_QUINTIC};
  for (int s = 0; s < 3; s++) {
    dump("cube", LIFT_TOPO_QUAD, 4, quad[s], 8, 6, cubeS, cubeI);
    dump("open-box", LIFT_TOPO_QUAD, 3, quad[s], 8, 5, boxS, boxI);
    dump("pyramid", LIFT_TOPO_QUAD, 3, quad[s], 6, 6, pyrS, pyrI);
  }
  dump("icosahedron", LIFT_TOPO_TRI, 4, LIFT_LOOP, 12, 20, icoS, icoI);
  dump("fan", LIFT_TOPO_TRI, 4, LIFT_LOOP, 6, 5, fanS, fanI);
  return 0;
}
