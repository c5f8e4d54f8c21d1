/* t_gen.h -- base-mesh generators for tests (static inline functions only; include after mesh.h).
 * Every generator fills a zeroed mesh_Mesh with integer positions (ipos) and consistently oriented
 * faces (outward normals for closed surfaces) and returns 0, or -1 when out of memory. Free with
 * mesh_free(). Generators: tetrahedron, cube, octahedron, icosahedron, prism with n-gon caps, open
 * quad grid, quad torus, voxel surfaces (genus 1 ring, genus 2 "figure eight"), fan triangulation.
 * Allocations are cast so that C++ oracle tests (tests/tx_*.cpp) can include it too. */
#ifndef T_GEN_H
#define T_GEN_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "mesh.h"

static inline int tg_alloc(mesh_Mesh *m, uint32_t nv, uint32_t nf, uint32_t corners) {
  memset(m, 0, sizeof *m);
  m->nv = nv;
  m->nf = nf;
  m->ipos = (int32_t *)calloc(3 * (size_t)nv + 1, sizeof *m->ipos);
  m->faceStart = (uint32_t *)calloc((size_t)nf + 1, sizeof *m->faceStart);
  m->faceIdx = (uint32_t *)calloc((size_t)corners + 1, sizeof *m->faceIdx);
  if (!m->ipos || !m->faceStart || !m->faceIdx) { mesh_free(m); return -1; }
  return 0;
}

/* From static tables: pos 3*nv, faces as degree-prefixed lists. */
static inline int tg_fromTables(mesh_Mesh *m, uint32_t nv, const int32_t *pos, uint32_t nf, const uint32_t *deg,
                                const uint32_t *idx) {
  uint32_t corners = 0;
  for (uint32_t f = 0; f < nf; f++) corners += deg[f];
  if (tg_alloc(m, nv, nf, corners)) return -1;
  memcpy(m->ipos, pos, 3 * (size_t)nv * sizeof *pos);
  for (uint32_t f = 0; f < nf; f++) m->faceStart[f + 1] = m->faceStart[f] + deg[f];
  memcpy(m->faceIdx, idx, (size_t)corners * sizeof *idx);
  return 0;
}

static inline int tg_tetra(mesh_Mesh *m) {
  static const int32_t p[] = {100, 100, 100, 100, -100, -100, -100, 100, -100, -100, -100, 100};
  static const uint32_t d[] = {3, 3, 3, 3};
  static const uint32_t f[] = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  return tg_fromTables(m, 4, p, 4, d, f);
}

static inline int tg_cube(mesh_Mesh *m) {
  int32_t p[24];
  static const uint32_t d[] = {4, 4, 4, 4, 4, 4};
  /* vertex i: x = bit 0, y = bit 1, z = bit 2 */
  static const uint32_t f[] = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  for (int i = 0; i < 8; i++) {
    p[3 * i] = (i & 1) ? 100 : -100;
    p[3 * i + 1] = (i & 2) ? 100 : -100;
    p[3 * i + 2] = (i & 4) ? 100 : -100;
  }
  return tg_fromTables(m, 8, p, 6, d, f);
}

static inline int tg_octa(mesh_Mesh *m) {
  static const int32_t p[] = {100, 0, 0, -100, 0, 0, 0, 100, 0, 0, -100, 0, 0, 0, 100, 0, 0, -100};
  static const uint32_t d[] = {3, 3, 3, 3, 3, 3, 3, 3};
  static const uint32_t f[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  return tg_fromTables(m, 6, p, 8, d, f);
}

static inline int tg_icosa(mesh_Mesh *m) {
  /* (0, +-1, +-t), (+-1, +-t, 0), (+-t, 0, +-1) scaled by 100, t ~ 1.618 */
  static const int32_t p[] = {-100, 162, 0, 100, 162, 0, -100, -162, 0, 100, -162, 0,
                              0, -100, 162, 0, 100, 162, 0, -100, -162, 0, 100, -162,
                              162, 0, -100, 162, 0, 100, -162, 0, -100, -162, 0, 100};
  static const uint32_t d[20] = {3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3, 3};
  static const uint32_t f[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4,
                               11, 10, 2, 10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8,
                               3, 8, 9, 4, 9, 5, 2, 4, 11, 6, 2, 10, 8, 6, 7, 9, 8, 1};
  return tg_fromTables(m, 12, p, 20, d, f);
}

/* Prism over a regular n-gon (n >= 3): two n-gon caps and n side quads. */
static inline int tg_prism(mesh_Mesh *m, uint32_t n) {
  if (tg_alloc(m, 2 * n, n + 2, 6 * n)) return -1;
  for (uint32_t i = 0; i < n; i++) {
    double a = 2 * 3.14159265358979323846 * i / n;
    for (uint32_t z = 0; z < 2; z++) {
      int32_t *q = m->ipos + 3 * (z * n + i);
      q[0] = (int32_t)lround(100 * cos(a));
      q[1] = (int32_t)lround(100 * sin(a));
      q[2] = z ? 100 : -100;
    }
  }
  uint32_t *o = m->faceIdx, f = 0;
  for (uint32_t i = 0; i < n; i++) *o++ = n - 1 - i; /* bottom, facing -z */
  m->faceStart[++f] = n;
  for (uint32_t i = 0; i < n; i++) *o++ = n + i;     /* top, facing +z */
  m->faceStart[++f] = 2 * n;
  for (uint32_t i = 0; i < n; i++) {
    uint32_t j = (i + 1) % n;
    *o++ = i; *o++ = j; *o++ = n + j; *o++ = n + i;
    m->faceStart[f + 1] = m->faceStart[f] + 4;
    f++;
  }
  return 0;
}

/* Open w x h grid of quads in the plane z = 0 (boundary all around). */
static inline int tg_grid(mesh_Mesh *m, uint32_t w, uint32_t h) {
  if (tg_alloc(m, (w + 1) * (h + 1), w * h, 4 * w * h)) return -1;
  for (uint32_t y = 0; y <= h; y++)
    for (uint32_t x = 0; x <= w; x++) {
      int32_t *q = m->ipos + 3 * (y * (w + 1) + x);
      q[0] = (int32_t)(100 * x); q[1] = (int32_t)(100 * y); q[2] = 0;
    }
  for (uint32_t y = 0, f = 0; y < h; y++)
    for (uint32_t x = 0; x < w; x++, f++) {
      uint32_t *o = m->faceIdx + 4 * f, a = y * (w + 1) + x;
      o[0] = a; o[1] = a + 1; o[2] = a + w + 2; o[3] = a + w + 1;
      m->faceStart[f + 1] = 4 * (f + 1);
    }
  return 0;
}

/* w x h quad torus (w, h >= 3): every vertex has valence 4. */
static inline int tg_torus(mesh_Mesh *m, uint32_t w, uint32_t h) {
  if (tg_alloc(m, w * h, w * h, 4 * w * h)) return -1;
  for (uint32_t y = 0; y < h; y++)
    for (uint32_t x = 0; x < w; x++) {
      double u = 2 * 3.14159265358979323846 * x / w, v = 2 * 3.14159265358979323846 * y / h;
      int32_t *q = m->ipos + 3 * (y * w + x);
      q[0] = (int32_t)lround((300 + 100 * cos(v)) * cos(u));
      q[1] = (int32_t)lround((300 + 100 * cos(v)) * sin(u));
      q[2] = (int32_t)lround(100 * sin(v));
    }
  for (uint32_t y = 0, f = 0; y < h; y++)
    for (uint32_t x = 0; x < w; x++, f++) {
      uint32_t *o = m->faceIdx + 4 * f, x1 = (x + 1) % w, y1 = (y + 1) % h;
      o[0] = y * w + x; o[1] = y * w + x1; o[2] = y1 * w + x1; o[3] = y1 * w + x;
      m->faceStart[f + 1] = 4 * (f + 1);
    }
  return 0;
}

/* Boundary quads of a union of unit voxels; occ is an X*Y*Z array (x fastest), nonzero = filled. The
 * caller must avoid voxels touching only along an edge or at a corner (non-manifold results). */
static inline int tg_voxels(mesh_Mesh *m, uint32_t X, uint32_t Y, uint32_t Z, const uint8_t *occ) {
  static const int dir[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  uint32_t PX = X + 1, PY = Y + 1, np = PX * PY * (Z + 1), nf = 0;
#define TG_OCC(x, y, z) ((x) >= 0 && (y) >= 0 && (z) >= 0 && (x) < (int)X && (y) < (int)Y && (z) < (int)Z && \
                         occ[((uint32_t)(z) * Y + (uint32_t)(y)) * X + (uint32_t)(x)])
  for (int z = 0; z < (int)Z; z++)
    for (int y = 0; y < (int)Y; y++)
      for (int x = 0; x < (int)X; x++)
        if (TG_OCC(x, y, z))
          for (int d = 0; d < 6; d++) nf += !TG_OCC(x + dir[d][0], y + dir[d][1], z + dir[d][2]);
  uint32_t *map = (uint32_t *)malloc((size_t)np * sizeof *map), *fi = (uint32_t *)malloc(4 * (size_t)nf * sizeof *fi), nv = 0, k = 0;
  if (!map || !fi) { free(map); free(fi); return -1; }
  for (uint32_t i = 0; i < np; i++) map[i] = UINT32_MAX;
  for (int z = 0; z < (int)Z; z++)
    for (int y = 0; y < (int)Y; y++)
      for (int x = 0; x < (int)X; x++) {
        if (!TG_OCC(x, y, z)) continue;
        for (int d = 0; d < 6; d++) {
          if (TG_OCC(x + dir[d][0], y + dir[d][1], z + dir[d][2])) continue;
          int ax = d / 2, s = d % 2 == 0, u = (ax + 1) % 3, v = (ax + 2) % 3, c[4][3];
          /* corners of the face on side s of axis ax, counter-clockwise seen from outside */
          for (int i = 0; i < 4; i++) {
            int du = (i == 1 || i == 2), dv = (i >= 2);
            if (!s) { int t = du; du = dv; dv = t; }
            c[i][ax] = s; c[i][u] = du; c[i][v] = dv;
          }
          for (int i = 0; i < 4; i++)
            fi[k++] = ((uint32_t)(z + c[i][2]) * PY + (uint32_t)(y + c[i][1])) * PX + (uint32_t)(x + c[i][0]);
        }
      }
#undef TG_OCC
  for (uint32_t i = 0; i < k; i++)
    if (map[fi[i]] == UINT32_MAX) map[fi[i]] = nv++;
  if (tg_alloc(m, nv, nf, 4 * nf)) { free(map); free(fi); return -1; }
  for (uint32_t i = 0; i < np; i++)
    if (map[i] != UINT32_MAX) {
      int32_t *q = m->ipos + 3 * map[i];
      q[0] = (int32_t)(100 * (i % PX)); q[1] = (int32_t)(100 * (i / PX % PY)); q[2] = (int32_t)(100 * (i / PX / PY));
    }
  for (uint32_t i = 0; i < k; i++) m->faceIdx[i] = map[fi[i]];
  for (uint32_t f = 0; f < nf; f++) m->faceStart[f + 1] = 4 * (f + 1);
  free(map); free(fi);
  return 0;
}

/* Genus 1: a 3x3x1 ring of voxels. Genus 2: 3x5x1 with two holes. */
static inline int tg_voxelRing(mesh_Mesh *m) {
  static const uint8_t o[9] = {1, 1, 1, 1, 0, 1, 1, 1, 1};
  return tg_voxels(m, 3, 3, 1, o);
}
static inline int tg_genus2(mesh_Mesh *m) {
  static const uint8_t o[15] = {1, 1, 1, 1, 0, 1, 1, 1, 1, 1, 0, 1, 1, 1, 1};
  return tg_voxels(m, 3, 5, 1, o);
}

/* Fan triangulation of every face from its corner 0 (quads split along the 0-2 diagonal). */
static inline int tg_triangulate(mesh_Mesh *dst, const mesh_Mesh *src) {
  uint32_t nt = 0;
  for (uint32_t f = 0; f < src->nf; f++) nt += src->faceStart[f + 1] - src->faceStart[f] - 2;
  if (tg_alloc(dst, src->nv, nt, 3 * nt)) return -1;
  if (src->ipos) memcpy(dst->ipos, src->ipos, 3 * (size_t)src->nv * sizeof *src->ipos);
  uint32_t t = 0;
  for (uint32_t f = 0; f < src->nf; f++) {
    const uint32_t *c = src->faceIdx + src->faceStart[f];
    for (uint32_t j = 1; j + 1 < src->faceStart[f + 1] - src->faceStart[f]; j++, t++) {
      dst->faceIdx[3 * t] = c[0]; dst->faceIdx[3 * t + 1] = c[j]; dst->faceIdx[3 * t + 2] = c[j + 1];
      dst->faceStart[t + 1] = 3 * (t + 1);
    }
  }
  return 0;
}

#endif
