/* b_decode.c -- decoder throughput (issue 5 target: decode >= 5x faster than Draco's decoder).
 * sl_decompress wall time (best of N after a warm-up) and million vertices per second, per scheme, on the
 * remesher presets (two-blobs, five-blobs; quad, tri, dual; 5 levels) and two-blobs quad at 8 levels
 * (917 k vertices). LARGE=1 adds two-blobs quad at 9 levels (3.7 M) and tri at 8 levels. Every stream is
 * decoded once and compared with its input (every coordinate and every face, as sets: the decoder returns
 * the hierarchy's vertex order) before it is timed. Each stream is timed twice, alternately in one process: a
 * fresh context per decode (sl_decompress), and one context and one set of output arrays kept from run to run
 * (sl_decompressDCtx into sl_Buffers: what a program decoding stream after stream does).
 * Usage: b_decode [-n RUNS] [-t SECONDS] [-j THREADS] [FILE.slift ...]   (with files: time those streams only;
 * -j: sl_dParams.threads, default 0 = the library's default).
 * Markdown on stdout; exit status 1 if a stream fails to decode or differs from its input. */
#include "bench_util.h" /* first: it sets _GNU_SOURCE */

#include "remesh.h"
#include "sublift.h"

typedef struct {
  const unsigned char *src;
  size_t n;
  int threads;
  sl_DCtx *ctx;      /* bd_decodeReuse: the context kept from run to run */
  sl_Buffers *dst;   /* and the caller-owned output arrays              */
} bd_Job;

static int bd_decode(void *ctx) {
  const bd_Job *j = (const bd_Job *)ctx;
  sl_Mesh out;
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.threads = j->threads;
  int rc = sl_decompress(&out, j->src, j->n, &dp);
  sl_freeMesh(&out);
  return rc < 0;
}
/* The same stream with one context and one set of output arrays for every run (sl_decompressDCtx). */
static int bd_decodeReuse(void *ctx) {
  const bd_Job *j = (const bd_Job *)ctx;
  sl_Mesh out;
  return sl_decompressDCtx(j->ctx, &out, j->dst, j->src, j->n) < 0;
}

/* Timed runs: fewer on big meshes so the whole bench stays within a minute or two. */
static void bd_row(const char *mesh, const char *topo, int levels, uint32_t nv, const char *scheme,
                   const unsigned char *src, size_t n, int runs, double budget, int threads) {
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.threads = threads;
  sl_frameInfo fi;
  sl_Buffers dst = {NULL, 0, NULL, 0, NULL, 0};
  if (sl_getFrameInfo(&fi, src, n) == SL_OK) {
    dst = sl_buffersFor(&fi);
    dst.pos = malloc(dst.posCap * sizeof *dst.pos);
    dst.faceStart = malloc(dst.faceStartCap * sizeof *dst.faceStart);
    dst.faceIndex = malloc(dst.faceIndexCap * sizeof *dst.faceIndex);
  }
  bd_Job j = {src, n, threads, sl_createDCtx(&dp), &dst};
  const int r = nv > 100000 ? (runs < 3 ? runs : 3) : runs;
  double ms = -1, reuse = -1; /* timed alternately: the ratio holds on a machine whose speed drifts */
  if (!j.ctx || !dst.pos || !dst.faceStart || !dst.faceIndex ||
      bn_pairedBestMs(bd_decode, &j, bd_decodeReuse, &j, r, budget, &ms, &reuse) != 0)
    ms = bn_bestMs(bd_decode, &j, r, budget);
  sl_freeDCtx(j.ctx);
  free(dst.pos);
  free(dst.faceStart);
  free(dst.faceIndex);
  printf("| %-10s | %-4s | %2d | %9u | %-11s | %9zu | %9.2f | %7.2f | %9.2f |\n", mesh, topo, levels, nv, scheme, n, ms,
         ms > 0 ? nv / (ms * 1e3) : 0.0, reuse);
  fflush(stdout);
}

static int bd_cmp(const void *a, const void *b, void *w) {
  const int32_t *x = (const int32_t *)a, *y = (const int32_t *)b;
  for (int i = 0; i < *(const int *)w; i++)
    if (x[i] != y[i]) return x[i] < y[i] ? -1 : 1;
  return 0;
}

/* A mesh as a sorted list of faces, each face its degree then its corners' positions, rotated to start at the
 * lexicographically smallest rotation: equal lists mean the same positions and faces up to vertex and face
 * order (the decoder returns the hierarchy's order, not the input's). NULL if out of memory or too wide. */
static int32_t *bd_soup(const int32_t *pos, uint32_t nf, const uint32_t *fs, const uint32_t *fi, int width) {
  int32_t *rec = (int32_t *)calloc((size_t)nf * (size_t)width + 1, sizeof *rec);
  for (uint32_t f = 0; rec && f < nf; f++) {
    int deg = (int)(fs[f + 1] - fs[f]), best = 0, three = 3;
    const uint32_t *c = fi + fs[f];
    int32_t *r = rec + (size_t)f * (size_t)width;
    if (3 * deg + 1 > width) { free(rec); return NULL; }
    for (int rot = 1; rot < deg; rot++) {
      int cmp = 0;
      for (int k = 0; k < deg && !cmp; k++)
        cmp = bd_cmp(pos + 3 * (size_t)c[(rot + k) % deg], pos + 3 * (size_t)c[(best + k) % deg], &three);
      if (cmp < 0) best = rot;
    }
    r[0] = deg;
    for (int k = 0; k < deg; k++) memcpy(r + 1 + 3 * k, pos + 3 * (size_t)c[(best + k) % deg], 3 * sizeof *r);
  }
  if (rec) qsort_r(rec, nf, (size_t)width * sizeof *rec, bd_cmp, &width);
  return rec;
}

/* Every coordinate and every face: the faces as position tuples, and the vertex count (every vertex is used). */
static int bd_same(const sl_Mesh *a, const mesh_Mesh *m, const int32_t *ref, int width) {
  if (a->vertexCount != m->nv || a->faceCount != m->nf) return 0;
  int32_t *got = bd_soup(a->pos, a->faceCount, a->faceStart, a->faceIndex, width);
  int same = got && !memcmp(got, ref, (size_t)m->nf * (size_t)width * sizeof *got);
  free(got);
  return same;
}

static int bd_mesh(const char *preset, lift_Topology topo, int levels, int runs, double budget, int threads) {
  static const char *const topoName[] = {"?", "quad", "tri", "dual"};
  static const int quad[] = {SL_SCHEME_LINEAR, SL_SCHEME_CUBIC, SL_SCHEME_QUINTIC, SL_SCHEME_CATMULL_CLARK,
                             SL_SCHEME_INTERP_QUAD, SL_SCHEME_AUTO, -1};
  static const int tri[] = {SL_SCHEME_LOOP, SL_SCHEME_INTERP_TRI, SL_SCHEME_AUTO, -1};
  static const int dual[] = {SL_SCHEME_DOO_SABIN, SL_SCHEME_INTERP_DUAL, SL_SCHEME_AUTO, -1};
  const int *schemes = topo == LIFT_TOPO_QUAD ? quad : topo == LIFT_TOPO_TRI ? tri : dual;
  mesh_Mesh m;
  mesh_Err err = {{0}};
  if (rm_presetMesh(preset, topo, levels, &m, NULL, &err)) {
    fprintf(stderr, "b_decode: %s %s %d: %s\n", preset, topoName[topo], levels, err.msg);
    return 1;
  }
  int width = 1;
  for (uint32_t f = 0; f < m.nf; f++)
    if (3 * (int)(m.faceStart[f + 1] - m.faceStart[f]) + 1 > width) width = 3 * (int)(m.faceStart[f + 1] - m.faceStart[f]) + 1;
  int32_t *ref = bd_soup(m.ipos, m.nf, m.faceStart, m.faceIdx, width);
  if (!ref) {
    fprintf(stderr, "b_decode: %s: out of memory\n", preset);
    mesh_free(&m);
    return 1;
  }
  sl_Mesh in = {m.nv, m.ipos, m.nf, m.faceStart, m.faceIdx, m.hasQuant, {m.origin[0], m.origin[1], m.origin[2]}, m.step};
  int bad = 0;
  for (int i = 0; schemes[i] >= 0; i++) {
    sl_cParams cp;
    sl_defaultCParams(&cp);
    cp.scheme = schemes[i];
    cp.topology = (int)topo;
    void *dst = NULL;
    size_t n = 0;
    char why[256];
    sl_Mesh out;
    int rc = sl_compressAlloc(&dst, &n, &in, &cp, NULL, why, sizeof why);
    if (rc < 0) {
      fprintf(stderr, "b_decode: %s %s: encode failed: %s: %s\n", preset, sl_schemeName(schemes[i]), sl_errorName(rc), why);
      bad = 1;
    } else if ((rc = sl_decompress(&out, dst, n, NULL)) < 0 || !bd_same(&out, &m, ref, width)) {
      fprintf(stderr, "b_decode: %s %s: %s\n", preset, sl_schemeName(schemes[i]),
              rc < 0 ? sl_errorName(rc) : "decoded mesh differs from the input");
      if (rc >= 0) sl_freeMesh(&out);
      bad = 1;
    } else {
      sl_freeMesh(&out);
      bd_row(preset, topoName[topo], levels, m.nv, sl_schemeName(schemes[i]), dst, n, runs, budget, threads);
    }
    free(dst);
  }
  free(ref);
  mesh_free(&m);
  return bad;
}

static int bd_file(const char *path, int runs, double budget, int threads) {
  unsigned char *buf = NULL;
  size_t size = 0;
  int ok = bn_readFile(path, &buf, &size) == 0;
  sl_frameInfo fi;
  int rc = ok ? sl_getFrameInfo(&fi, buf, (size_t)size) : SL_ERR_PARAM;
  if (rc != SL_OK) {
    fprintf(stderr, "b_decode: %s: %s\n", path, ok ? sl_errorName(rc) : "cannot read");
    free(buf);
    return 1;
  }
  static const char *const topoName[] = {"?", "quad", "tri", "dual"};
  const char *name = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
  bd_Job j = {buf, (size_t)size, threads, NULL, NULL};
  if (bd_decode(&j)) {
    fprintf(stderr, "b_decode: %s: decoding failed\n", path);
    free(buf);
    return 1;
  }
  int L = (int)fi.levels;
  bd_row(name, topoName[fi.topology], L, fi.vertexCount[L], L ? sl_schemeName(fi.scheme[L - 1]) : "-", buf,
         (size_t)size, runs, budget, threads);
  free(buf);
  return 0;
}

int main(int argc, char **argv) {
  int runs = 20, i = 1, threads = 0;
  double budget = 0.5;
  for (; i < argc && argv[i][0] == '-'; i++) {
    if (!strcmp(argv[i], "-n") && i + 1 < argc) runs = atoi(argv[++i]) > 0 ? atoi(argv[i]) : 1;
    else if (!strcmp(argv[i], "-t") && i + 1 < argc) budget = atof(argv[++i]);
    else if (!strcmp(argv[i], "-j") && i + 1 < argc) threads = atoi(argv[++i]) > 0 ? atoi(argv[i]) : 0;
    else {
      fprintf(stderr, "usage: b_decode [-n RUNS] [-t SECONDS] [-j THREADS] [FILE.slift ...]\n");
      return 2;
    }
  }
  const char *large = getenv("LARGE");
  printf("### Decoder throughput (sl_decompress, best of up to %d runs within %.1f s, 3 above 100k vertices; "
         "threads %s)\n\n"
         "| mesh | topo | L | vertices | scheme | bytes | decode ms | M vert/s | reused context ms |\n"
         "|---|---|---|---|---|---|---|---|---|\n", runs, budget, threads == 0 ? "default" : threads == 1 ? "1" : "2");
  int bad = 0;
  if (i < argc) {
    for (; i < argc; i++) bad |= bd_file(argv[i], runs, budget, threads);
    return bad;
  }
  static const lift_Topology topos[] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  static const char *const presets[] = {"two-blobs", "five-blobs"};
  for (int p = 0; p < 2; p++)
    for (int t = 0; t < 3; t++) bad |= bd_mesh(presets[p], topos[t], 5, runs, budget, threads);
  bad |= bd_mesh("two-blobs", LIFT_TOPO_QUAD, 8, runs, budget, threads);
  if (large && !strcmp(large, "1")) {
    bad |= bd_mesh("two-blobs", LIFT_TOPO_TRI, 8, runs, budget, threads);
    bad |= bd_mesh("two-blobs", LIFT_TOPO_QUAD, 9, runs, budget, threads);
  }
  return bad;
}
