/* b_remesh.c -- remeshing throughput: presets at growing level counts up to >= 1M vertices (issue 3).
 * Usage: b_remesh [--large]   (--large, or LARGE=1 in the environment, adds 9-level meshes of every topology)
 * Prints a Markdown table: mesh, topology, levels, vertices, best wall time (ms), CPU time of one run (ms),
 * M vertices/s (wall), peak extra memory (MiB), non-converged vertices, max residual (float and quantized).
 * Exit status 1 if any run failed or did not converge. */
#include "bench_util.h" /* first: feature macros */
#include <math.h>
#include "remesh.h"

typedef struct {
  const char *preset;
  lift_Topology topo;
  int levels;
  rm_Report rep;
  int rc;
} Job;

static int runJob(void *ctx) {
  Job *j = ctx;
  mesh_Mesh m;
  mesh_Err err;
  j->rc = rm_presetMesh(j->preset, j->topo, j->levels, &m, &j->rep, &err);
  if (j->rc) fprintf(stderr, "b_remesh: %s: %s\n", j->preset, err.msg);
  mesh_free(&m);
  return j->rc;
}

static const char *topoName(lift_Topology t) {
  return t == LIFT_TOPO_QUAD ? "quad" : t == LIFT_TOPO_TRI ? "tri" : "dual";
}

int main(int argc, char **argv) {
  const char *envLarge = getenv("LARGE");
  int large = (argc > 1 && !strcmp(argv[1], "--large")) || (envLarge && !strcmp(envLarge, "1"));
  Job jobs[] = {
    {"two-blobs", LIFT_TOPO_QUAD, 5, {0}, 0},  {"two-blobs", LIFT_TOPO_QUAD, 7, {0}, 0},
    {"two-blobs", LIFT_TOPO_QUAD, 9, {0}, 0},  {"five-blobs", LIFT_TOPO_QUAD, 8, {0}, 0},
    {"two-blobs", LIFT_TOPO_TRI, 8, {0}, 0},   {"two-blobs", LIFT_TOPO_DUAL, 8, {0}, 0},
    /* --large */
    {"five-blobs", LIFT_TOPO_QUAD, 9, {0}, 0}, {"five-blobs", LIFT_TOPO_TRI, 9, {0}, 0},
    {"two-blobs", LIFT_TOPO_DUAL, 9, {0}, 0},
  };
  const int nDefault = 6, n = large ? (int)(sizeof jobs / sizeof jobs[0]) : nDefault;
  int status = 0;
  printf("| mesh | topology | levels | vertices | best ms | CPU ms | M vertices/s | peak MiB | not converged | "
         "max residual | max residual quantized |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < n; i++) {
    Job *j = &jobs[i];
    long kib = bn_peakKiB(runJob, j);
    double ms = bn_bestMs(runJob, j, 5, 2.0);
    clock_t c0 = clock(); /* CPU time of one more run: stable when the machine is shared */
    int crc = runJob(j);
    double cpuMs = 1e3 * (double)(clock() - c0) / CLOCKS_PER_SEC;
    if (ms < 0 || crc || j->rc) {
      printf("| %s | %s | %d | failed | | | | | | | |\n", j->preset, topoName(j->topo), j->levels);
      status = 1;
      continue;
    }
    if (j->rep.nonConverged) status = 1;
    printf("| %s | %s | %d | %u | %.1f | %.1f | %.2f | %.0f | %u | %.2e | %.2e |\n", j->preset, topoName(j->topo),
           j->levels, j->rep.nv, ms, cpuMs, j->rep.nv / ms / 1e3, kib / 1024.0, j->rep.nonConverged, j->rep.maxRes,
           j->rep.maxResQ);
    fflush(stdout);
  }
  return status;
}
