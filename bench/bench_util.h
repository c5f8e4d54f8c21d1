/* bench_util.h -- helpers shared by the benchmark programs (bench/b_*.c in C, bench/bx_*.cpp in C++):
 * a small PLY reader for integer meshes, a monotonic clock, and peak-memory measurement of one call.
 * Header-only (static inline) because the Makefile links each bench program from one source file.
 *
 * PLY: ascii or binary_little_endian; element "vertex" with integer x, y, z (any integer PLY type;
 * float positions are rejected: this bench is about lossless integer meshes); element "face" with a
 * list property vertex_indices/vertex_index, degree 3..BN_MAX_DEGREE. Other elements/properties are
 * skipped. Counts are checked against the file size before anything is allocated. */
#ifndef BENCH_UTIL_H
#define BENCH_UTIL_H

/* fork, pipe, clock_gettime, malloc_trim: include this header before any system header. */
#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif

#include <errno.h>
#include <malloc.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define BN_MAX_DEGREE 64u
#define BN_MAX_VERTICES (1u << 28)

typedef struct {
  uint32_t nv, nf;
  int32_t *pos;        /* 3*nv */
  uint32_t *faceStart; /* nf+1 */
  uint32_t *faceIdx;   /* faceStart[nf] */
} bn_Mesh;

static inline void bn_free(bn_Mesh *m) {
  free(m->pos);
  free(m->faceStart);
  free(m->faceIdx);
  memset(m, 0, sizeof *m);
}

/* The whole file into a malloc'd buffer (*data, free() it); 0, or -1 if it cannot be read. */
static inline int bn_readFile(const char *path, unsigned char **data, size_t *size) {
  FILE *f = fopen(path, "rb");
  long n = -1;
  if (f && fseek(f, 0, SEEK_END) == 0) n = ftell(f);
  unsigned char *buf = n >= 0 ? (unsigned char *)malloc((size_t)n + 1) : NULL;
  int ok = buf && fseek(f, 0, SEEK_SET) == 0 && fread(buf, 1, (size_t)n, f) == (size_t)n;
  if (f) fclose(f);
  if (!ok) {
    free(buf);
    return -1;
  }
  *data = buf;
  *size = (size_t)n;
  return 0;
}

static inline double bn_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* PLY scalar types: size in bytes, 0 if unknown; *isInt set for integer types. */
static inline int bn_plyType(const char *s, int *isInt, int *isSigned) {
  static const struct { const char *name; int size, isInt, isSigned; } k[] = {
    {"char", 1, 1, 1},  {"int8", 1, 1, 1},    {"uchar", 1, 1, 0},  {"uint8", 1, 1, 0},
    {"short", 2, 1, 1}, {"int16", 2, 1, 1},   {"ushort", 2, 1, 0}, {"uint16", 2, 1, 0},
    {"int", 4, 1, 1},   {"int32", 4, 1, 1},   {"uint", 4, 1, 0},   {"uint32", 4, 1, 0},
    {"float", 4, 0, 1}, {"float32", 4, 0, 1}, {"double", 8, 0, 1}, {"float64", 8, 0, 1}};
  for (size_t i = 0; i < sizeof k / sizeof k[0]; i++)
    if (!strcmp(s, k[i].name)) { *isInt = k[i].isInt; *isSigned = k[i].isSigned; return k[i].size; }
  return 0;
}

/* Little-endian binary scalar -> int64 (integers) or double. */
static inline int64_t bn_getInt(const unsigned char *p, int size, int isSigned) {
  uint64_t u = 0;
  for (int i = 0; i < size; i++) u |= (uint64_t)p[i] << (8 * i);
  if (isSigned && size < 8 && (u >> (8 * size - 1)) & 1u) return (int64_t)u - ((int64_t)1 << (8 * size));
  return (int64_t)u;
}

typedef struct { int size, isInt, isSigned, isList, listSize, listSigned; int role; } bn_Prop;
enum { BN_SKIP = 0, BN_X, BN_Y, BN_Z, BN_FACE };
typedef struct { char name[64]; uint64_t count; int nprop; bn_Prop prop[32]; } bn_Elem;

/* Reads an integer PLY mesh; returns 0, or -1 with a one-line reason in err. */
static inline int bn_readPly(const char *path, bn_Mesh *out, char *err, size_t errCap) {
  memset(out, 0, sizeof *out);
  FILE *f = fopen(path, "rb");
  if (!f) { snprintf(err, errCap, "%s: %s", path, strerror(errno)); return -1; }
  unsigned char *buf = NULL;
  long fsize = -1;
  if (fseek(f, 0, SEEK_END) == 0) fsize = ftell(f);
  if (fsize < 0 || fseek(f, 0, SEEK_SET) != 0) { fclose(f); snprintf(err, errCap, "%s: cannot size file", path); return -1; }
  buf = (unsigned char *)malloc((size_t)fsize + 1);
  if (!buf || fread(buf, 1, (size_t)fsize, f) != (size_t)fsize) {
    free(buf); fclose(f); snprintf(err, errCap, "%s: read failed", path); return -1;
  }
  fclose(f);
  buf[fsize] = 0;
  size_t n = (size_t)fsize, at = 0;
  bn_Elem el[8];
  int nel = 0, binary = -1, ok = 0, sawPly = 0;
  char line[512];
#define BN_FAIL(...) do { snprintf(err, errCap, __VA_ARGS__); goto fail; } while (0)
  for (;;) { /* header */
    size_t e = at;
    while (e < n && buf[e] != '\n') e++;
    if (e >= n) BN_FAIL("%s: truncated PLY header", path);
    size_t len = e - at;
    if (len >= sizeof line) BN_FAIL("%s: PLY header line too long", path);
    memcpy(line, buf + at, len);
    line[len] = 0;
    if (len && line[len - 1] == '\r') line[len - 1] = 0;
    at = e + 1;
    char w[4][64] = {{0}};
    int nw = sscanf(line, "%63s %63s %63s %63s", w[0], w[1], w[2], w[3]);
    if (!sawPly) {
      if (strcmp(line, "ply")) BN_FAIL("%s: not a PLY file", path);
      sawPly = 1;
      continue;
    }
    if (nw <= 0 || !strcmp(w[0], "comment") || !strcmp(w[0], "obj_info")) continue;
    if (!strcmp(w[0], "end_header")) break;
    if (!strcmp(w[0], "format")) {
      if (!strcmp(w[1], "ascii")) binary = 0;
      else if (!strcmp(w[1], "binary_little_endian")) binary = 1;
      else BN_FAIL("%s: unsupported PLY format '%s'", path, w[1]);
    } else if (!strcmp(w[0], "element") && nw >= 3) {
      if (nel == 8) BN_FAIL("%s: too many PLY elements", path);
      char *end;
      errno = 0;
      unsigned long long c = strtoull(w[2], &end, 10);
      if (*end || errno || w[2][0] == '-') BN_FAIL("%s: bad element count '%s'", path, w[2]);
      memset(&el[nel], 0, sizeof el[nel]);
      snprintf(el[nel].name, sizeof el[nel].name, "%s", w[1]);
      el[nel].count = c;
      nel++;
    } else if (!strcmp(w[0], "property") && nel > 0) {
      bn_Elem *E = &el[nel - 1];
      if (E->nprop == 32) BN_FAIL("%s: too many properties", path);
      bn_Prop *P = &E->prop[E->nprop++];
      memset(P, 0, sizeof *P);
      const char *pname;
      if (!strcmp(w[1], "list")) {
        int li = 0, ls = 0;
        P->isList = 1;
        P->listSize = bn_plyType(w[2], &li, &ls);
        P->size = bn_plyType(w[3], &P->isInt, &P->listSigned);
        P->isSigned = P->listSigned;
        if (!P->listSize || !li || !P->size || !P->isInt) BN_FAIL("%s: unsupported list property", path);
        pname = line + strlen(line);
        while (pname > line && pname[-1] != ' ') pname--;
        if (!strcmp(E->name, "face") && (!strcmp(pname, "vertex_indices") || !strcmp(pname, "vertex_index")))
          P->role = BN_FACE;
      } else {
        P->size = bn_plyType(w[1], &P->isInt, &P->isSigned);
        if (!P->size) BN_FAIL("%s: unknown PLY type '%s'", path, w[1]);
        pname = w[2];
        if (!strcmp(E->name, "vertex")) {
          if (!strcmp(pname, "x")) P->role = BN_X;
          if (!strcmp(pname, "y")) P->role = BN_Y;
          if (!strcmp(pname, "z")) P->role = BN_Z;
          if (P->role && !P->isInt) BN_FAIL("%s: vertex %s is not an integer property", path, pname);
        }
      }
    } else {
      BN_FAIL("%s: unexpected PLY header line '%.200s'", path, line);
    }
  }
  if (binary < 0) BN_FAIL("%s: PLY format line missing", path);
  {
    int vi = -1, fi = -1;
    for (int i = 0; i < nel; i++) {
      if (!strcmp(el[i].name, "vertex")) vi = i;
      if (!strcmp(el[i].name, "face")) fi = i;
    }
    if (vi < 0 || fi < 0) BN_FAIL("%s: needs vertex and face elements", path);
    int have = 0;
    for (int p = 0; p < el[vi].nprop; p++) have |= 1 << el[vi].prop[p].role;
    if ((have & 14) != 14) BN_FAIL("%s: vertex needs integer x, y, z", path);
    int hasFace = 0;
    for (int p = 0; p < el[fi].nprop; p++) hasFace |= el[fi].prop[p].role == BN_FACE;
    if (!hasFace) BN_FAIL("%s: face element has no vertex_indices list", path);
    /* Every vertex and face takes at least 1 byte (binary) or 2 bytes (ascii): bound counts by file size. */
    uint64_t rest = n - at, minb = binary ? 1 : 2;
    if (el[vi].count > BN_MAX_VERTICES || el[vi].count * minb > rest || el[fi].count * minb > rest)
      BN_FAIL("%s: element counts exceed the file size or limits", path);
    out->nv = (uint32_t)el[vi].count;
    out->nf = (uint32_t)el[fi].count;
    out->pos = (int32_t *)malloc(sizeof(int32_t) * 3 * (out->nv ? out->nv : 1));
    out->faceStart = (uint32_t *)malloc(sizeof(uint32_t) * (out->nf + 1));
    size_t idxCap = 3 * (size_t)out->nf + 16, nidx = 0;
    out->faceIdx = (uint32_t *)malloc(sizeof(uint32_t) * idxCap);
    if (!out->pos || !out->faceStart || !out->faceIdx) BN_FAIL("%s: out of memory", path);
    out->faceStart[0] = 0;
    char *tp = (char *)buf + at; /* ascii cursor */
    for (int ei = 0; ei < nel; ei++) {
      bn_Elem *E = &el[ei];
      for (uint64_t r = 0; r < E->count; r++) {
        for (int p = 0; p < E->nprop; p++) {
          bn_Prop *P = &E->prop[p];
          int64_t cnt = 1;
          if (P->isList) {
            if (binary) {
              if (at + (size_t)P->listSize > n) BN_FAIL("%s: truncated PLY body", path);
              cnt = bn_getInt(buf + at, P->listSize, 0);
              at += (size_t)P->listSize;
            } else {
              char *end;
              cnt = strtoll(tp, &end, 10);
              if (end == tp) BN_FAIL("%s: bad list count in PLY body", path);
              tp = end;
            }
            if (cnt < 0 || (binary && (uint64_t)cnt * (uint64_t)P->size > n - at))
              BN_FAIL("%s: truncated PLY body", path);
            if (P->role == BN_FACE && (cnt < 3 || cnt > (int64_t)BN_MAX_DEGREE))
              BN_FAIL("%s: face %llu has degree %lld (3..%u supported)", path, (unsigned long long)r,
                      (long long)cnt, BN_MAX_DEGREE);
          }
          for (int64_t k = 0; k < cnt; k++) {
            int64_t iv = 0;
            if (binary) {
              if (at + (size_t)P->size > n) BN_FAIL("%s: truncated PLY body", path);
              if (P->isInt) iv = bn_getInt(buf + at, P->size, P->isSigned);
              at += (size_t)P->size;
            } else {
              char *end;
              if (P->isInt) iv = strtoll(tp, &end, 10);
              else (void)strtod(tp, &end);
              if (end == tp) BN_FAIL("%s: bad number in PLY body", path);
              tp = end;
            }
            if (P->role >= BN_X && P->role <= BN_Z) {
              if (iv < INT32_MIN || iv > INT32_MAX) BN_FAIL("%s: coordinate out of int32 range", path);
              out->pos[3 * r + (uint64_t)(P->role - BN_X)] = (int32_t)iv;
            } else if (P->role == BN_FACE) {
              if (iv < 0 || iv >= (int64_t)out->nv) BN_FAIL("%s: face %llu: index %lld out of range", path,
                                                          (unsigned long long)r, (long long)iv);
              if (nidx == idxCap) {
                idxCap *= 2;
                uint32_t *t = (uint32_t *)realloc(out->faceIdx, sizeof(uint32_t) * idxCap);
                if (!t) BN_FAIL("%s: out of memory", path);
                out->faceIdx = t;
              }
              out->faceIdx[nidx++] = (uint32_t)iv;
            }
          }
        }
        if (!strcmp(E->name, "face")) out->faceStart[r + 1] = (uint32_t)nidx;
      }
    }
    ok = 1;
  }
fail:
#undef BN_FAIL
  free(buf);
  if (!ok) { bn_free(out); return -1; }
  return 0;
}

/* Writes an integer mesh as binary little-endian PLY (int32 x/y/z, list uchar int faces). */
static inline int bn_writePly(const char *path, const bn_Mesh *m, const char *comment) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  fprintf(f, "ply\nformat binary_little_endian 1.0\n");
  if (comment) fprintf(f, "comment %s\n", comment);
  fprintf(f, "element vertex %u\nproperty int x\nproperty int y\nproperty int z\n"
             "element face %u\nproperty list uchar int vertex_indices\nend_header\n", m->nv, m->nf);
  for (uint32_t i = 0; i < 3 * m->nv; i++) {
    uint32_t u = (uint32_t)m->pos[i];
    unsigned char b[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16), (unsigned char)(u >> 24)};
    fwrite(b, 1, 4, f);
  }
  for (uint32_t fi = 0; fi < m->nf; fi++) {
    unsigned char d = (unsigned char)(m->faceStart[fi + 1] - m->faceStart[fi]);
    fwrite(&d, 1, 1, f);
    for (uint32_t k = m->faceStart[fi]; k < m->faceStart[fi + 1]; k++) {
      uint32_t u = m->faceIdx[k];
      unsigned char b[4] = {(unsigned char)u, (unsigned char)(u >> 8), (unsigned char)(u >> 16), (unsigned char)(u >> 24)};
      fwrite(b, 1, 4, f);
    }
  }
  return fclose(f) ? -1 : 0;
}

/* Peak memory of one call: run fn(ctx) once in a forked child (after returning freed heap to the
 * OS, so the child cannot reuse it silently) and report the growth of the child's peak RSS in KiB.
 * Returns -1 if the measurement failed (or fn returned non-zero in the child). */
static inline long bn_peakKiB(int (*fn)(void *ctx), void *ctx) {
  int fd[2];
  fflush(NULL);
  malloc_trim(0);
  if (pipe(fd)) return -1;
  pid_t pid = fork();
  if (pid < 0) { close(fd[0]); close(fd[1]); return -1; }
  if (pid == 0) {
    struct rusage a, b;
    close(fd[0]);
    getrusage(RUSAGE_SELF, &a);
    int r = fn(ctx);
    getrusage(RUSAGE_SELF, &b);
    long d = r ? -1 : b.ru_maxrss - a.ru_maxrss;
    if (write(fd[1], &d, sizeof d) != (ssize_t)sizeof d) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  long d = -1;
  if (read(fd[0], &d, sizeof d) != (ssize_t)sizeof d) d = -1;
  close(fd[0]);
  int st;
  while (waitpid(pid, &st, 0) < 0 && errno == EINTR) {}
  return d;
}

/* Best-of-N timing after one warm-up call: at most maxRuns timed calls, stopping once budget seconds
 * have been spent -- but not before min(maxRuns, 5) calls (the minimum filters out a loaded machine's
 * slow slices) unless those would take more than 5 budgets (slow calls: one timed run is enough).
 * Returns the best time in ms, or -1 if fn failed. */
static inline double bn_bestMs(int (*fn)(void *ctx), void *ctx, int maxRuns, double budget) {
  if (fn(ctx)) return -1;
  double best = 1e300, spent = 0;
  for (int i = 0; i < maxRuns && (i == 0 || spent < budget || (i < 5 && spent < 5 * budget)); i++) {
    double t0 = bn_now();
    if (fn(ctx)) return -1;
    double dt = bn_now() - t0;
    spent += dt;
    if (dt < best) best = dt;
  }
  return best * 1e3;
}

/* bn_bestMs of two calls timed alternately (a warm-up each, then a b, b a, a b, ...: neither always runs first):
 * both minima come from the same stretch of time, so their ratio holds on a machine whose speed drifts between
 * runs. Returns 0, or -1 if a call failed; *msA and *msB get the best times in milliseconds. */
static inline int bn_pairedBestMs(int (*fa)(void *ctx), void *ca, int (*fb)(void *ctx), void *cb, int maxRuns,
                                  double budget, double *msA, double *msB) {
  if (fa(ca) || fb(cb)) return -1;
  double ba = 1e300, bb = 1e300, spent = 0;
  for (int i = 0; i < maxRuns && (i == 0 || spent < 2 * budget || (i < 5 && spent < 10 * budget)); i++) {
    for (int k = 0; k < 2; k++) {
      const int a = (k == 0) == (i % 2 == 0);
      double t0 = bn_now();
      if (a ? fa(ca) : fb(cb)) return -1;
      double dt = bn_now() - t0;
      spent += dt;
      if (a && dt < ba) ba = dt;
      if (!a && dt < bb) bb = dt;
    }
  }
  *msA = ba * 1e3;
  *msB = bb * 1e3;
  return 0;
}

#endif
