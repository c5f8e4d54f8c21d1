/* rm_volume.c -- voxel volumes (INRIMAGE .inr / .inr.gz, raw grids) sampled as smooth fields.
 *
 * Reading: INRIMAGE-4 headers (256-byte blocks ending in "##}\n"; XDIM YDIM ZDIM VDIM=1 TYPE PIXSIZE VX VY VZ,
 * CPU= for the byte order: decm/alpha/pc little-endian, sun/sgi/hp big-endian, absent = little-endian), types
 * unsigned/signed fixed 8/16/32 bits and float 32/64 bits; raw grids uint8/uint16/float32 little-endian.
 * Sizes are checked before reading: dimensions <= 2^20, voxels <= 2^30, plain files must have exactly
 * header + voxels bytes; gzip streams grow their buffer with the data actually present, so a header that
 * claims more than the stream holds fails without a large allocation. Voxels are stored as float
 * (integers exactly; float64 is rounded).
 *
 * Interpolants (RM_INTERP_*):
 *  - tricubic: tensor-product Catmull-Rom spline on the voxel values. It interpolates (F = voxel value at
 *    voxel centres), is C1 everywhere, reproduces quadratics, needs no prefiltering pass and reads a 4x4x4
 *    neighbourhood. (A cubic B-spline would be C2 but needs a prefilter to interpolate, and both ring near
 *    steps: Catmull-Rom overshoots a 0/255 step by up to ~10% per axis -- use the label field for labels.)
 *    Outside the grid the border voxels are replicated, which keeps the spline C1 up to and beyond it.
 *  - trilinear: C0, gradient piecewise (the analytic derivative inside each cell).
 * Optional pre-smoothing: separable Gaussian, sigma in voxels along each axis, radius ceil(4 sigma), border
 * replicated, on a float copy the field owns.
 * Label fields (rm_labelField): signed Euclidean distance (exact, Felzenszwalb-Huttenlocher, anisotropic
 * spacing) between the centres of voxels > iso and the rest, +d inside, -d outside, then the same smoothing
 * and interpolation. Raw labels are flat away from their boundary, so projection could not find the surface
 * from a coarse base mesh; the distance has |grad| ~ 1 everywhere. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#ifdef SL_HAVE_ZLIB
#include <zlib.h>
#endif
#include "remesh.h"

#define RM_MAX_VOXELS (1ull << 30)   /* 4 GB of float samples; far above any CT we expect */
#define RM_MAX_DIM (1u << 20)
#define RM_INR_MAX_HEADER 65536      /* header is a multiple of 256 bytes ending in "##}\n" */

struct rm_Volume {
  uint32_t dim[3];
  double spacing[3];
  float *data; /* dim[0]*dim[1]*dim[2], x fastest */
};

/* ---- byte sources: stdio or zlib -------------------------------------------------------------------- */
typedef struct {
  FILE *f;
#ifdef SL_HAVE_ZLIB
  gzFile gz;
#endif
  int isGz;
  long long plainSize; /* file size for plain files, -1 for gzip streams */
} vol_Src;

static int srcOpen(vol_Src *s, const char *path, mesh_Err *err) {
  memset(s, 0, sizeof *s);
  s->plainSize = -1;
  FILE *f = fopen(path, "rb");
  if (!f) return mesh_fail(err, MESH_ERR_IO, "cannot open %s: %s", path, strerror(errno));
  unsigned char magic[2] = {0, 0};
  size_t got = fread(magic, 1, 2, f);
  if (got == 2 && magic[0] == 0x1f && magic[1] == 0x8b) {
    fclose(f);
#ifdef SL_HAVE_ZLIB
    s->gz = gzopen(path, "rb");
    if (!s->gz) return mesh_fail(err, MESH_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    gzbuffer(s->gz, 1 << 17);
    s->isGz = 1;
    return 0;
#else
    return mesh_fail(err, MESH_ERR_FORMAT, "%s is gzip-compressed but sublift was built without zlib", path);
#endif
  }
  if (fseek(f, 0, SEEK_END) != 0) { fclose(f); return mesh_fail(err, MESH_ERR_IO, "cannot seek in %s", path); }
  long sz = ftell(f);
  if (sz < 0 || fseek(f, 0, SEEK_SET) != 0) {
    fclose(f);
    return mesh_fail(err, MESH_ERR_IO, "cannot seek in %s", path);
  }
  s->f = f;
  s->plainSize = sz;
  return 0;
}

/* Reads up to n bytes; returns the count read, or -1 on a read error. */
static long long srcRead(vol_Src *s, void *buf, size_t n) {
#ifdef SL_HAVE_ZLIB
  if (s->isGz) {
    size_t done = 0;
    while (done < n) {
      unsigned chunk = (n - done) > (1u << 30) ? (1u << 30) : (unsigned)(n - done);
      int r = gzread(s->gz, (char *)buf + done, chunk);
      if (r < 0) return -1;
      if (r == 0) break;
      done += (size_t)r;
    }
    return (long long)done;
  }
#endif
  size_t r = fread(buf, 1, n, s->f);
  if (r < n && ferror(s->f)) return -1;
  return (long long)r;
}

static int srcSeek(vol_Src *s, long long off) {
#ifdef SL_HAVE_ZLIB
  if (s->isGz) return gzseek(s->gz, (z_off_t)off, SEEK_SET) == (z_off_t)off ? 0 : -1;
#endif
  return fseek(s->f, (long)off, SEEK_SET);
}

static void srcClose(vol_Src *s) {
#ifdef SL_HAVE_ZLIB
  if (s->gz) gzclose(s->gz);
#endif
  if (s->f) fclose(s->f);
  memset(s, 0, sizeof *s);
}

/* ---- voxel decoding ----------------------------------------------------------------------------------- */
typedef enum { VT_U8, VT_S8, VT_U16, VT_S16, VT_U32, VT_S32, VT_F32, VT_F64 } vol_Type;

static size_t typeBytes(vol_Type t) {
  switch (t) {
  case VT_U8: case VT_S8: return 1;
  case VT_U16: case VT_S16: return 2;
  case VT_U32: case VT_S32: case VT_F32: return 4;
  default: return 8;
  }
}

static float decodeVoxel(const unsigned char *b, vol_Type t, int bigEndian) {
  unsigned char v[8];
  size_t n = typeBytes(t);
  for (size_t i = 0; i < n; i++) v[i] = bigEndian ? b[n - 1 - i] : b[i]; /* to little-endian */
  uint64_t u = 0;
  for (size_t i = 0; i < n; i++) u |= (uint64_t)v[i] << (8 * i);
  switch (t) {
  case VT_U8: return (float)u;
  case VT_S8: return (float)(int8_t)(uint8_t)u;
  case VT_U16: return (float)u;
  case VT_S16: return (float)(int16_t)(uint16_t)u;
  case VT_U32: return (float)u;
  case VT_S32: return (float)(int32_t)(uint32_t)u;
  case VT_F32: { uint32_t w = (uint32_t)u; float f; memcpy(&f, &w, 4); return f; }
  default: { double d; memcpy(&d, &u, 8); return (float)d; }
  }
}

/* Reads nvox voxels from s into a new float array. The array grows with the data actually present, so a
 * header claiming more voxels than the stream holds cannot force a large allocation. */
static int readVoxels(vol_Src *s, const char *path, uint64_t nvox, vol_Type t, int bigEndian, float **out,
                      mesh_Err *err) {
  const size_t tb = typeBytes(t);
  enum { CHUNK = 1 << 20 };
  unsigned char *buf = malloc((size_t)CHUNK * tb + 1);
  if (!buf) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory reading %s", path);
  float *data = NULL;
  uint64_t cap = 0, have = 0;
  int rc = 0;
  while (have < nvox) {
    size_t want = (nvox - have) > CHUNK ? CHUNK : (size_t)(nvox - have);
    long long got = srcRead(s, buf, want * tb);
    if (got < 0) { rc = mesh_fail(err, MESH_ERR_IO, "read error in %s", path); break; }
    size_t nv = (size_t)got / tb;
    if (have + nv > cap) {
      uint64_t nc = cap ? cap * 2 : (uint64_t)CHUNK;
      if (nc > nvox) nc = nvox;
      if (nc < have + nv) nc = have + nv;
      float *nd = realloc(data, (size_t)nc * sizeof *data);
      if (!nd) { rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory reading %s", path); break; }
      data = nd;
      cap = nc;
    }
    for (size_t i = 0; i < nv; i++) data[have + i] = decodeVoxel(buf + i * tb, t, bigEndian);
    have += nv;
    if ((size_t)got < want * tb) {
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s is truncated: %llu of %llu voxels present", path,
                  (unsigned long long)have, (unsigned long long)nvox);
      break;
    }
  }
  if (rc == 0) { /* reject trailing data: a sign of wrong dimensions or type */
    long long extra = srcRead(s, buf, 1);
    if (extra != 0) rc = mesh_fail(err, MESH_ERR_FORMAT, "%s has more data than its dimensions say", path);
  }
  free(buf);
  if (rc) { free(data); return rc; }
  *out = data;
  return 0;
}

static int newVolume(rm_Volume **vol, const uint32_t dims[3], const double sp[3], float *data, mesh_Err *err) {
  rm_Volume *v = calloc(1, sizeof *v);
  if (!v) { free(data); return mesh_fail(err, MESH_ERR_MEMORY, "out of memory"); }
  for (int a = 0; a < 3; a++) { v->dim[a] = dims[a]; v->spacing[a] = sp[a]; }
  v->data = data;
  *vol = v;
  return 0;
}

static int checkGeometry(const char *path, const uint32_t dims[3], const double sp[3], uint64_t *nvox,
                         mesh_Err *err) {
  for (int a = 0; a < 3; a++) {
    if (dims[a] == 0 || dims[a] > RM_MAX_DIM)
      return mesh_fail(err, MESH_ERR_LIMIT, "%s: dimension out of range (1..1048576)", path);
    if (!(sp[a] > 0) || !isfinite(sp[a]) || sp[a] > 1e12)
      return mesh_fail(err, MESH_ERR_FORMAT, "%s: voxel spacing must be positive and finite", path);
  }
  uint64_t n = (uint64_t)dims[0] * dims[1] * dims[2];
  if (n > RM_MAX_VOXELS) return mesh_fail(err, MESH_ERR_LIMIT, "%s: more than 2^30 voxels", path);
  if (dims[0] < 2 || dims[1] < 2 || dims[2] < 2)
    return mesh_fail(err, MESH_ERR_FORMAT, "%s: a volume needs at least 2 voxels along each axis", path);
  *nvox = n;
  return 0;
}

/* For plain files the size is known: check it before reading anything large. */
static int checkPlainSize(const vol_Src *s, const char *path, long long header, uint64_t nvox, size_t tb,
                          mesh_Err *err) {
  if (s->plainSize < 0) return 0;
  unsigned long long need = (unsigned long long)header + nvox * tb;
  if ((unsigned long long)s->plainSize != need) {
    return mesh_fail(err, MESH_ERR_FORMAT, "%s has %lld bytes, its header and dimensions say %llu", path,
                  s->plainSize, need);
  }
  return 0;
}

/* ---- INRIMAGE -------------------------------------------------------------------------------------------- */
static int parseUint(const char *s, uint32_t *out) {
  char *end;
  errno = 0;
  long long v = strtoll(s, &end, 10);
  if (end == s || errno || v < 0 || v > (long long)UINT32_MAX) return -1;
  while (*end == ' ' || *end == '\t' || *end == '\r') end++;
  if (*end) return -1;
  *out = (uint32_t)v;
  return 0;
}

static int parseDouble(const char *s, double *out) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || errno) return -1;
  while (*end == ' ' || *end == '\t' || *end == '\r') end++;
  if (*end) return -1;
  *out = v;
  return 0;
}

int rm_openInr(const char *path, rm_Volume **vol, mesh_Err *err) {
  if (!path || !vol) return mesh_fail(err, MESH_ERR_PARAM, "rm_openInr: NULL argument");
  *vol = NULL;
  vol_Src s;
  int rc = srcOpen(&s, path, err);
  if (rc) return rc;
  char *hdr = malloc(RM_INR_MAX_HEADER + 1);
  if (!hdr) { srcClose(&s); return mesh_fail(err, MESH_ERR_MEMORY, "out of memory"); }
  /* The header is normally a multiple of 256 bytes ending in "##}\n"; some writers end it earlier, so the
   * data starts right after the first "\n##}\n" (seeking back over what was read beyond it). */
  size_t len = 0, hdrEnd = 0;
  while (!rc && !hdrEnd && len < RM_INR_MAX_HEADER) {
    long long got = srcRead(&s, hdr + len, 256);
    if (got < 0) { rc = mesh_fail(err, MESH_ERR_IO, "read error in %s", path); break; }
    len += (size_t)got;
    if (len >= 13 && memcmp(hdr, "#INRIMAGE-4#{", 13) != 0) {
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: not an INRIMAGE-4 file (no #INRIMAGE-4#{ magic)", path);
      break;
    }
    for (size_t i = 13; i + 5 <= len; i++)
      if (!memcmp(hdr + i, "\n##}\n", 5)) { hdrEnd = i + 5; break; }
    if (!hdrEnd && got < 256) rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: truncated INRIMAGE header", path);
  }
  if (!rc && !hdrEnd) rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: INRIMAGE header has no ##} terminator", path);
  if (!rc && hdrEnd < len && srcSeek(&s, (long long)hdrEnd))
    rc = mesh_fail(err, MESH_ERR_IO, "cannot seek in %s", path);
  if (!rc) len = hdrEnd;
  uint32_t dims[3] = {0, 0, 0}, vdim = 1, pixbits = 0;
  double sp[3] = {1, 1, 1};
  int kind = -1; /* 0 unsigned fixed, 1 signed fixed, 2 float */
  int big = 0;
  if (!rc) {
    hdr[len - 4] = '\0';
    for (size_t i = 0; i < len - 4; i++)
      if (hdr[i] == '\0') hdr[i] = '\n';
    char *line = hdr + 14; /* after "#INRIMAGE-4#{\n" */
    while (!rc && line && *line) {
      char *nl = strchr(line, '\n');
      if (nl) *nl = '\0';
      char *eq = strchr(line, '=');
      if (line[0] != '#' && eq) {
        *eq = '\0';
        const char *key = line, *val = eq + 1;
        int bad = 0;
        if (!strcmp(key, "XDIM")) bad = parseUint(val, &dims[0]);
        else if (!strcmp(key, "YDIM")) bad = parseUint(val, &dims[1]);
        else if (!strcmp(key, "ZDIM")) bad = parseUint(val, &dims[2]);
        else if (!strcmp(key, "VDIM")) bad = parseUint(val, &vdim);
        else if (!strcmp(key, "VX")) bad = parseDouble(val, &sp[0]);
        else if (!strcmp(key, "VY")) bad = parseDouble(val, &sp[1]);
        else if (!strcmp(key, "VZ")) bad = parseDouble(val, &sp[2]);
        else if (!strcmp(key, "TYPE")) {
          if (!strncmp(val, "unsigned fixed", 14)) kind = 0;
          else if (!strncmp(val, "signed fixed", 12)) kind = 1;
          else if (!strncmp(val, "float", 5)) kind = 2;
          else rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: unsupported INRIMAGE TYPE=%s", path, val);
        } else if (!strcmp(key, "PIXSIZE")) {
          char *end;
          long b = strtol(val, &end, 10);
          if (end == val || (b != 8 && b != 16 && b != 32 && b != 64) || strncmp(end, " bits", 5) != 0)
            rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: unsupported PIXSIZE=%s", path, val);
          else pixbits = (uint32_t)b;
        } else if (!strcmp(key, "CPU")) {
          if (!strcmp(val, "decm") || !strcmp(val, "alpha") || !strcmp(val, "pc")) big = 0;
          else if (!strcmp(val, "sun") || !strcmp(val, "sgi") || !strcmp(val, "hp")) big = 1;
          else rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: unknown CPU=%s (byte order)", path, val);
        }
        if (bad) rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: bad value for %s in INRIMAGE header", path, key);
      }
      line = nl ? nl + 1 : NULL;
    }
  }
  vol_Type t = VT_U8;
  if (!rc) {
    if (!dims[0] || !dims[1] || !dims[2])
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: INRIMAGE header lacks XDIM/YDIM/ZDIM", path);
    else if (vdim != 1)
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: only scalar volumes (VDIM=1) are supported", path);
    else if (kind < 0 || !pixbits)
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: INRIMAGE header lacks TYPE or PIXSIZE", path);
    else if (kind == 0 && pixbits <= 32) t = pixbits == 8 ? VT_U8 : pixbits == 16 ? VT_U16 : VT_U32;
    else if (kind == 1 && pixbits <= 32) t = pixbits == 8 ? VT_S8 : pixbits == 16 ? VT_S16 : VT_S32;
    else if (kind == 2 && pixbits >= 32) t = pixbits == 32 ? VT_F32 : VT_F64;
    else rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: unsupported TYPE/PIXSIZE combination", path);
  }
  free(hdr);
  uint64_t nvox = 0;
  if (!rc) rc = checkGeometry(path, dims, sp, &nvox, err);
  if (!rc) rc = checkPlainSize(&s, path, (long long)len, nvox, typeBytes(t), err);
  float *data = NULL;
  if (!rc) rc = readVoxels(&s, path, nvox, t, big, &data, err);
  srcClose(&s);
  if (rc) return rc;
  return newVolume(vol, dims, sp, data, err);
}

int rm_openRaw(const char *path, const uint32_t dims[3], rm_VoxelType type, const double spacing[3],
               rm_Volume **vol, mesh_Err *err) {
  if (!path || !vol || !dims) return mesh_fail(err, MESH_ERR_PARAM, "rm_openRaw: NULL argument");
  *vol = NULL;
  vol_Type t;
  switch (type) {
  case RM_VOX_UINT8: t = VT_U8; break;
  case RM_VOX_UINT16: t = VT_U16; break;
  case RM_VOX_FLOAT32: t = VT_F32; break;
  default: return mesh_fail(err, MESH_ERR_PARAM, "%s: unknown voxel type (uint8, uint16, float32)", path);
  }
  const double one[3] = {1, 1, 1};
  const double *sp = spacing ? spacing : one;
  uint64_t nvox = 0;
  int rc = checkGeometry(path, dims, sp, &nvox, err);
  if (rc) return rc;
  vol_Src s;
  rc = srcOpen(&s, path, err);
  if (rc) return rc;
  rc = checkPlainSize(&s, path, 0, nvox, typeBytes(t), err);
  float *data = NULL;
  if (!rc) rc = readVoxels(&s, path, nvox, t, 0, &data, err);
  srcClose(&s);
  if (rc) return rc;
  return newVolume(vol, dims, sp, data, err);
}

void rm_freeVolume(rm_Volume *vol) {
  if (!vol) return;
  free(vol->data);
  free(vol);
}

/* ---- sampling ---------------------------------------------------------------------------------------------- */
typedef struct {
  const float *data;  /* vol->data or the owned smoothed / distance copy */
  float *owned;
  uint32_t dim[3];
  double inv[3];      /* 1 / spacing */
  double offset;      /* added to every sample (label fields: iso) */
} vol_Ctx;

static inline long clampIdx(long i, uint32_t n) { return i < 0 ? 0 : i >= (long)n ? (long)n - 1 : i; }

/* Catmull-Rom weights and derivatives for the samples at i-1, i, i+1, i+2, fraction t in [0,1). */
static inline void crWeights(double t, double w[4], double d[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t + 2 * t2 - t3);
  w[1] = 0.5 * (2 - 5 * t2 + 3 * t3);
  w[2] = 0.5 * (t + 4 * t2 - 3 * t3);
  w[3] = 0.5 * (-t2 + t3);
  d[0] = 0.5 * (-1 + 4 * t - 3 * t2);
  d[1] = 0.5 * (-10 * t + 9 * t2);
  d[2] = 0.5 * (1 + 8 * t - 9 * t2);
  d[3] = 0.5 * (-2 * t + 3 * t2);
}

/* Fields are defined everywhere (border replication), so eval never reports "outside"; only non-finite
 * input is rejected. Far-away points are clamped first so index arithmetic cannot overflow. */
static int volCoords(const vol_Ctx *c, const double p[3], long base[3], double frac[3]) {
  for (int a = 0; a < 3; a++) {
    double u = p[a] * c->inv[a];
    if (!isfinite(u)) return 1;
    if (u < -4) u = -4;
    if (u > (double)c->dim[a] + 3) u = (double)c->dim[a] + 3;
    double fl = floor(u);
    base[a] = (long)fl;
    frac[a] = u - fl;
  }
  return 0;
}

static int evalCubic(const rm_Field *f, const double p[3], double *val, double grad[3]) {
  const vol_Ctx *c = f->ctx;
  long b[3];
  double t[3];
  if (volCoords(c, p, b, t)) return 1;
  double wx[4], dx[4], wy[4], dy[4], wz[4], dz[4];
  crWeights(t[0], wx, dx);
  crWeights(t[1], wy, dy);
  crWeights(t[2], wz, dz);
  long ix[4], iy[4], iz[4];
  for (int k = 0; k < 4; k++) {
    ix[k] = clampIdx(b[0] - 1 + k, c->dim[0]);
    iy[k] = clampIdx(b[1] - 1 + k, c->dim[1]);
    iz[k] = clampIdx(b[2] - 1 + k, c->dim[2]);
  }
  const size_t sx = c->dim[0], sxy = (size_t)c->dim[0] * c->dim[1];
  double v = 0, gx = 0, gy = 0, gz = 0;
  for (int k = 0; k < 4; k++) {
    double pv = 0, pgx = 0, pgy = 0; /* plane sums */
    for (int j = 0; j < 4; j++) {
      const float *row = c->data + (size_t)iz[k] * sxy + (size_t)iy[j] * sx;
      double rv = 0, rd = 0;
      for (int i = 0; i < 4; i++) {
        const double s = row[ix[i]];
        rv += wx[i] * s;
        rd += dx[i] * s;
      }
      pv += wy[j] * rv;
      pgx += wy[j] * rd;
      pgy += dy[j] * rv;
    }
    v += wz[k] * pv;
    gx += wz[k] * pgx;
    gy += wz[k] * pgy;
    gz += dz[k] * pv;
  }
  *val = v + c->offset;
  grad[0] = gx * c->inv[0];
  grad[1] = gy * c->inv[1];
  grad[2] = gz * c->inv[2];
  return 0;
}

static int evalLinear(const rm_Field *f, const double p[3], double *val, double grad[3]) {
  const vol_Ctx *c = f->ctx;
  long b[3];
  double t[3];
  if (volCoords(c, p, b, t)) return 1;
  const size_t sx = c->dim[0], sxy = (size_t)c->dim[0] * c->dim[1];
  double s[2][2][2];
  for (int k = 0; k < 2; k++)
    for (int j = 0; j < 2; j++)
      for (int i = 0; i < 2; i++)
        s[k][j][i] = c->data[(size_t)clampIdx(b[2] + k, c->dim[2]) * sxy +
                             (size_t)clampIdx(b[1] + j, c->dim[1]) * sx + (size_t)clampIdx(b[0] + i, c->dim[0])];
  const double x = t[0], y = t[1], z = t[2];
  double e[2][2], ey[2];
  for (int k = 0; k < 2; k++)
    for (int j = 0; j < 2; j++) e[k][j] = s[k][j][0] + x * (s[k][j][1] - s[k][j][0]);
  for (int k = 0; k < 2; k++) ey[k] = e[k][0] + y * (e[k][1] - e[k][0]);
  *val = ey[0] + z * (ey[1] - ey[0]) + c->offset;
  double gx = 0, gy = 0;
  for (int k = 0; k < 2; k++) {
    const double wk = k ? z : 1 - z;
    gx += wk * ((1 - y) * (s[k][0][1] - s[k][0][0]) + y * (s[k][1][1] - s[k][1][0]));
    gy += wk * (e[k][1] - e[k][0]);
  }
  grad[0] = gx * c->inv[0];
  grad[1] = gy * c->inv[1];
  grad[2] = (ey[1] - ey[0]) * c->inv[2];
  return 0;
}

static void releaseVol(rm_Field *f) {
  vol_Ctx *c = f->ctx;
  if (c) free(c->owned);
  free(c);
}

/* 1-D Gaussian pass along axis a, src -> dst, border replicated. y and z passes run over whole x rows so
 * that memory is read contiguously. acc: dim[0] doubles of scratch. */
static void blurAxis(const float *src, float *dst, const uint32_t dim[3], int a, const double *w, int r,
                     double *acc) {
  const size_t nx = dim[0], ny = dim[1], nz = dim[2];
  for (size_t z = 0; z < nz; z++)
    for (size_t y = 0; y < ny; y++) {
      const size_t row = (z * ny + y) * nx;
      if (a == 0) {
        const float *sr = src + row;
        for (size_t x = 0; x < nx; x++) {
          double t = 0;
          for (int k = -r; k <= r; k++) t += w[k + r] * sr[clampIdx((long)x + k, (uint32_t)nx)];
          dst[row + x] = (float)t;
        }
        continue;
      }
      for (size_t x = 0; x < nx; x++) acc[x] = 0;
      for (int k = -r; k <= r; k++) {
        const size_t i = a == 1 ? (size_t)clampIdx((long)y + k, (uint32_t)ny) : (size_t)clampIdx((long)z + k, (uint32_t)nz);
        const float *sr = src + (a == 1 ? (z * ny + i) * nx : (i * ny + y) * nx);
        const double wk = w[k + r];
        for (size_t x = 0; x < nx; x++) acc[x] += wk * sr[x];
      }
      for (size_t x = 0; x < nx; x++) dst[row + x] = (float)acc[x];
    }
}

/* Gaussian-smoothed copy of src (dims of vol) in *out. */
static int smoothCopy(const rm_Volume *vol, const float *src, double sigma, float **out, mesh_Err *err) {
  const size_t n = (size_t)vol->dim[0] * vol->dim[1] * vol->dim[2];
  int r = (int)ceil(4 * sigma);
  if (r < 1) r = 1;
  if (r > 64) return mesh_fail(err, MESH_ERR_PARAM, "smoothing width too large (at most 16 voxels)");
  double w[129], sum = 0;
  for (int k = -r; k <= r; k++) sum += w[k + r] = exp(-0.5 * k * k / (sigma * sigma));
  for (int k = 0; k <= 2 * r; k++) w[k] /= sum;
  float *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
  double *acc = malloc(vol->dim[0] * sizeof *acc);
  if (!a || !b || !acc) {
    free(a);
    free(b);
    free(acc);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory smoothing the volume");
  }
  blurAxis(src, a, vol->dim, 0, w, r, acc);
  blurAxis(a, b, vol->dim, 1, w, r, acc);
  blurAxis(b, a, vol->dim, 2, w, r, acc);
  free(b);
  free(acc);
  *out = a;
  return 0;
}

/* Fills a field over data (owned when `owned`), shared by rm_volumeField and rm_labelField. */
static int makeField(const rm_Volume *vol, int interp, const float *data, float *owned, double offset, rm_Field *f,
                     mesh_Err *err) {
  vol_Ctx *c = calloc(1, sizeof *c);
  if (!c) {
    free(owned);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  }
  c->data = data;
  c->owned = owned;
  c->offset = offset;
  double minSp = vol->spacing[0];
  for (int a = 0; a < 3; a++) {
    c->dim[a] = vol->dim[a];
    c->inv[a] = 1.0 / vol->spacing[a];
    if (vol->spacing[a] < minSp) minSp = vol->spacing[a];
    f->bbox[a] = 0;
    f->bbox[3 + a] = (double)(vol->dim[a] - 1) * vol->spacing[a];
  }
  f->eval = interp == RM_INTERP_TRICUBIC ? evalCubic : evalLinear;
  f->ctx = c;
  f->release = releaseVol;
  f->unit = minSp;
  return 0;
}

static int checkFieldArgs(const rm_Volume *vol, int interp, double smooth, rm_Field *f, mesh_Err *err) {
  if (!vol || !f) return mesh_fail(err, MESH_ERR_PARAM, "volume field: NULL argument");
  memset(f, 0, sizeof *f);
  if (interp != RM_INTERP_TRICUBIC && interp != RM_INTERP_TRILINEAR)
    return mesh_fail(err, MESH_ERR_PARAM, "volume field: unknown interpolation");
  if (!(smooth >= 0) || !isfinite(smooth) || smooth > 16)
    return mesh_fail(err, MESH_ERR_PARAM, "volume field: smoothing width must be 0..16 voxels");
  return 0;
}

int rm_volumeField(const rm_Volume *vol, int interp, double smooth, rm_Field *f, mesh_Err *err) {
  int rc = checkFieldArgs(vol, interp, smooth, f, err);
  if (rc) return rc;
  float *owned = NULL;
  if (smooth > 0 && (rc = smoothCopy(vol, vol->data, smooth, &owned, err))) return rc;
  return makeField(vol, interp, owned ? owned : vol->data, owned, 0, f, err);
}

/* ---- label volumes: signed distance ------------------------------------------------------------------------ */
/* Exact squared Euclidean distance transform along one axis (Felzenszwalb & Huttenlocher's lower envelope of
 * parabolas), in place on the squared distances d of one line of n samples spaced s apart. */
static void edt1d(const double *d, long n, double s, double *out, long *v, double *z) {
  long k = -1;
  for (long q = 0; q < n; q++) {
    if (!isfinite(d[q])) continue;
    const double xq = (double)q * s, fq = d[q] + xq * xq;
    double sx = -HUGE_VAL;
    while (k >= 0) {
      const double xv = (double)v[k] * s;
      sx = (fq - (d[v[k]] + xv * xv)) / (2 * (xq - xv));
      if (sx > z[k]) break;
      k--;
    }
    k++;
    v[k] = q;
    z[k] = k ? sx : -HUGE_VAL;
    z[k + 1] = HUGE_VAL;
  }
  if (k < 0) {
    for (long q = 0; q < n; q++) out[q] = HUGE_VAL;
    return;
  }
  long j = 0;
  for (long q = 0; q < n; q++) {
    const double xq = (double)q * s;
    while (z[j + 1] < xq) j++;
    const double dx = xq - (double)v[j] * s;
    out[q] = dx * dx + d[v[j]];
  }
}

/* Squared distance (world units) from every voxel centre to the nearest voxel with in == want, into dist.
 * Lines along y and z are processed EDT_BLOCK x positions at a time, so memory is read in contiguous runs. */
#define EDT_BLOCK 32
static int edt3d(const rm_Volume *vol, const uint8_t *in, int want, float *dist) {
  const size_t nx = vol->dim[0], ny = vol->dim[1], nz = vol->dim[2];
  size_t nmax = nx > ny ? nx : ny;
  if (nz > nmax) nmax = nz;
  double *lines = malloc(EDT_BLOCK * nmax * sizeof *lines), *out = malloc(nmax * sizeof *out);
  double *z = malloc((nmax + 1) * sizeof *z);
  long *v = malloc(nmax * sizeof *v);
  int rc = lines && out && z && v ? 0 : -1;
  for (size_t i = 0; !rc && i < nx * ny * nz; i++) dist[i] = in[i] == want ? 0.0f : INFINITY;
  for (int a = 0; !rc && a < 3; a++) {
    const size_t n = vol->dim[a], stride = a == 0 ? 1 : a == 1 ? nx : nx * ny;
    const size_t outer = a == 2 ? ny : nz; /* the axis that is neither x nor a (for a == 0: z, with y inside) */
    for (size_t o = 0; o < outer; o++)
      for (size_t x0 = 0; x0 < (a == 0 ? ny : nx); x0 += (a == 0 ? 1 : EDT_BLOCK)) {
        const size_t nb = a == 0 ? 1 : (nx - x0 < EDT_BLOCK ? nx - x0 : EDT_BLOCK);
        const size_t base = a == 0 ? (o * ny + x0) * nx : a == 1 ? o * nx * ny + x0 : o * nx + x0;
        for (size_t q = 0; q < n; q++)
          for (size_t b = 0; b < nb; b++) lines[b * n + q] = dist[base + q * stride + b];
        for (size_t b = 0; b < nb; b++) {
          edt1d(lines + b * n, (long)n, vol->spacing[a], out, v, z);
          memcpy(lines + b * n, out, n * sizeof *out);
        }
        for (size_t q = 0; q < n; q++)
          for (size_t b = 0; b < nb; b++) dist[base + q * stride + b] = (float)lines[b * n + q];
      }
  }
  free(lines);
  free(out);
  free(z);
  free(v);
  return rc;
}

int rm_labelField(const rm_Volume *vol, double iso, int interp, double smooth, rm_Field *f, mesh_Err *err) {
  int rc = checkFieldArgs(vol, interp, smooth, f, err);
  if (rc) return rc;
  if (!isfinite(iso)) return mesh_fail(err, MESH_ERR_PARAM, "label field: iso value must be finite");
  const size_t n = (size_t)vol->dim[0] * vol->dim[1] * vol->dim[2];
  uint8_t *in = malloc(n);
  float *dOut = malloc(n * sizeof *dOut), *dIn = malloc(n * sizeof *dIn);
  if (!in || !dOut || !dIn) {
    free(in);
    free(dOut);
    free(dIn);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory for the distance transform");
  }
  for (size_t i = 0; i < n; i++) in[i] = vol->data[i] > iso;
  if (edt3d(vol, in, 0, dOut) || edt3d(vol, in, 1, dIn)) {
    free(in);
    free(dOut);
    free(dIn);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory for the distance transform");
  }
  /* all-inside or all-outside volumes have no second class: cap distances at the diagonal */
  double diag = 0;
  for (int a = 0; a < 3; a++) diag += ((double)vol->dim[a] * vol->spacing[a]) * ((double)vol->dim[a] * vol->spacing[a]);
  diag = sqrt(diag);
  for (size_t i = 0; i < n; i++) {
    const double d = in[i] ? sqrt((double)dOut[i]) : -sqrt((double)dIn[i]);
    dOut[i] = (float)(isfinite(d) ? d : (in[i] ? diag : -diag));
  }
  free(in);
  free(dIn);
  float *sd = dOut;
  if (smooth > 0) {
    float *sm = NULL;
    rc = smoothCopy(vol, sd, smooth, &sm, err);
    free(sd);
    if (rc) return rc;
    sd = sm;
  }
  return makeField(vol, interp, sd, sd, iso, f, err);
}
