/* b_progressive.c -- the streaming use: how soon the progressive decoder (sl_feed, sl_nextLevel) shows the
 * base mesh, and how soon the finest level, with the whole stream at hand (so this is the decoder's own time,
 * not the network's), on one thread and with the library's default threads (a second thread builds Loop
 * levels' update weights when more than one CPU is online). Also how many bytes the base preview needs.
 * Meshes: the remesher presets (two-blobs, five-blobs; quad, tri, dual; 5 levels), encoded as `sublift encode`
 * does (auto), or the streams given on the command line. Every stream is first decoded once and its finest
 * level checked against the one-shot decoder's.
 * Usage: b_progressive [-n RUNS] [FILE.slift ...]. Markdown on stdout; exit status 1 on any failure. */
#include "bench_util.h" /* first: it sets _GNU_SOURCE */

#include "remesh.h"
#include "sublift.h"

/* Milliseconds from the first byte fed to level 0's preview (*base) and to the finest level (*all); 0 on
 * success. The context is freed after the clock stops (its teardown is not the viewer's wait). */
static int bp_once(const unsigned char *src, size_t n, int threads, double *base, double *all) {
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.threads = threads;
  double t0 = bn_now();
  sl_DCtx *d = sl_createDCtx(&dp);
  if (!d) return -1;
  int rc = sl_feed(d, src, n), got = -1;
  sl_Level lv;
  *base = *all = -1;
  while (rc >= 0 && (rc = sl_nextLevel(d, &lv)) == SL_OK) {
    double t = (bn_now() - t0) * 1e3;
    if (lv.level == 0) *base = t;
    if (lv.level == lv.levels) *all = t;
    got = lv.level;
  }
  sl_freeDCtx(d);
  return rc == SL_DONE && got >= 0 && *base >= 0 && *all >= 0 ? 0 : -1;
}

/* The shortest prefix from which the progressive decoder yields the base mesh (binary search: a longer prefix
 * yields at least the levels a shorter one does). */
static size_t bp_baseBytes(const unsigned char *src, size_t n) {
  size_t lo = 0, hi = n; /* the base needs more than lo bytes and at most hi */
  while (hi - lo > 1) {
    size_t mid = lo + (hi - lo) / 2;
    sl_dParams dp;
    sl_defaultDParams(&dp);
    dp.threads = 1;
    sl_DCtx *d = sl_createDCtx(&dp);
    sl_Level lv;
    int got = d && sl_feed(d, src, mid) >= 0 && sl_nextLevel(d, &lv) == SL_OK;
    sl_freeDCtx(d);
    if (got) hi = mid;
    else lo = mid;
  }
  return hi;
}

/* Best of `runs` for both figures and both thread settings, the settings alternating run by run. */
static int bp_row(const char *name, const unsigned char *src, size_t n, int runs) {
  sl_frameInfo fi;
  if (sl_getFrameInfo(&fi, src, n) != SL_OK) {
    fprintf(stderr, "b_progressive: %s: not a sublift stream\n", name);
    return 1;
  }
  /* the one-shot decoder's finest level is the reference */
  sl_Mesh ref;
  if (sl_decompress(&ref, src, n, NULL) < 0) {
    fprintf(stderr, "b_progressive: %s: does not decode\n", name);
    return 1;
  }
  int ok = 1;
  for (int t = 1; t >= 0 && ok; t--) {
    sl_dParams dp;
    sl_defaultDParams(&dp);
    dp.threads = t;
    sl_DCtx *d = sl_createDCtx(&dp);
    int rc = d ? sl_feed(d, src, n) : SL_ERR_MEMORY;
    sl_Level lv;
    int same = 0;
    while (rc >= 0 && (rc = sl_nextLevel(d, &lv)) == SL_OK)
      if (lv.level == lv.levels)
        same = lv.vertexCount == ref.vertexCount && lv.faceCount == ref.faceCount &&
               !memcmp(lv.pos, ref.pos, 3 * (size_t)ref.vertexCount * sizeof *ref.pos) &&
               !memcmp(lv.faceIndex, ref.faceIndex, (size_t)ref.faceStart[ref.faceCount] * sizeof *ref.faceIndex);
    ok = rc == SL_DONE && same;
    sl_freeDCtx(d);
  }
  sl_freeMesh(&ref);
  if (!ok) {
    fprintf(stderr, "b_progressive: %s: the progressive decoder's finest level differs\n", name);
    return 1;
  }
  double best[2][2] = {{1e300, 1e300}, {1e300, 1e300}}; /* [threads default, 1][base, all] */
  for (int r = 0; r < 2 * runs; r++) {
    const int one = r & 1;
    double b, a;
    if (bp_once(src, n, one, &b, &a)) {
      fprintf(stderr, "b_progressive: %s: decoding failed\n", name);
      return 1;
    }
    if (b < best[one][0]) best[one][0] = b;
    if (a < best[one][1]) best[one][1] = a;
  }
  static const char *const topoName[] = {"?", "quad", "tri", "dual"};
  int L = (int)fi.levels;
  printf("| %-28s | %-4s | %2d | %9u | %8zu | %7zu | %8.2f | %8.2f | %8.2f | %8.2f |\n", name,
         fi.topology <= 3 ? topoName[fi.topology] : "?", L, fi.vertexCount[L], n, bp_baseBytes(src, n), best[1][0],
         best[0][0], best[1][1], best[0][1]);
  fflush(stdout);
  return 0;
}

static int bp_preset(const char *preset, lift_Topology topo, int levels, int runs) {
  static const char *const topoName[] = {"?", "quad", "tri", "dual"};
  mesh_Mesh m;
  mesh_Err err = {{0}};
  if (rm_presetMesh(preset, topo, levels, &m, NULL, &err)) {
    fprintf(stderr, "b_progressive: %s %s %d: %s\n", preset, topoName[topo], levels, err.msg);
    return 1;
  }
  sl_Mesh in = {m.nv, m.ipos, m.nf, m.faceStart, m.faceIdx, m.hasQuant, {m.origin[0], m.origin[1], m.origin[2]}, m.step};
  sl_cParams cp;
  sl_defaultCParams(&cp);
  cp.topology = (int)topo;
  void *dst = NULL;
  size_t n = 0;
  char why[256], name[96];
  int rc = sl_compressAlloc(&dst, &n, &in, &cp, NULL, why, sizeof why), bad = 1;
  snprintf(name, sizeof name, "%s %s %d (auto)", preset, topoName[topo], levels);
  if (rc < 0) fprintf(stderr, "b_progressive: %s: encode failed: %s: %s\n", name, sl_errorName(rc), why);
  else bad = bp_row(name, dst, n, runs);
  free(dst);
  mesh_free(&m);
  return bad;
}

static int bp_file(const char *path, int runs) {
  unsigned char *buf = NULL;
  size_t size = 0;
  if (bn_readFile(path, &buf, &size)) {
    fprintf(stderr, "b_progressive: cannot read %s\n", path);
    return 1;
  }
  const char *name = strrchr(path, '/');
  int bad = bp_row(name ? name + 1 : path, buf, size, runs);
  free(buf);
  return bad;
}

int main(int argc, char **argv) {
  int runs = 20, i = 1;
  for (; i < argc && argv[i][0] == '-'; i++) {
    if (!strcmp(argv[i], "-n") && i + 1 < argc) runs = atoi(argv[++i]) > 0 ? atoi(argv[i]) : 1;
    else {
      fprintf(stderr, "usage: b_progressive [-n RUNS] [FILE.slift ...]\n");
      return 2;
    }
  }
  printf("### Progressive decoding: time to the base preview and to the finest level (whole stream fed at once, "
         "best of %d, ms)\n\n"
         "| stream | topo | L | vertices | bytes | bytes to base | base, 1 thread | base, default | finest, 1 thread | "
         "finest, default |\n"
         "|---|---|---|---|---|---|---|---|---|---|\n", runs);
  int bad = 0;
  if (i < argc) {
    for (; i < argc; i++) bad |= bp_file(argv[i], runs);
    return bad;
  }
  static const lift_Topology topos[] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  static const char *const presets[] = {"two-blobs", "five-blobs"};
  for (int p = 0; p < 2; p++)
    for (int t = 0; t < 3; t++) bad |= bp_preset(presets[p], topos[t], 5, runs);
  return bad;
}
