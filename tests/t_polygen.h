/* t_polygen.h -- small polygon meshes (cube, prisms, bipyramids, tori) with positions, for the lift/
 * tests. Header of static functions; include after test.h. */
#ifndef T_POLYGEN_H
#define T_POLYGEN_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define G_MAXV 512
#define G_MAXC 2048
typedef struct {
  const char *name;
  uint32_t nv, nf;
  uint32_t start[G_MAXV + 1], idx[G_MAXC];
  double pos[3 * G_MAXV];
} g_Mesh;

static inline void g_face(g_Mesh *m, int n, const uint32_t *c) {
  if (m->nf == 0) m->start[0] = 0;
  for (int i = 0; i < n; i++) m->idx[m->start[m->nf] + i] = c[i];
  m->start[m->nf + 1] = m->start[m->nf] + (uint32_t)n;
  m->nf++;
}
static inline void g_vert(g_Mesh *m, double x, double y, double z) {
  m->pos[3 * m->nv] = x, m->pos[3 * m->nv + 1] = y, m->pos[3 * m->nv + 2] = z;
  m->nv++;
}
static inline void g_cube(g_Mesh *m) {
  static const uint32_t F[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  memset(m, 0, sizeof *m);
  m->name = "cube";
  for (int i = 0; i < 8; i++) g_vert(m, (i & 1) ^ ((i >> 1) & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
  for (int f = 0; f < 6; f++) g_face(m, 4, F[f]);
}
/* n-gon prism: caps are n-gons, all vertices valence 3 */
static inline void g_prism(g_Mesh *m, int n, int caps) {
  memset(m, 0, sizeof *m);
  m->name = caps ? "prism" : "open cylinder";
  for (int s = 0; s < 2; s++)
    for (int i = 0; i < n; i++) g_vert(m, cos(2 * M_PI * i / n), sin(2 * M_PI * i / n), s ? 1 : -1);
  uint32_t c[128];
  if (caps) {
    for (int i = 0; i < n; i++) c[i] = (uint32_t)(n - 1 - i);
    g_face(m, n, c);
    for (int i = 0; i < n; i++) c[i] = (uint32_t)(n + i);
    g_face(m, n, c);
  }
  for (int i = 0; i < n; i++) {
    uint32_t q[4] = {(uint32_t)i, (uint32_t)((i + 1) % n), (uint32_t)(n + (i + 1) % n), (uint32_t)(n + i)};
    g_face(m, 4, q);
  }
}
/* bipyramid: two apices of valence n, triangles; open = one pyramid only (boundary ring) */
static inline void g_bipyramid(g_Mesh *m, int n, int open) {
  memset(m, 0, sizeof *m);
  m->name = open ? "open cone" : "bipyramid";
  for (int i = 0; i < n; i++) g_vert(m, cos(2 * M_PI * i / n), sin(2 * M_PI * i / n), 0.1 * (i % 3));
  g_vert(m, 0, 0, 1.3);
  if (!open) g_vert(m, 0.1, 0, -1.1);
  for (int i = 0; i < n; i++) {
    uint32_t t[3] = {(uint32_t)i, (uint32_t)((i + 1) % n), (uint32_t)n};
    g_face(m, 3, t);
    if (!open) {
      uint32_t u[3] = {(uint32_t)((i + 1) % n), (uint32_t)i, (uint32_t)n + 1};
      g_face(m, 3, u);
    }
  }
}
static inline void g_torus(g_Mesh *m, int a, int b) {
  memset(m, 0, sizeof *m);
  m->name = "torus";
  for (int i = 0; i < a; i++)
    for (int j = 0; j < b; j++) {
      double u = 2 * M_PI * i / a, v = 2 * M_PI * j / b;
      g_vert(m, (2 + cos(v)) * cos(u), (2 + cos(v)) * sin(u), sin(v));
    }
  for (int i = 0; i < a; i++)
    for (int j = 0; j < b; j++) {
      uint32_t q[4] = {(uint32_t)(i * b + j), (uint32_t)(((i + 1) % a) * b + j), (uint32_t)(((i + 1) % a) * b + (j + 1) % b),
                       (uint32_t)(i * b + (j + 1) % b)};
      g_face(m, 4, q);
    }
}

#endif
