/* b_lift.c -- lifting throughput: analysis and synthesis in M vertices/s on >= 1M-vertex hierarchies for
 * every scheme of lift_bspline.c and lift_loop.c, plus the plan's extra heap bytes per vertex.
 * Usage: b_lift [reps]   (default 3; the best run is reported). */
#define _GNU_SOURCE
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "lift.h"
#include "mesh_hier.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); /* CPU time: single-threaded, robust on a loaded machine */
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static size_t heapBytes(void) {
  struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}

static void run(const char *name, lift_Topology topo, int L, lift_Scheme s, uint32_t nv, uint32_t nf,
                const uint32_t *start, const uint32_t *idx, int reps) {
  mesh_Hier h;
  mesh_Err err = {{0}};
  if (mesh_buildHier(&h, topo, L, nv, nf, start, idx, 1u << 26, &err) != 0) {
    printf("%-12s %-8s: %s\n", name, lift_schemeName(s), err.msg);
    return;
  }
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) sch[k] = s;
  size_t before = heapBytes();
  double t0 = now();
  lift_Plan *plan = NULL;
  int rc = lift_planCreate(&plan, h.lev, L, sch);
  double tPlan = now() - t0;
  size_t planBytes = heapBytes() - before;
  uint32_t n = h.nVerts[L];
  int32_t *x = malloc(3 * (size_t)n * sizeof *x), *y = malloc(3 * (size_t)n * sizeof *y);
  if (rc != LIFT_OK || !x || !y) {
    printf("%-12s %-8s: plan failed (%d)\n", name, lift_schemeName(s), rc);
  } else {
    unsigned long long seed = 1;
    for (size_t i = 0; i < 3 * (size_t)n; i++) {
      seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
      x[i] = (int32_t)((seed >> 33) % 65536) - 32768;
    }
    double ta = 1e30, ts = 1e30;
    int ok = 1;
    for (int r = 0; r < reps; r++) {
      memcpy(y, x, 3 * (size_t)n * sizeof *x);
      t0 = now();
      ok &= lift_analyze(plan, y) == LIFT_OK;
      double t1 = now();
      lift_synthesize(plan, y, L);
      double t2 = now();
      ok &= memcmp(x, y, 3 * (size_t)n * sizeof *x) == 0;
      if (t1 - t0 < ta) ta = t1 - t0;
      if (t2 - t1 < ts) ts = t2 - t1;
    }
    printf("%-12s %-8s %2d %9u %8.1f %8.1f %8.2f %8.1f %s\n", name, lift_schemeName(s), L, n, n / ta * 1e-6,
           n / ts * 1e-6, tPlan, (double)planBytes / n, ok ? "ok" : "ROUND TRIP FAILED");
  }
  free(x);
  free(y);
  lift_planFree(plan);
  mesh_freeHier(&h);
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 3;
  if (reps < 1) reps = 1;
  static const uint32_t cubeS[] = {0, 4, 8, 12, 16, 20, 24};
  static const uint32_t cubeI[] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  static const uint32_t icoS[] = {0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 33, 36, 39, 42, 45, 48, 51, 54, 57, 60};
  static const uint32_t icoI[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2,
                                  10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11,
                                  6, 2, 10, 8, 6, 7, 9, 8, 1};
  printf("lifting throughput (best of %d), M vertices per CPU second; plan = extra heap bytes/vertex\n", reps);
  printf("%-12s %-8s %2s %9s %8s %8s %8s %8s\n", "mesh", "scheme", "L", "vertices", "analyze", "synth", "plan s",
         "plan B/v");
  run("cube", LIFT_TOPO_QUAD, 9, LIFT_LINEAR, 8, 6, cubeS, cubeI, reps);
  run("cube", LIFT_TOPO_QUAD, 9, LIFT_CUBIC, 8, 6, cubeS, cubeI, reps);
  run("cube", LIFT_TOPO_QUAD, 9, LIFT_QUINTIC, 8, 6, cubeS, cubeI, reps);
  run("icosahedron", LIFT_TOPO_TRI, 8, LIFT_LOOP, 12, 20, icoS, icoI, reps);
  run("icosahedron", LIFT_TOPO_TRI, 9, LIFT_LOOP, 12, 20, icoS, icoI, reps);
  return 0;
}
