/* t_volume.c -- volumes and automatic base meshes: INRIMAGE parsing (every type, both byte orders, plain and
 * gzip), raw grids, hostile headers, tricubic interpolation (reproduces voxels and quadratics, C1), smoothing,
 * label distance fields, rm_autoBase on analytic fields (components, genus, closed oriented manifolds).
 *
 * `t_volume --liver FILE [SMOOTH [FACES:LEVELS ...]]` runs the liver acceptance instead (tests/sh_liver.sh);
 * `t_volume --open FILE` only reads an INRIMAGE file (exit 0 if it can). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef SL_HAVE_ZLIB
#include <zlib.h>
#endif
#include "remesh.h"
#include "test.h"

static char g_dir[256];

static const char *g_names[64];
static int g_nNames;

/* path of a scratch file in the test's private directory (remembered for clean-up) */
static const char *tmpPath(const char *name) {
  static char buf[4][512];
  static int k = 0;
  int known = 0;
  for (int i = 0; i < g_nNames; i++) known |= !strcmp(g_names[i], name);
  if (!known && g_nNames < 64) g_names[g_nNames++] = name;
  k = (k + 1) & 3;
  snprintf(buf[k], sizeof buf[k], "%s/%s", g_dir, name);
  return buf[k];
}

/* ---- writers -------------------------------------------------------------------------------------------- */
static int writeBytes(const char *path, const void *a, size_t na, const void *b, size_t nb, int gz) {
  if (gz) {
#ifdef SL_HAVE_ZLIB
    gzFile z = gzopen(path, "wb");
    if (!z) return -1;
    if (na && gzwrite(z, a, (unsigned)na) != (int)na) { gzclose(z); return -1; }
    if (nb && gzwrite(z, b, (unsigned)nb) != (int)nb) { gzclose(z); return -1; }
    return gzclose(z) == Z_OK ? 0 : -1;
#else
    return -1;
#endif
  }
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  int ok = (!na || fwrite(a, 1, na, f) == na) && (!nb || fwrite(b, 1, nb, f) == nb);
  return fclose(f) == 0 && ok ? 0 : -1;
}

/* INRIMAGE header: `lines` (each ending in \n), padded with newlines to `size` bytes (a multiple of 256),
 * ending in ##}\n. */
static size_t makeHeader(char *h, size_t size, const char *lines) {
  memset(h, '\n', size);
  size_t n = (size_t)snprintf(h, size, "#INRIMAGE-4#{\n%s", lines);
  h[n] = '\n';
  memcpy(h + size - 4, "##}\n", 4);
  return size;
}

typedef struct {
  const char *type; int bits; int isFloat, isSigned;
} t_VoxType;

static void putVoxel(unsigned char *dst, const t_VoxType *vt, double v, int big) {
  unsigned char b[8];
  uint64_t u = 0;
  const int n = vt->bits / 8;
  if (vt->isFloat && n == 4) { float f = (float)v; uint32_t w; memcpy(&w, &f, 4); u = w; }
  else if (vt->isFloat) memcpy(&u, &v, 8);
  else if (vt->isSigned) u = (uint64_t)(int64_t)v;
  else u = (uint64_t)v;
  for (int i = 0; i < n; i++) b[i] = (unsigned char)(u >> (8 * i));
  for (int i = 0; i < n; i++) dst[i] = big ? b[n - 1 - i] : b[i];
}

/* deterministic voxel values representable in the type */
static double voxValue(const t_VoxType *vt, unsigned long long *s) {
  uint64_t r = t_rand(s);
  if (vt->isFloat) return (double)(int64_t)(r % 20001 - 10000) / 64.0;
  if (vt->bits == 8) return vt->isSigned ? (double)((int)(r % 256) - 128) : (double)(r % 256);
  if (vt->bits == 16) return vt->isSigned ? (double)((int)(r % 65536) - 32768) : (double)(r % 65536);
  return vt->isSigned ? (double)((int64_t)(r % 2000001) - 1000000) : (double)(r % 4000000);
}

/* Checks the field of vol at every voxel centre against vals, for both interpolants. */
static int fieldMatches(const rm_Volume *vol, const uint32_t d[3], const double sp[3], const double *vals) {
  int ok = 1;
  for (int interp = 0; interp < 2; interp++) {
    rm_Field f;
    mesh_Err err;
    if (rm_volumeField(vol, interp, 0, &f, &err)) return 0;
    for (int a = 0; a < 3; a++)
      if (fabs(f.bbox[a]) > 0 || fabs(f.bbox[3 + a] - (d[a] - 1) * sp[a]) > 1e-12) ok = 0;
    double mn = sp[0];
    for (int a = 1; a < 3; a++) mn = sp[a] < mn ? sp[a] : mn;
    if (f.unit != mn) ok = 0;
    for (uint32_t k = 0; k < d[2]; k++)
      for (uint32_t j = 0; j < d[1]; j++)
        for (uint32_t i = 0; i < d[0]; i++) {
          double p[3] = {i * sp[0], j * sp[1], k * sp[2]}, v, g[3];
          const double want = vals[i + d[0] * (j + d[1] * k)];
          if (f.eval(&f, p, &v, g) || fabs(v - want) > 1e-9 * (1 + fabs(want))) ok = 0;
        }
    rm_freeField(&f);
  }
  return ok;
}

/* ---- INRIMAGE ------------------------------------------------------------------------------------------- */
static void testInrTypes(t_Counts *tc) {
  static const t_VoxType types[] = {
    {"unsigned fixed", 8, 0, 0}, {"unsigned fixed", 16, 0, 0}, {"signed fixed", 16, 0, 1},
    {"signed fixed", 8, 0, 1}, {"unsigned fixed", 32, 0, 0}, {"float", 32, 1, 0}, {"float", 64, 1, 0}};
  const uint32_t d[3] = {5, 4, 3};
  const double sp[3] = {0.5, 0.75, 2.0};
  const size_t n = 5 * 4 * 3;
  unsigned long long s = 11;
  int cases = 0;
  for (size_t t = 0; t < sizeof types / sizeof types[0]; t++)
    for (int big = 0; big < 3; big++)     /* 0: CPU=decm, 1: CPU=sgi, 2: no CPU line (little-endian) */
      for (int gz = 0; gz < 2; gz++)
        for (int hsize = 240; hsize <= 512; hsize = hsize == 240 ? 256 : 2 * hsize) { /* 240: early end */
#ifndef SL_HAVE_ZLIB
          if (gz) continue;
#endif
          const t_VoxType *vt = &types[t];
          double vals[60];
          unsigned char data[60 * 8];
          for (size_t i = 0; i < n; i++) {
            vals[i] = voxValue(vt, &s);
            putVoxel(data + i * (size_t)(vt->bits / 8), vt, vals[i], big == 1);
          }
          char lines[512], hdr[512];
          snprintf(lines, sizeof lines,
                   "XDIM=5\nYDIM=4\nZDIM=3\nVDIM=1\nTYPE=%s\nPIXSIZE=%d bits\nSCALE=2**0\n%sVX=0.5\nVY=0.75\nVZ=2\n"
                   "#a comment line\n",
                   vt->type, vt->bits, big == 0 ? "CPU=decm\n" : big == 1 ? "CPU=sgi\n" : "");
          makeHeader(hdr, (size_t)hsize, lines);
          const char *path = tmpPath(gz ? "types.inr.gz" : "types.inr");
          CHECK(tc, writeBytes(path, hdr, (size_t)hsize, data, n * (size_t)(vt->bits / 8), gz) == 0);
          rm_Volume *vol = NULL;
          mesh_Err err;
          int rc = rm_openInr(path, &vol, &err);
          CHECKF(tc, rc == 0, "type %s %d big %d gz %d: %s", vt->type, vt->bits, big, gz, err.msg);
          if (rc == 0) {
            CHECKF(tc, fieldMatches(vol, d, sp, vals), "values: type %s %d big %d gz %d", vt->type, vt->bits, big,
                   gz);
            cases++;
          }
          rm_freeVolume(vol);
        }
  CHECK(tc, cases >= 63);
}

/* A header claiming `lines`, followed by `nbytes` zero bytes: must be rejected with `code`. */
static void expectInrError(t_Counts *tc, const char *lines, size_t nbytes, int gz, int code, const char *what) {
  char hdr[256];
  makeHeader(hdr, 256, lines);
  unsigned char *zeros = calloc(nbytes + 1, 1);
  const char *path = tmpPath(gz ? "bad.inr.gz" : "bad.inr");
  CHECK(tc, zeros && writeBytes(path, hdr, 256, zeros, nbytes, gz) == 0);
  free(zeros);
  rm_Volume *vol = (rm_Volume *)&g_dir; /* must be reset to NULL */
  mesh_Err err;
  err.msg[0] = '\0';
  int rc = rm_openInr(path, &vol, &err);
  CHECKF(tc, rc == code, "%s: got %d (%s), want %d", what, rc, err.msg, code);
  CHECKF(tc, vol == NULL, "%s: volume not NULL on error", what);
  CHECKF(tc, err.msg[0] && !strchr(err.msg, '\n'), "%s: message '%s'", what, err.msg);
  if (rc == 0) rm_freeVolume(vol);
}

static void testInrHostile(t_Counts *tc) {
  const char *ok = "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n";
  for (int gz = 0; gz < 2; gz++) {
#ifndef SL_HAVE_ZLIB
    if (gz) continue;
#endif
    expectInrError(tc, ok, 63, gz, MESH_ERR_FORMAT, "short by one voxel");
    expectInrError(tc, ok, 65, gz, MESH_ERR_FORMAT, "one voxel too many");
    expectInrError(tc, ok, 0, gz, MESH_ERR_FORMAT, "no voxels at all");
    /* 10^9 voxels (under the cap) but only a few bytes: rejected without allocating for the header's claim */
    expectInrError(tc, "XDIM=1000\nYDIM=1000\nZDIM=1000\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 100, gz,
                   MESH_ERR_FORMAT, "huge claim, short data");
    expectInrError(tc, "XDIM=2048\nYDIM=1024\nZDIM=1024\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 16, gz,
                   MESH_ERR_LIMIT, "2^31 voxels");
    expectInrError(tc, "XDIM=1048577\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 16, gz, MESH_ERR_LIMIT,
                   "dimension over 2^20");
    expectInrError(tc, "XDIM=99999999999999999999\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 16, gz,
                   MESH_ERR_FORMAT, "dimension overflow");
    expectInrError(tc, "XDIM=0\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 0, gz, MESH_ERR_FORMAT,
                   "zero dimension");
    expectInrError(tc, "XDIM=-4\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 64, gz, MESH_ERR_FORMAT,
                   "negative dimension");
    expectInrError(tc, "XDIM=4\nYDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 64, gz, MESH_ERR_FORMAT, "no ZDIM");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nVDIM=3\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 192, gz,
                   MESH_ERR_FORMAT, "vector volume");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=complex\nPIXSIZE=8 bits\n", 64, gz, MESH_ERR_FORMAT, "bad TYPE");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=12 bits\n", 96, gz, MESH_ERR_FORMAT,
                   "bad PIXSIZE");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=float\nPIXSIZE=16 bits\n", 128, gz, MESH_ERR_FORMAT,
                   "half float");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nCPU=vax\n", 64, gz,
                   MESH_ERR_FORMAT, "unknown CPU");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nVX=0\n", 64, gz,
                   MESH_ERR_FORMAT, "zero spacing");
    expectInrError(tc, "XDIM=4\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\nVY=nan\n", 64, gz,
                   MESH_ERR_FORMAT, "nan spacing");
    expectInrError(tc, "XDIM=1\nYDIM=4\nZDIM=4\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n", 16, gz, MESH_ERR_FORMAT,
                   "flat volume");
  }
  mesh_Err err;
  rm_Volume *vol = NULL;
  CHECK(tc, rm_openInr(tmpPath("does-not-exist.inr"), &vol, &err) == MESH_ERR_IO && vol == NULL);
  /* wrong magic, truncated header, header without terminator */
  char junk[600];
  memset(junk, 'x', sizeof junk);
  CHECK(tc, writeBytes(tmpPath("junk.inr"), junk, sizeof junk, NULL, 0, 0) == 0);
  CHECK(tc, rm_openInr(tmpPath("junk.inr"), &vol, &err) == MESH_ERR_FORMAT && strstr(err.msg, "INRIMAGE"));
  CHECK(tc, writeBytes(tmpPath("trunc.inr"), "#INRIMAGE-4#{\nXDIM=4\n", 21, NULL, 0, 0) == 0);
  CHECK(tc, rm_openInr(tmpPath("trunc.inr"), &vol, &err) == MESH_ERR_FORMAT);
  char hdr[256];
  makeHeader(hdr, 256, "XDIM=2\nYDIM=2\nZDIM=2\nTYPE=unsigned fixed\nPIXSIZE=8 bits\n");
  memcpy(hdr + 252, "\n\n\n\n", 4);
  CHECK(tc, writeBytes(tmpPath("noend.inr"), hdr, 256, junk, 8, 0) == 0);
  CHECK(tc, rm_openInr(tmpPath("noend.inr"), &vol, &err) == MESH_ERR_FORMAT && vol == NULL);
#ifndef SL_HAVE_ZLIB
  /* gzip magic without zlib: the promised message */
  const unsigned char gzmagic[16] = {0x1f, 0x8b, 8, 0};
  CHECK(tc, writeBytes(tmpPath("x.inr.gz"), gzmagic, sizeof gzmagic, NULL, 0, 0) == 0);
  CHECK(tc, rm_openInr(tmpPath("x.inr.gz"), &vol, &err) != 0 && strstr(err.msg, "built without zlib"));
#else
  /* a corrupt gzip stream is a read error, not a crash */
  unsigned char gzbad[64];
  memset(gzbad, 0x55, sizeof gzbad);
  gzbad[0] = 0x1f;
  gzbad[1] = 0x8b;
  gzbad[2] = 8;
  gzbad[3] = 0;
  CHECK(tc, writeBytes(tmpPath("bad2.inr.gz"), gzbad, sizeof gzbad, NULL, 0, 0) == 0);
  CHECK(tc, rm_openInr(tmpPath("bad2.inr.gz"), &vol, &err) < 0 && vol == NULL);
#endif
}

/* ---- raw grids ------------------------------------------------------------------------------------------ */
static void testRaw(t_Counts *tc) {
  static const t_VoxType types[] = {{"", 8, 0, 0}, {"", 16, 0, 0}, {"", 32, 1, 0}};
  static const rm_VoxelType ids[] = {RM_VOX_UINT8, RM_VOX_UINT16, RM_VOX_FLOAT32};
  const uint32_t d[3] = {3, 5, 4};
  const double sp[3] = {1.5, 1.0, 0.25}, one[3] = {1, 1, 1};
  unsigned long long s = 5;
  for (int t = 0; t < 3; t++) {
    double vals[60];
    unsigned char data[240];
    const size_t b = (size_t)types[t].bits / 8;
    for (int i = 0; i < 60; i++) {
      vals[i] = voxValue(&types[t], &s);
      putVoxel(data + i * b, &types[t], vals[i], 0);
    }
    CHECK(tc, writeBytes(tmpPath("g.raw"), data, 60 * b, NULL, 0, 0) == 0);
    rm_Volume *vol = NULL;
    mesh_Err err;
    CHECKF(tc, rm_openRaw(tmpPath("g.raw"), d, ids[t], sp, &vol, &err) == 0, "raw type %d: %s", t, err.msg);
    if (vol) CHECK(tc, fieldMatches(vol, d, sp, vals));
    rm_freeVolume(vol);
    vol = NULL;
    CHECK(tc, rm_openRaw(tmpPath("g.raw"), d, ids[t], NULL, &vol, &err) == 0);
    if (vol) CHECK(tc, fieldMatches(vol, d, one, vals));
    rm_freeVolume(vol);
    vol = NULL;
    const uint32_t wrong[3] = {3, 5, 5};
    CHECK(tc, rm_openRaw(tmpPath("g.raw"), wrong, ids[t], sp, &vol, &err) == MESH_ERR_FORMAT && vol == NULL);
    const uint32_t fewer[3] = {3, 5, 3};
    CHECK(tc, rm_openRaw(tmpPath("g.raw"), fewer, ids[t], sp, &vol, &err) == MESH_ERR_FORMAT && vol == NULL);
  }
  rm_Volume *vol = NULL;
  mesh_Err err;
  const uint32_t zero[3] = {0, 5, 4}, huge[3] = {1u << 12, 1u << 12, 1u << 12}, d3[3] = {3, 5, 4};
  CHECK(tc, rm_openRaw(tmpPath("g.raw"), zero, RM_VOX_UINT8, NULL, &vol, &err) == MESH_ERR_LIMIT);
  CHECK(tc, rm_openRaw(tmpPath("g.raw"), huge, RM_VOX_UINT8, NULL, &vol, &err) == MESH_ERR_LIMIT);
  CHECK(tc, rm_openRaw(tmpPath("g.raw"), d3, (rm_VoxelType)9, NULL, &vol, &err) == MESH_ERR_PARAM);
  const double badSp[3] = {1, -1, 1};
  CHECK(tc, rm_openRaw(tmpPath("g.raw"), d3, RM_VOX_UINT8, badSp, &vol, &err) == MESH_ERR_FORMAT);
  CHECK(tc, rm_openRaw(tmpPath("missing.raw"), d3, RM_VOX_UINT8, NULL, &vol, &err) == MESH_ERR_IO && vol == NULL);
}

/* ---- interpolation --------------------------------------------------------------------------------------- */
static rm_Volume *floatVolume(const char *name, const uint32_t d[3], const double sp[3], const float *v) {
  if (writeBytes(tmpPath(name), v, sizeof(float) * d[0] * d[1] * d[2], NULL, 0, 0)) return NULL;
  rm_Volume *vol = NULL;
  mesh_Err err;
  if (rm_openRaw(tmpPath(name), d, RM_VOX_FLOAT32, sp, &vol, &err)) return NULL;
  return vol;
}

static double quadPoly(double x, double y, double z, double g[3]) {
  g[0] = 0.5 * x + 0.25 * y - 1;
  g[1] = 0.25 * x - 0.2 * y + 0.5 * z;
  g[2] = 0.5 * y + 0.06 * z;
  return 0.25 * x * x + 0.25 * x * y - 0.1 * y * y + 0.5 * y * z + 0.03 * z * z - x + 2;
}

static void testInterp(t_Counts *tc) {
  const uint32_t d[3] = {9, 8, 7};
  const double sp[3] = {1.0, 0.5, 2.0};
  float v[9 * 8 * 7];
  double g[3];
  /* 1. a quadratic sampled on the grid is reproduced exactly (value and gradient) away from the border */
  for (uint32_t k = 0; k < d[2]; k++)
    for (uint32_t j = 0; j < d[1]; j++)
      for (uint32_t i = 0; i < d[0]; i++) v[i + d[0] * (j + d[1] * k)] = (float)quadPoly(i * sp[0], j * sp[1], k * sp[2], g);
  /* float storage rounds the samples: compare against the polynomial of the stored values' precision */
  rm_Volume *vol = floatVolume("quad.raw", d, sp, v);
  CHECK(tc, vol != NULL);
  if (!vol) return;
  rm_Field f;
  mesh_Err err;
  CHECK(tc, rm_volumeField(vol, RM_INTERP_TRICUBIC, 0, &f, &err) == 0);
  unsigned long long s = 3;
  double maxErrV = 0, maxErrG = 0;
  for (int t = 0; t < 500; t++) {
    double p[3], val, gr[3], gq[3];
    for (int a = 0; a < 3; a++) p[a] = (1 + (double)(t_rand(&s) % 100001) / 100000.0 * (d[a] - 3.0001)) * sp[a];
    f.eval(&f, p, &val, gr);
    double q = quadPoly(p[0], p[1], p[2], gq);
    maxErrV = fmax(maxErrV, fabs(val - q));
    for (int a = 0; a < 3; a++) maxErrG = fmax(maxErrG, fabs(gr[a] - gq[a]));
  }
  CHECKF(tc, maxErrV < 1e-5 && maxErrG < 5e-5, "quadratic: value err %g, gradient err %g", maxErrV, maxErrG);
  rm_freeField(&f);
  rm_freeVolume(vol);

  /* 2. C1 on random data: value and gradient continuous across cell faces; gradient = derivative of value.
   *    The same check on the trilinear field must see gradient jumps (so the check can fail). */
  for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) v[i] = (float)((double)(t_rand(&s) % 2001) / 1000.0 - 1);
  vol = floatVolume("rand.raw", d, sp, v);
  CHECK(tc, vol != NULL);
  if (!vol) return;
  for (int interp = 0; interp < 2; interp++) {
    CHECK(tc, rm_volumeField(vol, interp, 0, &f, &err) == 0);
    double jumpV = 0, jumpG = 0, fdErr = 0;
    for (int t = 0; t < 400; t++) {
      double p[3];
      for (int a = 0; a < 3; a++) p[a] = (double)(t_rand(&s) % 100001) / 100000.0 * (d[a] - 1) * sp[a];
      const int a = t % 3;
      p[a] = (double)(t_rand(&s) % d[a]) * sp[a]; /* on a grid plane (including the border) */
      const double eps = 1e-7 * sp[a];
      double lo[3] = {p[0], p[1], p[2]}, hi[3] = {p[0], p[1], p[2]}, vl, vh, gl[3], gh[3];
      lo[a] -= eps;
      hi[a] += eps;
      f.eval(&f, lo, &vl, gl);
      f.eval(&f, hi, &vh, gh);
      jumpV = fmax(jumpV, fabs(vh - vl));
      for (int b = 0; b < 3; b++) jumpG = fmax(jumpG, fabs(gh[b] - gl[b]));
      /* central differences at a generic point */
      double q[3], vq, gq[3];
      for (int b = 0; b < 3; b++) q[b] = (0.3 + (double)(t_rand(&s) % 100001) / 100000.0 * (d[b] - 1.6)) * sp[b];
      f.eval(&f, q, &vq, gq);
      for (int b = 0; b < 3; b++) {
        const double h = 1e-6;
        double q1[3] = {q[0], q[1], q[2]}, q2[3] = {q[0], q[1], q[2]}, v1, v2, dummy[3];
        q1[b] += h;
        q2[b] -= h;
        f.eval(&f, q1, &v1, dummy);
        f.eval(&f, q2, &v2, dummy);
        fdErr = fmax(fdErr, fabs((v1 - v2) / (2 * h) - gq[b]));
      }
    }
    CHECKF(tc, jumpV < 1e-5, "interp %d: value jump %g", interp, jumpV);
    CHECKF(tc, fdErr < 1e-5, "interp %d: gradient vs differences %g", interp, fdErr);
    if (interp == RM_INTERP_TRICUBIC) CHECKF(tc, jumpG < 1e-4, "tricubic gradient jump %g", jumpG);
    else CHECKF(tc, jumpG > 1e-2, "trilinear gradient jump %g should be visible", jumpG);
    rm_freeField(&f);
  }
  /* outside the grid the border is replicated: finite values, no failure */
  CHECK(tc, rm_volumeField(vol, RM_INTERP_TRICUBIC, 0, &f, &err) == 0);
  double far[3] = {-50, 1e9, 3}, val, gr[3];
  CHECK(tc, f.eval(&f, far, &val, gr) == 0 && isfinite(val) && fabs(val) <= 2);
  double nanp[3] = {NAN, 0, 0};
  CHECK(tc, f.eval(&f, nanp, &val, gr) != 0);
  rm_freeField(&f);
  CHECK(tc, rm_volumeField(vol, 7, 0, &f, &err) == MESH_ERR_PARAM);
  CHECK(tc, rm_volumeField(vol, RM_INTERP_TRICUBIC, -1, &f, &err) == MESH_ERR_PARAM);
  CHECK(tc, rm_volumeField(vol, RM_INTERP_TRICUBIC, 1000, &f, &err) == MESH_ERR_PARAM);
  rm_freeVolume(vol);
}

static void testSmoothing(t_Counts *tc) {
  const uint32_t d[3] = {20, 12, 10};
  const double sp[3] = {1, 1, 1};
  float v[20 * 12 * 10];
  /* a ramp in x stays a ramp under a symmetric kernel (away from the x borders), and y/z are untouched */
  for (uint32_t k = 0; k < d[2]; k++)
    for (uint32_t j = 0; j < d[1]; j++)
      for (uint32_t i = 0; i < d[0]; i++) v[i + d[0] * (j + d[1] * k)] = (float)(3.0 * i - 7.0);
  rm_Volume *vol = floatVolume("ramp.raw", d, sp, v);
  CHECK(tc, vol != NULL);
  if (!vol) return;
  rm_Field f;
  mesh_Err err;
  CHECK(tc, rm_volumeField(vol, RM_INTERP_TRICUBIC, 1.2, &f, &err) == 0);
  double worst = 0;
  for (int i = 6; i <= 12; i++) {
    double p[3] = {i + 0.3, 2.7, 9.0}, val, g[3];
    f.eval(&f, p, &val, g);
    worst = fmax(worst, fabs(val - (3.0 * p[0] - 7.0)) + fabs(g[0] - 3.0) + fabs(g[1]) + fabs(g[2]));
  }
  CHECKF(tc, worst < 1e-4, "smoothed ramp error %g", worst);
  rm_freeField(&f);
  rm_freeVolume(vol);
  /* a single spike is spread out: smaller peak, same total mass */
  memset(v, 0, sizeof v);
  v[10 + 20 * (6 + 12 * 5)] = 1000;
  vol = floatVolume("spike.raw", d, sp, v);
  CHECK(tc, vol != NULL);
  if (!vol) return;
  CHECK(tc, rm_volumeField(vol, RM_INTERP_TRILINEAR, 1.0, &f, &err) == 0);
  double sum = 0, peak = 0;
  for (uint32_t k = 0; k < d[2]; k++)
    for (uint32_t j = 0; j < d[1]; j++)
      for (uint32_t i = 0; i < d[0]; i++) {
        double p[3] = {i, j, k}, val, g[3];
        f.eval(&f, p, &val, g);
        sum += val;
        peak = fmax(peak, val);
      }
  CHECKF(tc, fabs(sum - 1000) < 1e-2 && peak < 100 && peak > 10, "spike: sum %g peak %g", sum, peak);
  rm_freeField(&f);
  rm_freeVolume(vol);
}

/* ---- label fields ------------------------------------------------------------------------------------------- */
static rm_Volume *ballVolume(const char *name, uint32_t n, const double sp[3], double radius, double cx) {
  uint8_t *b = malloc((size_t)n * n * n);
  if (!b) return NULL;
  for (uint32_t k = 0; k < n; k++)
    for (uint32_t j = 0; j < n; j++)
      for (uint32_t i = 0; i < n; i++) {
        double x = i * sp[0] - cx, y = j * sp[1] - 0.5 * (n - 1) * sp[1], z = k * sp[2] - 0.5 * (n - 1) * sp[2];
        b[i + n * (j + n * k)] = x * x + y * y + z * z <= radius * radius ? 255 : 0;
      }
  const uint32_t d[3] = {n, n, n};
  rm_Volume *vol = NULL;
  mesh_Err err;
  if (writeBytes(tmpPath(name), b, (size_t)n * n * n, NULL, 0, 0) == 0) rm_openRaw(tmpPath(name), d, RM_VOX_UINT8, sp, &vol, &err);
  free(b);
  return vol;
}

static void testLabelField(t_Counts *tc) {
  const double sp[3] = {0.5, 0.5, 1.0};
  const uint32_t n = 24;
  const double c = 0.5 * (n - 1) * 0.5;
  rm_Volume *vol = ballVolume("ball.raw", n, sp, 4.0, c);
  CHECK(tc, vol != NULL);
  if (!vol) return;
  rm_Field f;
  mesh_Err err;
  CHECK(tc, rm_labelField(vol, 0.5, RM_INTERP_TRICUBIC, 0, &f, &err) == 0);
  /* along +x from the centre: F - iso ~ 4 - r (signed distance), crossing between the last inside and the
   * first outside voxel centre, gradient ~ 1 well away from the centre */
  double cz = 0.5 * (n - 1) * 1.0, last = 0;
  int crossings = 0, gradOk = 1;
  for (int s = 0; s <= 90; s++) { /* up to r = 5.4, inside the grid */
    double r = 0.06 * s, p[3] = {c + r, c, cz}, val, g[3];
    f.eval(&f, p, &val, g);
    const double fv = val - 0.5;
    if (s > 0 && (fv > 0) != (last > 0)) {
      crossings++;
      CHECKF(tc, r > 3.6 && r < 4.6, "label crossing at r = %g", r);
    }
    if (r > 1.5 && (fabs(g[0]) < 0.4 || fabs(g[0]) > 3.0)) { gradOk = 0; fprintf(stderr, "r %g g %g\n", r, g[0]); }
    last = fv;
  }
  CHECK(tc, crossings == 1);
  CHECK(tc, gradOk);
  /* far outside the ball the field still points back to it (the raw labels would be flat there) */
  double p[3] = {c + 5.5, c, cz}, val, g[3];
  f.eval(&f, p, &val, g);
  CHECK(tc, val < 0.5 - 1.0 && g[0] < -0.5);
  rm_freeField(&f);
  CHECK(tc, rm_labelField(vol, 0.5, RM_INTERP_TRICUBIC, 1.0, &f, &err) == 0);
  f.eval(&f, p, &val, g);
  CHECK(tc, val < 0.5 - 1.0 && g[0] < -0.5);
  rm_freeField(&f);
  CHECK(tc, rm_labelField(vol, NAN, RM_INTERP_TRICUBIC, 1.0, &f, &err) == MESH_ERR_PARAM);
  rm_freeVolume(vol);

  /* the distance transform against brute force, on random labels with anisotropic voxels: at voxel centres
   * (trilinear, no smoothing) F - iso = +distance to the nearest outside centre, -distance to the nearest
   * inside centre */
  const uint32_t d[3] = {11, 7, 9};
  const double asp[3] = {0.6, 1.3, 0.9};
  float lab[11 * 7 * 9];
  unsigned long long s = 77;
  for (int i = 0; i < 11 * 7 * 9; i++) lab[i] = (float)(t_rand(&s) % 100 < 12 ? 3 : 0);
  vol = floatVolume("labels.raw", d, asp, lab);
  CHECK(tc, vol != NULL);
  if (!vol) return;
  CHECK(tc, rm_labelField(vol, 1.5, RM_INTERP_TRILINEAR, 0, &f, &err) == 0);
  double worst = 0;
  for (uint32_t k = 0; k < d[2]; k++)
    for (uint32_t j = 0; j < d[1]; j++)
      for (uint32_t i = 0; i < d[0]; i++) {
        const int in = lab[i + d[0] * (j + d[1] * k)] > 1.5;
        double best = HUGE_VAL;
        for (uint32_t kk = 0; kk < d[2]; kk++)
          for (uint32_t jj = 0; jj < d[1]; jj++)
            for (uint32_t ii = 0; ii < d[0]; ii++) {
              if ((lab[ii + d[0] * (jj + d[1] * kk)] > 1.5) == in) continue;
              const double dx = ((double)ii - i) * asp[0], dy = ((double)jj - j) * asp[1], dz = ((double)kk - k) * asp[2];
              best = fmin(best, sqrt(dx * dx + dy * dy + dz * dz));
            }
        double q[3] = {i * asp[0], j * asp[1], k * asp[2]}, fv, fg[3];
        f.eval(&f, q, &fv, fg);
        worst = fmax(worst, fabs((fv - 1.5) - (in ? best : -best)));
      }
  CHECKF(tc, worst < 1e-5, "distance transform error %g", worst);
  rm_freeField(&f);
  rm_freeVolume(vol);
}

/* ---- mesh validation (independent of rm_basemesh.c) ----------------------------------------------------- */
typedef struct { uint32_t a, b, face, corner; } t_Half;
static int cmpHalf(const void *x, const void *y) {
  const t_Half *p = x, *q = y;
  if (p->a != q->a) return p->a < q->a ? -1 : 1;
  if (p->b != q->b) return p->b < q->b ? -1 : 1;
  return 0;
}
static long findHalf(const t_Half *h, size_t n, uint32_t a, uint32_t b) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = (lo + hi) / 2;
    if (h[mid].a < a || (h[mid].a == a && h[mid].b < b)) lo = mid + 1;
    else hi = mid;
  }
  return lo < n && h[lo].a == a && h[lo].b == b ? (long)lo : -1;
}
static uint32_t findRoot(uint32_t *p, uint32_t x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

/* Closed, consistently oriented 2-manifold: every directed edge once, its reverse once, every vertex used
 * and its faces a single fan. Fills components and total genus. Returns 1 if valid. */
static int validateClosed(const mesh_Mesh *m, int *components, long *genus, const char **why) {
  *why = "";
  const uint32_t nh = m->faceStart[m->nf];
  t_Half *h = malloc((size_t)(nh + 1) * sizeof *h);
  uint32_t *deg = calloc(m->nv + 1, sizeof *deg), *par = malloc((m->nv + 1) * sizeof *par);
  int ok = h && deg && par;
  for (uint32_t f = 0; ok && f < m->nf; f++) {
    const uint32_t s = m->faceStart[f], d = m->faceStart[f + 1] - s;
    if (d < 3) { ok = 0; *why = "face with < 3 corners"; }
    for (uint32_t c = 0; ok && c < d; c++) {
      uint32_t a = m->faceIdx[s + c], b = m->faceIdx[s + (c + 1) % d];
      if (a >= m->nv || b >= m->nv || a == b) { ok = 0; *why = "bad index"; break; }
      h[s + c] = (t_Half){a, b, f, c};
      deg[a]++;
    }
  }
  if (ok) qsort(h, nh, sizeof *h, cmpHalf);
  for (uint32_t i = 0; ok && i + 1 < nh; i++)
    if (h[i].a == h[i + 1].a && h[i].b == h[i + 1].b) { ok = 0; *why = "directed edge used twice (orientation or non-manifold)"; }
  for (uint32_t i = 0; ok && i < nh; i++)
    if (findHalf(h, nh, h[i].b, h[i].a) < 0) { ok = 0; *why = "edge with one face (open or inconsistent)"; }
  for (uint32_t v = 0; ok && v < m->nv; v++)
    if (!deg[v]) { ok = 0; *why = "unused vertex"; }
  /* fan check: from the outgoing half-edge a->b of face F, the next outgoing edge around a is the successor of
   * b->a in its face */
  for (uint32_t v = 0; ok && v < m->nv; v++) {
    size_t lo = 0, hi = nh; /* first outgoing half-edge of v */
    while (lo < hi) {
      size_t mid = (lo + hi) / 2;
      if (h[mid].a < v) lo = mid + 1;
      else hi = mid;
    }
    const uint32_t b0 = h[lo].b;
    uint32_t steps = 0, b = b0;
    do {
      const t_Half *rh = &h[findHalf(h, nh, b, v)];
      const uint32_t s = m->faceStart[rh->face], d = m->faceStart[rh->face + 1] - s;
      b = m->faceIdx[s + (rh->corner + 2) % d]; /* the edge after b->v in that face is v->b' */
      steps++;
    } while (b != b0 && steps <= deg[v]);
    if (steps != deg[v]) { ok = 0; *why = "vertex with more than one fan"; }
  }
  if (ok) {
    for (uint32_t v = 0; v < m->nv; v++) par[v] = v;
    for (uint32_t i = 0; i < nh; i++) par[findRoot(par, h[i].a)] = findRoot(par, h[i].b);
    long V = 0, C = 0;
    for (uint32_t v = 0; v < m->nv; v++) if (findRoot(par, v) == v) C++;
    V = m->nv;
    const long E = nh / 2, F = m->nf, chi = V - E + F;
    *components = (int)C;
    *genus = (2 * C - chi) / 2;
    if ((2 * C - chi) % 2) { ok = 0; *why = "odd Euler characteristic"; }
  }
  free(h);
  free(deg);
  free(par);
  return ok;
}

/* fraction of faces whose normal points against the gradient (outward), max base vertex residual */
static void surfaceStats(const rm_Field *f, double iso, const mesh_Mesh *m, double *outward, double *maxRes) {
  uint32_t good = 0;
  for (uint32_t fc = 0; fc < m->nf; fc++) {
    const uint32_t s = m->faceStart[fc], d = m->faceStart[fc + 1] - s;
    double n[3] = {0, 0, 0}, c[3] = {0, 0, 0};
    for (uint32_t k = 0; k < d; k++) {
      const double *p = m->fpos + 3 * m->faceIdx[s + k], *q = m->fpos + 3 * m->faceIdx[s + (k + 1) % d];
      n[0] += (p[1] - q[1]) * (p[2] + q[2]);
      n[1] += (p[2] - q[2]) * (p[0] + q[0]);
      n[2] += (p[0] - q[0]) * (p[1] + q[1]);
      for (int a = 0; a < 3; a++) c[a] += p[a] / d;
    }
    double v, g[3];
    f->eval(f, c, &v, g);
    good += n[0] * g[0] + n[1] * g[1] + n[2] * g[2] < 0;
  }
  *outward = m->nf ? (double)good / m->nf : 0;
  double mx = 0;
  for (uint32_t i = 0; i < m->nv; i++) {
    double v, g[3];
    f->eval(f, m->fpos + 3 * i, &v, g);
    double r = fabs(v - iso) / sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    mx = r > mx || !(r == r) ? r : mx;
  }
  *maxRes = mx;
}

static int sameMesh(const mesh_Mesh *a, const mesh_Mesh *b) {
  return a->nv == b->nv && a->nf == b->nf && !memcmp(a->faceStart, b->faceStart, (a->nf + 1) * sizeof(uint32_t)) &&
         !memcmp(a->faceIdx, b->faceIdx, a->faceStart[a->nf] * sizeof(uint32_t)) &&
         !memcmp(a->fpos, b->fpos, 3 * a->nv * sizeof(double));
}

/* autoBase on field f for all three topologies: closed manifold, expected components and genus. */
static void checkAutoBase(t_Counts *tc, const char *name, const rm_Field *f, double iso, int target, int wantComp,
                          long wantGenus) {
  static const int topos[3] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  for (int t = 0; t < 3; t++) {
    mesh_Mesh m, m2;
    mesh_Err err;
    int rc = rm_autoBase(f, iso, topos[t], target, &m, &err);
    CHECKF(tc, rc == 0, "%s topo %d: %s", name, topos[t], err.msg);
    if (rc) continue;
    int comp = 0;
    long genus = -1;
    const char *why;
    int valid = validateClosed(&m, &comp, &genus, &why);
    CHECKF(tc, valid, "%s topo %d: not a closed oriented manifold: %s", name, topos[t], why);
    CHECKF(tc, comp == wantComp && genus == wantGenus, "%s topo %d: %d components, genus %ld", name, topos[t], comp,
           genus);
    const uint32_t want = topos[t] == LIFT_TOPO_TRI ? 3u : 4u;
    int pure = m.faceStart[m.nf] == want * m.nf;
    CHECKF(tc, pure, "%s topo %d: wrong polygon type", name, topos[t]);
    CHECKF(tc, m.nf >= (uint32_t)target / 3 && m.nf <= (uint32_t)target * 3, "%s topo %d: %u faces for target %d",
           name, topos[t], m.nf, target);
    double outward, maxRes;
    surfaceStats(f, iso, &m, &outward, &maxRes);
    CHECKF(tc, outward >= 0.95, "%s topo %d: only %.3f of faces outward", name, topos[t], outward);
    CHECKF(tc, maxRes <= 1e-6 * f->unit, "%s topo %d: base vertex residual %g", name, topos[t], maxRes);
    CHECK(tc, m.fpos && !m.ipos);
    if (rm_autoBase(f, iso, topos[t], target, &m2, &err) == 0) {
      CHECKF(tc, sameMesh(&m, &m2), "%s topo %d: not deterministic", name, topos[t]);
      mesh_free(&m2);
    } else CHECK(tc, 0);
    mesh_free(&m);
  }
}

static void testAutoBase(t_Counts *tc) {
  rm_Field f;
  mesh_Err err;
  /* two separate blobs -> 2 components of genus 0 */
  const rm_Gaussian two[2] = {{{-2.5, 0, 0}, 1, 1}, {{2.5, 0.3, 0}, 1, 1}};
  CHECK(tc, rm_gaussField(&f, two, 2, &err) == 0);
  checkAutoBase(tc, "two blobs", &f, 0.5, 120, 2, 0);
  /* no surface: iso above the maximum, and below the minimum */
  mesh_Mesh m;
  CHECK(tc, rm_autoBase(&f, 5.0, LIFT_TOPO_QUAD, 100, &m, &err) == MESH_ERR_INVALID && strstr(err.msg, "no surface"));
  CHECK(tc, rm_autoBase(&f, -1.0, LIFT_TOPO_QUAD, 100, &m, &err) == MESH_ERR_INVALID);
  CHECK(tc, rm_autoBase(&f, 0.5, 9, 100, &m, &err) == MESH_ERR_PARAM);
  rm_freeField(&f);
  /* a ring of Gaussians -> one torus */
  rm_Gaussian ring[12];
  for (int i = 0; i < 12; i++) {
    const double a = i * 3.14159265358979323846 / 6;
    ring[i] = (rm_Gaussian){{3 * cos(a), 3 * sin(a), 0.2 * (i % 2)}, 1, 1};
  }
  CHECK(tc, rm_gaussField(&f, ring, 12, &err) == 0);
  checkAutoBase(tc, "torus", &f, 0.5, 200, 1, 1);
  /* the remesher accepts the base: genus survives refinement */
  if (rm_autoBase(&f, 0.5, LIFT_TOPO_QUAD, 200, &m, &err) == 0) {
    rm_Options o;
    rm_defaultOptions(&o);
    o.levels = 2;
    mesh_Mesh out;
    rm_Report rep;
    int rc = rm_remesh(&f, &m, &o, &out, &rep, &err);
    CHECKF(tc, rc == 0, "remesh torus: %s", err.msg);
    if (rc == 0) {
      CHECK(tc, rep.genus == 1 && rep.components == 1 && rep.nonConverged == 0 && rep.maxRes < 1e-6);
      mesh_free(&out);
    }
    mesh_free(&m);
  }
  rm_freeField(&f);
  /* two linked components of genus 1 and one ball: 3 components, total genus 2 */
  rm_Gaussian mix[25];
  int n = 0;
  for (int i = 0; i < 12; i++) {
    const double a = i * 3.14159265358979323846 / 6;
    mix[n++] = (rm_Gaussian){{3 * cos(a), 3 * sin(a), 0}, 1, 1};
    mix[n++] = (rm_Gaussian){{12 + 3 * cos(a), 0, 3 * sin(a)}, 1, 1};
  }
  mix[n++] = (rm_Gaussian){{6, 8, 0}, 1.2, 1};
  CHECK(tc, rm_gaussField(&f, mix, n, &err) == 0);
  checkAutoBase(tc, "two tori and a ball", &f, 0.5, 600, 3, 2);
  rm_freeField(&f);
  /* random blob soups at small targets: the grid meets saddles and thin necks; whatever the topology, the
   * result must be a closed oriented manifold (or a clean error) */
  unsigned long long s = 99;
  int built = 0, tried = 0, validAll = 1;
  for (int trial = 0; trial < 24; trial++) {
    rm_Gaussian g[7];
    for (int i = 0; i < 7; i++) {
      for (int a = 0; a < 3; a++) g[i].c[a] = (double)(t_rand(&s) % 6001) / 1000.0 - 3;
      g[i].sigma = 0.6 + (double)(t_rand(&s) % 800) / 1000.0;
      g[i].weight = 0.6 + (double)(t_rand(&s) % 800) / 1000.0;
    }
    CHECK(tc, rm_gaussField(&f, g, 7, &err) == 0);
    const int target = 30 + (int)(t_rand(&s) % 400);
    for (int t = 0; t < 2; t++) {
      tried++;
      int rc = rm_autoBase(&f, 0.5, t ? LIFT_TOPO_TRI : LIFT_TOPO_QUAD, target, &m, &err);
      if (rc) {
        CHECKF(tc, rc == MESH_ERR_INVALID && err.msg[0], "soup %d: rc %d %s", trial, rc, err.msg);
        continue;
      }
      built++;
      int comp;
      long genus;
      const char *why;
      if (!validateClosed(&m, &comp, &genus, &why)) {
        validAll = 0;
        fprintf(stderr, "soup %d topo %d: %s\n", trial, t, why);
      }
      mesh_free(&m);
    }
    rm_freeField(&f);
  }
  if (getenv("T_VOLUME_VERBOSE")) printf("soups: %d of %d built\n", built, tried);
  CHECK(tc, validAll);
  CHECKF(tc, built >= tried * 9 / 10, "only %d of %d soups gave a base mesh", built, tried);
  /* a label volume (ball) through the distance field: one sphere */
  const double sp[3] = {1, 1, 1};
  rm_Volume *vol = ballVolume("ball2.raw", 20, sp, 6.0, 9.5);
  CHECK(tc, vol != NULL);
  if (vol) {
    CHECK(tc, rm_labelField(vol, 0.5, RM_INTERP_TRICUBIC, 0.8, &f, &err) == 0);
    checkAutoBase(tc, "label ball", &f, 0.5, 100, 1, 0);
    rm_freeField(&f);
    rm_freeVolume(vol);
  }
}

/* ---- liver acceptance (tests/sh_liver.sh) ------------------------------------------------------------------ */
static double seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Liver acceptance: label field (signed distance, `smooth` voxels), automatic quad base of about
 * faces[i] faces, levels[i] Catmull-Clark levels with fold repair; asserts a closed manifold at
 * >= 3 levels, >= 99.9% of the vertices converged, max residual <= 0.05 voxel and at most 0.1% of the faces
 * flipped, and prints the figures. */
static int liver(const char *path, double smooth, int n, const int *faces, const int *levels) {
  t_Counts tc = {0, 0};
  mesh_Err err;
  rm_Volume *vol = NULL;
  double t0 = seconds();
  int rc = rm_openInr(path, &vol, &err);
  CHECKF(&tc, rc == 0, "%s", err.msg);
  if (rc) return t_report("liver", &tc);
  rm_Field f;
  rc = rm_labelField(vol, 0.5, RM_INTERP_TRICUBIC, smooth, &f, &err);
  CHECKF(&tc, rc == 0, "%s", err.msg);
  printf("liver: read + label distance field (smoothing %.1f voxel): %.2f s\n", smooth, seconds() - t0);
  for (int i = 0; rc == 0 && i < n; i++) {
    mesh_Mesh base, out;
    t0 = seconds();
    int r = rm_autoBase(&f, 0.5, LIFT_TOPO_QUAD, faces[i], &base, &err);
    const double tBase = seconds() - t0;
    CHECKF(&tc, r == 0, "autoBase: %s", err.msg);
    if (r) continue;
    rm_Options o;
    rm_defaultOptions(&o);
    o.topo = LIFT_TOPO_QUAD;
    o.levels = levels[i];
    o.iso = 0.5;
    o.foldRepair = 10; /* as `sublift remesh` does for automatic bases */
    rm_Report rep;
    t0 = seconds();
    r = rm_remesh(&f, &base, &o, &out, &rep, &err);
    const double tRemesh = seconds() - t0;
    CHECKF(&tc, r == 0, "remesh: %s", err.msg);
    if (r == 0) {
      int comp = 0;
      long genus = -1;
      const char *why;
      CHECKF(&tc, validateClosed(&out, &comp, &genus, &why), "output: %s", why);
      CHECK(&tc, levels[i] >= 3);
      CHECKF(&tc, rep.nonConverged * 1000.0 <= out.nv, "%u of %u vertices not converged", rep.nonConverged, out.nv);
      CHECKF(&tc, rep.maxRes <= 0.05, "max residual %g voxel", rep.maxRes);
      /* folds become large wavelet details at every level: at most 0.1% of the faces (was 1.1% before the
       * base choice and the fold repair) */
      CHECKF(&tc, rep.flipped * 1000.0 <= out.nf, "%u of %u faces flipped against the gradient", rep.flipped, out.nf);
      printf("liver: base %u V / %u F (%.2f s), %d levels -> %u V / %u F (%.2f s), %d component(s), genus %ld\n",
             base.nv, base.nf, tBase, levels[i], out.nv, out.nf, tRemesh, comp, genus);
      printf("liver:   not converged %u (%.4f%%), residual max %.3g rms %.3g voxel, min angle %.2f deg, "
             "%u faces flipped\n", rep.nonConverged, 100.0 * rep.nonConverged / out.nv, rep.maxRes, rep.rmsRes,
             rep.minAngle, rep.flipped);
      mesh_free(&out);
    }
    mesh_free(&base);
  }
  if (rc == 0) rm_freeField(&f);
  rm_freeVolume(vol);
  return t_report("liver", &tc);
}

int main(int argc, char **argv) {
  if (argc == 3 && !strcmp(argv[1], "--open")) { /* can this build read FILE? (sh_liver.sh's zlib probe) */
    rm_Volume *vol = NULL;
    mesh_Err err;
    int rc = rm_openInr(argv[2], &vol, &err);
    if (rc) fprintf(stderr, "t_volume: %s\n", err.msg);
    rm_freeVolume(vol);
    return rc ? 1 : 0;
  }
  if (argc >= 3 && !strcmp(argv[1], "--liver")) { /* --liver FILE [SMOOTH [FACES:LEVELS ...]] */
    int faces[8] = {500, 500}, levels[8] = {3, 4}, n = 2;
    if (argc > 4) {
      n = 0;
      for (int i = 4; i < argc && n < 8; i++)
        if (sscanf(argv[i], "%d:%d", &faces[n], &levels[n]) == 2) n++;
    }
    return liver(argv[2], argc > 3 ? atof(argv[3]) : 2.0, n, faces, levels);
  }
  t_Counts tc = {0, 0};
  const char *tmp = getenv("TMPDIR");
  snprintf(g_dir, sizeof g_dir, "%s/t_volume.XXXXXX", tmp && *tmp ? tmp : "/tmp");
  if (!mkdtemp(g_dir)) {
    fprintf(stderr, "t_volume: cannot create a temporary directory\n");
    return 1;
  }
  testInrTypes(&tc);
  testInrHostile(&tc);
  testRaw(&tc);
  testInterp(&tc);
  testSmoothing(&tc);
  testLabelField(&tc);
  testAutoBase(&tc);
  for (int i = 0; i < g_nNames; i++) remove(tmpPath(g_names[i]));
  if (remove(g_dir) != 0) fprintf(stderr, "t_volume: could not remove %s\n", g_dir);
  return t_report("t_volume", &tc);
}
