/* b_context.c -- the context-modelled coder against the order-0 static entropy of the same coefficients
 * (issue 5: the paper's method; target >= 10% smaller on every corpus mesh). For each corpus mesh, encoded with
 * the default `auto` parameters: the coded level blocks against the order-0 entropy of the detail coefficients
 * (one static histogram over all levels and axes), and the coded base and level blocks against the order-0
 * entropy of all coefficients (the base connectivity counts against the coder there).
 * Usage: b_context [MESH.ply ...]; without arguments the meshes listed in $CORPUS (lines "NAME PATH", as
 * bench/run.sh writes them), skipping those above 1M vertices. Markdown on stdout. */
#include "bench_util.h" /* first: it sets _GNU_SOURCE */

#include "sublift.h"

static int bx_row(const char *name, const char *path) {
  bn_Mesh m;
  char err[256];
  if (bn_readPly(path, &m, err, sizeof err)) { fprintf(stderr, "b_context: %s\n", err); return 1; }
  if (m.nv > 1000000) { bn_free(&m); return 0; }
  sl_Mesh in = {0};
  in.vertexCount = m.nv;
  in.faceCount = m.nf;
  in.pos = m.pos;
  in.faceStart = m.faceStart;
  in.faceIndex = m.faceIdx;
  void *buf = NULL;
  size_t n = 0;
  sl_encodeInfo info;
  char why[256] = "";
  int rc = sl_compressAlloc(&buf, &n, &in, NULL, &info, why, sizeof why);
  if (rc != SL_OK) {
    fprintf(stderr, "b_context: %s: %s\n", name, why);
    bn_free(&m);
    return 1;
  }
  size_t levels = 0;
  for (int k = 0; k < info.levels; k++) levels += info.levelBytes[k];
  double gainD = 100.0 * (1.0 - (double)levels / info.order0DetailBytes);
  double gainA = 100.0 * (1.0 - (double)(levels + info.baseBytes) / info.order0Bytes);
  printf("| %-20s | %8u | %2d | %9zu | %9.0f | %6.1f%% | %9zu | %9.0f | %6.1f%% |\n", name, m.nv, info.levels, levels,
         info.order0DetailBytes, gainD, levels + info.baseBytes, info.order0Bytes, gainA);
  free(buf);
  bn_free(&m);
  return 0;
}

int main(int argc, char **argv) {
  printf("### Context model against order-0 entropy (sublift auto)\n\n");
  printf("| mesh | V | L | level blocks | order-0 of details | smaller by | base + levels | order-0 of all coefficients | smaller by |\n");
  printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  int bad = 0;
  if (argc > 1) {
    for (int i = 1; i < argc; i++) bad += bx_row(argv[i], argv[i]);
  } else {
    const char *list = getenv("CORPUS");
    FILE *f = list ? fopen(list, "r") : NULL;
    if (!f) { printf("\n(no corpus list: set CORPUS, as bench/run.sh does)\n"); return 0; }
    char name[256], path[4096];
    while (fscanf(f, "%255s %4095s", name, path) == 2) bad += bx_row(name, path);
    fclose(f);
  }
  printf("\nLevel blocks include their frame (size, mode byte, CRC: about 6 bytes each); the base block includes "
         "the base connectivity, which the order-0 figure of all coefficients does not count.\n");
  return bad != 0;
}
