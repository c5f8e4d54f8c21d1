/* b_codec.c -- the sublift side of the Draco comparison (issue 6): every applicable scheme through the
 * public API (codec/sublift.h), on integer PLY meshes. Each stream is decoded and compared with the
 * input as sets (positions as a multiset, faces as position tuples up to rotation, orientation kept)
 * before any figure is printed, exactly as bench/bx_draco.cpp does for Draco.
 *
 * Output: CSV rows on stdout in bx_draco's schema:
 *   codec,mesh,V,F,scheme,level,bytes,enc_ms,dec_ms,enc_kib,dec_kib,verified
 * level is the number of refinement levels the encoder found. --best adds the encoder's exhaustive
 * search (sl_cParams.best), which is slow. Schemes the mesh does not admit
 * (SL_ERR_TOPOLOGY / SL_ERR_PARAM) are skipped (with a note on stderr under -v). */
#include "bench_util.h" /* first: it defines _GNU_SOURCE (qsort_r, fork) */

#include "sublift.h"

typedef struct {
  int width; /* ints per record: degree, then 3 per corner, zero padded */
  size_t n;
  int32_t *rec;
} bc_Soup;

static int bc_cmpRec(const void *a, const void *b, void *w) {
  const int32_t *x = (const int32_t *)a, *y = (const int32_t *)b;
  for (int i = 0; i < *(const int *)w; i++)
    if (x[i] != y[i]) return x[i] < y[i] ? -1 : 1;
  return 0;
}

/* Canonical soup of a mesh: each face rotated to start at its lexicographically smallest corner
 * sequence, then all records sorted. Returns 0 or -1 (memory). */
static int bc_soup(bc_Soup *s, const int32_t *pos, uint32_t nf, const uint32_t *fs, const uint32_t *fi, int width) {
  s->width = width;
  s->n = nf;
  s->rec = (int32_t *)calloc((size_t)nf * (size_t)width + 1, sizeof(int32_t));
  if (!s->rec) return -1;
  for (uint32_t f = 0; f < nf; f++) {
    const int deg = (int)(fs[f + 1] - fs[f]);
    const uint32_t *c = fi + fs[f];
    int32_t *r = s->rec + (size_t)f * (size_t)width;
    if (3 * deg + 1 > width) return -1;
    int best = 0, three = 3;
    for (int rot = 1; rot < deg; rot++) {
      int cmp = 0;
      for (int k = 0; k < deg && !cmp; k++)
        cmp = bc_cmpRec(pos + 3 * (size_t)c[(rot + k) % deg], pos + 3 * (size_t)c[(best + k) % deg], &three);
      if (cmp < 0) best = rot;
    }
    r[0] = deg;
    for (int k = 0; k < deg; k++) memcpy(r + 1 + 3 * k, pos + 3 * (size_t)c[(best + k) % deg], 3 * sizeof(int32_t));
  }
  qsort_r(s->rec, nf, (size_t)width * sizeof(int32_t), bc_cmpRec, &s->width);
  return 0;
}

static int32_t *bc_sortedPos(const int32_t *pos, uint32_t nv) {
  int32_t *p = (int32_t *)malloc(sizeof(int32_t) * 3 * ((size_t)nv + 1));
  if (!p) return NULL;
  memcpy(p, pos, sizeof(int32_t) * 3 * (size_t)nv);
  int w = 3;
  qsort_r(p, nv, 3 * sizeof(int32_t), bc_cmpRec, &w);
  return p;
}

typedef struct {
  const bn_Mesh *in;
  sl_Mesh m;
  sl_cParams cp;
  sl_encodeInfo info;
  unsigned char *dst;
  size_t cap, size;
  int rc;
  char why[256];
} bc_Job;

static int bc_encode(void *ctx) {
  bc_Job *j = (bc_Job *)ctx;
  j->rc = sl_compress(j->dst, j->cap, &j->size, &j->m, &j->cp, &j->info, j->why, sizeof j->why);
  return j->rc < 0;
}

static int bc_decode(void *ctx) {
  bc_Job *j = (bc_Job *)ctx;
  sl_Mesh out;
  memset(&out, 0, sizeof out);
  j->rc = sl_decompress(&out, j->dst, j->size, NULL);
  sl_freeMesh(&out);
  return j->rc < 0;
}

/* Decodes j's stream and compares it with the input; returns NULL if equal, else a reason. */
static const char *bc_verify(bc_Job *j, const int32_t *refPos, const bc_Soup *refSoup) {
  sl_Mesh out;
  memset(&out, 0, sizeof out);
  const char *why = NULL;
  int32_t *sp = NULL;
  bc_Soup s = {0, 0, NULL};
  int rc = sl_decompress(&out, j->dst, j->size, NULL);
  if (rc < 0) why = sl_errorName(rc);
  else if (out.vertexCount != j->in->nv) why = "vertex count differs";
  else if (out.faceCount != j->in->nf) why = "face count differs";
  else if (!(sp = bc_sortedPos(out.pos, out.vertexCount))) why = "out of memory";
  else if (memcmp(sp, refPos, sizeof(int32_t) * 3 * (size_t)out.vertexCount)) why = "vertex positions differ";
  else {
    for (uint32_t f = 0; f < out.faceCount && !why; f++) {
      if (out.faceStart[f + 1] < out.faceStart[f] || 3 * (int)(out.faceStart[f + 1] - out.faceStart[f]) + 1 > refSoup->width)
        why = "face degree not in the input";
      for (uint32_t k = out.faceStart[f]; k < out.faceStart[f + 1] && !why; k++)
        if (out.faceIndex[k] >= out.vertexCount) why = "face index out of range";
    }
    if (!why && bc_soup(&s, out.pos, out.faceCount, out.faceStart, out.faceIndex, refSoup->width)) why = "out of memory";
    if (!why && memcmp(s.rec, refSoup->rec, sizeof(int32_t) * (size_t)refSoup->width * refSoup->n)) why = "faces differ";
  }
  free(sp);
  free(s.rec);
  sl_freeMesh(&out);
  return why;
}

typedef struct { const char *name; int scheme, best; } bc_Variant;

static int bc_benchMesh(const char *name, const bn_Mesh *in, int runs, double budget, int mem, int verbose,
                        int withBest) {
  uint32_t maxDeg = 3;
  for (uint32_t f = 0; f < in->nf; f++)
    if (in->faceStart[f + 1] - in->faceStart[f] > maxDeg) maxDeg = in->faceStart[f + 1] - in->faceStart[f];
  int32_t *refPos = bc_sortedPos(in->pos, in->nv);
  bc_Soup ref = {0, 0, NULL};
  if (!refPos || bc_soup(&ref, in->pos, in->nf, in->faceStart, in->faceIdx, 3 * (int)maxDeg + 1)) {
    fprintf(stderr, "b_codec: %s: out of memory\n", name);
    free(refPos);
    free(ref.rec);
    return 1;
  }
  static const bc_Variant k_variants[] = {
    {"linear", SL_SCHEME_LINEAR, 0}, {"cubic", SL_SCHEME_CUBIC, 0}, {"quintic", SL_SCHEME_QUINTIC, 0},
    {"catmull-clark", SL_SCHEME_CATMULL_CLARK, 0}, {"loop", SL_SCHEME_LOOP, 0}, {"doo-sabin", SL_SCHEME_DOO_SABIN, 0},
    {"interp-quad", SL_SCHEME_INTERP_QUAD, 0}, {"interp-tri", SL_SCHEME_INTERP_TRI, 0},
    {"interp-dual", SL_SCHEME_INTERP_DUAL, 0},
    {"auto", SL_SCHEME_AUTO, 0}, {"auto-best", SL_SCHEME_AUTO, 1}};
  int bad = 0;
  bc_Job j;
  memset(&j, 0, sizeof j);
  j.in = in;
  j.m.vertexCount = in->nv;
  j.m.pos = in->pos;
  j.m.faceCount = in->nf;
  j.m.faceStart = in->faceStart;
  j.m.faceIndex = in->faceIdx;
  j.cap = sl_compressBound(&j.m);
  j.dst = (unsigned char *)malloc(j.cap ? j.cap : 1);
  if (!j.dst) { fprintf(stderr, "b_codec: %s: out of memory\n", name); bad = 1; goto done; }
  for (size_t v = 0; v < sizeof k_variants / sizeof k_variants[0]; v++) {
    const bc_Variant *var = &k_variants[v];
    if (var->best && !withBest) continue;
    sl_defaultCParams(&j.cp);
    j.cp.scheme = var->scheme;
    j.cp.best = var->best;
    if (bc_encode(&j)) {
      if (j.rc == SL_ERR_TOPOLOGY || j.rc == SL_ERR_PARAM) {
        if (verbose) fprintf(stderr, "b_codec: %s: %s not applicable (%s: %s)\n", name, var->name, sl_errorName(j.rc), j.why);
      } else {
        fprintf(stderr, "b_codec: %s: %s: encode failed: %s: %s\n", name, var->name, sl_errorName(j.rc), j.why);
        bad++;
      }
      continue;
    }
    const int levels = j.info.levels;
    const char *why = bc_verify(&j, refPos, &ref);
    if (why) {
      fprintf(stderr, "b_codec: %s: %s: not lossless: %s\n", name, var->name, why);
      printf("sublift,%s,%u,%u,%s,%d,%zu,,,,,0\n", name, in->nv, in->nf, var->name, levels, j.size);
      bad++;
      continue;
    }
    const size_t size = j.size;
    const double encMs = bn_bestMs(bc_encode, &j, runs, budget);
    const double decMs = bn_bestMs(bc_decode, &j, runs, budget);
    const long encK = mem ? bn_peakKiB(bc_encode, &j) : -1;
    const long decK = mem ? bn_peakKiB(bc_decode, &j) : -1;
    if (j.size != size) { fprintf(stderr, "b_codec: %s: %s: encoder is not deterministic\n", name, var->name); bad++; }
    printf("sublift,%s,%u,%u,%s,%d,%zu,%.3f,%.3f,%ld,%ld,1\n", name, in->nv, in->nf, var->name, levels, size, encMs,
           decMs, encK, decK);
    fflush(stdout);
  }
done:
  free(j.dst);
  free(refPos);
  free(ref.rec);
  return bad;
}

int main(int argc, char **argv) {
  int runs = 10, mem = 1, header = 1, verbose = 0, withBest = 0, i = 1;
  double budget = 1.0;
  for (; i < argc && argv[i][0] == '-'; i++) {
    if (!strcmp(argv[i], "-n") && i + 1 < argc) runs = atoi(argv[++i]) > 0 ? atoi(argv[i]) : 1;
    else if (!strcmp(argv[i], "-t") && i + 1 < argc) budget = atof(argv[++i]);
    else if (!strcmp(argv[i], "--no-mem")) mem = 0;
    else if (!strcmp(argv[i], "--no-header")) header = 0;
    else if (!strcmp(argv[i], "-v")) verbose = 1;
    else if (!strcmp(argv[i], "--best")) withBest = 1;
    else break;
  }
  if (i == argc) {
    fprintf(stderr, "usage: b_codec [-n RUNS] [-t SECONDS] [--no-mem] [--no-header] [-v] [--best] [NAME=]mesh.ply ...\n");
    return 2;
  }
  if (header) printf("codec,mesh,V,F,scheme,level,bytes,enc_ms,dec_ms,enc_kib,dec_kib,verified\n");
  int bad = 0;
  for (; i < argc; i++) {
    char name[256], err[512];
    const char *path = argv[i], *eq = strchr(argv[i], '=');
    if (eq) {
      snprintf(name, sizeof name, "%.*s", (int)(eq - argv[i]), argv[i]);
      path = eq + 1;
    } else {
      const char *b = strrchr(path, '/');
      snprintf(name, sizeof name, "%s", b ? b + 1 : path);
      size_t l = strlen(name);
      if (l > 4 && !strcmp(name + l - 4, ".ply")) name[l - 4] = 0;
    }
    bn_Mesh m;
    if (bn_readPly(path, &m, err, sizeof err)) { fprintf(stderr, "b_codec: %s\n", err); bad++; continue; }
    bad += bc_benchMesh(name, &m, runs, budget, mem, verbose, withBest);
    bn_free(&m);
  }
  return bad ? 1 : 0;
}
