/* rm_field.c -- analytic scalar fields (sums of Gaussians), Gaussian list files, built-in presets. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "remesh.h"


void rm_freeField(rm_Field *f) {
  if (!f) return;
  if (f->release) f->release(f);
  memset(f, 0, sizeof *f);
}

/* ---- sums of Gaussians ------------------------------------------------------------------------------ */
typedef struct {
  int n;
  double *g; /* per Gaussian: cx cy cz 1/sigma^2 weight */
} GaussCtx;

static int gaussEval(const rm_Field *f, const double p[3], double *val, double grad[3]) {
  const GaussCtx *c = f->ctx;
  double v = 0, gx = 0, gy = 0, gz = 0;
  for (int i = 0; i < c->n; i++) {
    const double *g = c->g + 5 * i;
    double dx = p[0] - g[0], dy = p[1] - g[1], dz = p[2] - g[2];
    double e = g[4] * exp(-(dx * dx + dy * dy + dz * dz) * g[3]);
    double s = -2.0 * g[3] * e;
    v += e;
    gx += s * dx;
    gy += s * dy;
    gz += s * dz;
  }
  *val = v;
  grad[0] = gx;
  grad[1] = gy;
  grad[2] = gz;
  return 0;
}

static void gaussRelease(rm_Field *f) {
  GaussCtx *c = f->ctx;
  if (c) free(c->g);
  free(c);
  f->ctx = NULL;
}

int rm_gaussField(rm_Field *f, const rm_Gaussian *g, int n, mesh_Err *err) {
  memset(f, 0, sizeof *f);
  if (n < 1 || n > RM_MAX_GAUSSIANS) return mesh_fail(err, MESH_ERR_PARAM, "need 1..%d Gaussians, got %d", RM_MAX_GAUSSIANS, n);
  for (int i = 0; i < n; i++) {
    int ok = isfinite(g[i].c[0]) && isfinite(g[i].c[1]) && isfinite(g[i].c[2]) && isfinite(g[i].weight) &&
             isfinite(g[i].sigma) && g[i].sigma > 0 && fabs(g[i].c[0]) < 1e12 && fabs(g[i].c[1]) < 1e12 &&
             fabs(g[i].c[2]) < 1e12 && g[i].sigma < 1e12 && g[i].sigma > 1e-12;
    if (!ok) return mesh_fail(err, MESH_ERR_PARAM, "Gaussian %d: centre, sigma (> 0) and weight must be finite", i + 1);
  }
  GaussCtx *c = calloc(1, sizeof *c);
  double *t = malloc(sizeof(double) * 5 * (size_t)n);
  if (!c || !t) {
    free(c);
    free(t);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  }
  c->n = n;
  c->g = t;
  for (int k = 0; k < 3; k++) {
    f->bbox[k] = HUGE_VAL;
    f->bbox[k + 3] = -HUGE_VAL;
  }
  for (int i = 0; i < n; i++) {
    for (int k = 0; k < 3; k++) {
      t[5 * i + k] = g[i].c[k];
      f->bbox[k] = fmin(f->bbox[k], g[i].c[k] - 4 * g[i].sigma);
      f->bbox[k + 3] = fmax(f->bbox[k + 3], g[i].c[k] + 4 * g[i].sigma);
    }
    t[5 * i + 3] = 1.0 / (g[i].sigma * g[i].sigma);
    t[5 * i + 4] = g[i].weight;
  }
  f->ctx = c;
  f->eval = gaussEval;
  f->release = gaussRelease;
  f->unit = 1.0;
  return 0;
}

int rm_readGaussians(const char *path, rm_Gaussian **out, int *nout, mesh_Err *err) {
  *out = NULL;
  *nout = 0;
  FILE *fp = fopen(path, "r");
  if (!fp) return mesh_fail(err, MESH_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  rm_Gaussian *g = NULL;
  int n = 0, cap = 0, lineNo = 0, rc = 0;
  char line[1024];
  while (fgets(line, sizeof line, fp)) {
    lineNo++;
    size_t len = strlen(line);
    if (len == sizeof line - 1 && line[len - 1] != '\n' && !feof(fp)) {
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s:%d: line too long", path, lineNo);
      break;
    }
    char *hash = strchr(line, '#');
    if (hash) *hash = 0;
    char *s = line;
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
    if (!*s) continue;
    double v[5];
    int k = 0;
    while (k < 5) {
      char *end;
      errno = 0;
      v[k] = strtod(s, &end);
      if (end == s || errno == ERANGE) break;
      k++;
      s = end;
    }
    while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n') s++;
    if (k != 5 || *s) {
      rc = mesh_fail(err, MESH_ERR_FORMAT, "%s:%d: expected 'cx cy cz sigma weight'", path, lineNo);
      break;
    }
    if (n == RM_MAX_GAUSSIANS) {
      rc = mesh_fail(err, MESH_ERR_LIMIT, "%s: more than %d Gaussians", path, RM_MAX_GAUSSIANS);
      break;
    }
    if (n == cap) {
      int nc = cap ? 2 * cap : 16;
      rm_Gaussian *t = realloc(g, sizeof *g * (size_t)nc);
      if (!t) {
        rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
        break;
      }
      g = t;
      cap = nc;
    }
    g[n].c[0] = v[0];
    g[n].c[1] = v[1];
    g[n].c[2] = v[2];
    g[n].sigma = v[3];
    g[n].weight = v[4];
    n++;
  }
  if (!rc && ferror(fp)) rc = mesh_fail(err, MESH_ERR_IO, "error reading '%s'", path);
  fclose(fp);
  if (!rc && n == 0) rc = mesh_fail(err, MESH_ERR_FORMAT, "%s: no Gaussians", path);
  if (rc) {
    free(g);
    return rc;
  }
  *out = g;
  *nout = n;
  return 0;
}

/* ---- presets ----------------------------------------------------------------------------------------- */
/* two-blobs: CORPUS.md section 1 -- two unit-section boxes (inner faces removed) joined by a 4-quad tube. */
static const uint32_t k_twoBlobFaces[14][4] = {
  {0, 1, 3, 2}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3},
  {10, 11, 9, 8}, {9, 13, 12, 8}, {14, 15, 11, 10}, {12, 14, 10, 8}, {11, 15, 13, 9},
  {4, 12, 13, 5}, {5, 13, 15, 7}, {7, 15, 14, 6}, {6, 14, 12, 4},
};

/* five-blobs: our own field. Base: an icosahedron (outward, 20 triangles) with the two polar edges 0-2 and
 * 1-3 removed, giving 12 V, 16 triangles + 2 quads, 28 E, so 5 Catmull-Clark steps give 14 338 vertices. */
static const rm_Gaussian k_fiveBlobs[5] = {
  {{0.0, 0.0, 0.0}, 1.0, 1.0},
  {{1.2, 0.0, 0.3}, 0.7, 1.0},
  {{-1.1, 0.4, -0.2}, 0.75, 1.0},
  {{0.2, 1.1, 0.5}, 0.65, 1.0},
  {{-0.1, -0.9, -0.6}, 0.7, 1.0},
};
static const uint32_t k_fiveBlobFaces[18][4] = { /* 4th corner UINT32_MAX: triangle */
  {0, 8, 2, 10}, {1, 11, 3, 9},
  {0, 6, 4, UINT32_MAX}, {0, 4, 8, UINT32_MAX}, {0, 10, 6, UINT32_MAX}, {1, 4, 6, UINT32_MAX},
  {1, 9, 4, UINT32_MAX}, {1, 6, 11, UINT32_MAX}, {2, 5, 7, UINT32_MAX}, {2, 8, 5, UINT32_MAX},
  {2, 7, 10, UINT32_MAX}, {3, 7, 5, UINT32_MAX}, {3, 5, 9, UINT32_MAX}, {3, 11, 7, UINT32_MAX},
  {4, 9, 8, UINT32_MAX}, {5, 8, 9, UINT32_MAX}, {6, 10, 11, UINT32_MAX}, {7, 11, 10, UINT32_MAX},
};
#define RM_FIVE_SCALE 1.0 /* icosahedron (0, +-1, +-phi) scaled to circumradius ~1.9 around the blobs */

const char *rm_presetNames(void) { return "two-blobs, five-blobs"; }

void rm_freePreset(rm_Preset *p) {
  if (!p) return;
  rm_freeField(&p->field);
  mesh_free(&p->base);
  memset(p, 0, sizeof *p);
}

static int allocBase(mesh_Mesh *m, uint32_t nv, uint32_t nf, uint32_t nidx) {
  memset(m, 0, sizeof *m);
  m->fpos = calloc(3 * (size_t)nv, sizeof(double));
  m->faceStart = calloc((size_t)nf + 1, sizeof(uint32_t));
  m->faceIdx = calloc(nidx, sizeof(uint32_t));
  if (!m->fpos || !m->faceStart || !m->faceIdx) {
    free(m->fpos);
    free(m->faceStart);
    free(m->faceIdx);
    memset(m, 0, sizeof *m);
    return MESH_ERR_MEMORY;
  }
  m->nv = nv;
  m->nf = nf;
  return 0;
}

int rm_preset(rm_Preset *p, const char *name, mesh_Err *err) {
  memset(p, 0, sizeof *p);
  int rc;
  if (!strcmp(name, "two-blobs")) {
    const rm_Gaussian g[2] = {{{-1.0, 0.0, 0.0}, 1.0, 1.0}, {{1.0, 0.0, 0.0}, 1.0, 1.0}};
    if ((rc = rm_gaussField(&p->field, g, 2, err))) return rc;
    p->iso = 0.5;
    p->step = 1e-4 * 2.0 * 1.0 * sqrt(log(1.0 / p->iso)); /* 1e-4 of a single blob's iso diameter */
    if (allocBase(&p->base, 16, 14, 56)) goto oom;
    for (int i = 0; i < 16; i++) { /* bits: x = bit 2, y = bit 1, z = bit 0 */
      int b = i & 7, right = i >= 8;
      double x0 = right ? 1.7 : -1.7, x1 = right ? 0.7 : -0.7;
      p->base.fpos[3 * i + 0] = (b & 4) ? x1 : x0;
      p->base.fpos[3 * i + 1] = (b & 2) ? 0.5 : -0.5;
      p->base.fpos[3 * i + 2] = (b & 1) ? 0.5 : -0.5;
    }
    for (uint32_t f = 0; f < 14; f++) {
      p->base.faceStart[f + 1] = 4 * (f + 1);
      for (int j = 0; j < 4; j++) p->base.faceIdx[4 * f + j] = k_twoBlobFaces[f][j];
    }
    return 0;
  }
  if (!strcmp(name, "five-blobs")) {
    if ((rc = rm_gaussField(&p->field, k_fiveBlobs, 5, err))) return rc;
    p->iso = 0.5;
    p->step = 1e-4 * 2.0 * 1.0 * sqrt(log(1.0 / p->iso)); /* same quantum rule, sigma of the largest blob */
    if (allocBase(&p->base, 12, 18, 56)) goto oom;
    const double phi = (1.0 + sqrt(5.0)) / 2.0;
    for (int i = 0; i < 12; i++) { /* groups of 4: (0,a,b*phi), (a,b*phi,0), (a*phi,0,b); a,b in -1,+1 */
      double a = (i & 2) ? 1.0 : -1.0, b = (i & 1) ? 1.0 : -1.0, *q = p->base.fpos + 3 * i;
      if (i < 4) { q[0] = 0; q[1] = a; q[2] = b * phi; }
      else if (i < 8) { q[0] = a; q[1] = b * phi; q[2] = 0; }
      else { q[0] = a * phi; q[1] = 0; q[2] = b; }
      for (int k = 0; k < 3; k++) q[k] *= RM_FIVE_SCALE;
    }
    uint32_t at = 0;
    for (uint32_t f = 0; f < 18; f++) {
      for (int j = 0; j < 4; j++)
        if (k_fiveBlobFaces[f][j] != UINT32_MAX) p->base.faceIdx[at++] = k_fiveBlobFaces[f][j];
      p->base.faceStart[f + 1] = at;
    }
    return 0;
  }
  return mesh_fail(err, MESH_ERR_PARAM, "unknown preset '%s' (known: %s)", name, rm_presetNames());
oom:
  rm_freePreset(p);
  return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
}
