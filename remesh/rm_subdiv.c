/* rm_subdiv.c -- floating-point smooth subdivision on lift_Level tables (one step, coarse -> fine), and the
 * deterministic triangulation used to feed polygon base meshes to the triangle topology. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "remesh.h"

static void addTo(double *acc, const double *p, double w) {
  acc[0] += w * p[0];
  acc[1] += w * p[1];
  acc[2] += w * p[2];
}

/* Catmull-Clark: f = avg(corners); e = (v0 + v1 + f0 + f1)/4; v = ((n-2)v + avg(ring) + avg(faces))/n.
 * Boundary: e = (v0 + v1)/2; v = (v_first + 6v + v_last)/8 (the two boundary neighbours). */
static void subdivideQuad(const lift_Level *lv, const double *c, double *fine) {
  const uint32_t nv = lv->nv, ne = lv->ne, nf = lv->nf;
  for (uint32_t v = 0; v < nv; v++) memcpy(fine + 3 * (size_t)v, c + 3 * (size_t)v, 3 * sizeof(double));
  for (uint32_t f = 0; f < nf; f++) {
    const lift_Csr *fv = &lv->faceVerts;
    double acc[3] = {0, 0, 0};
    uint32_t a = fv->start[f], b = fv->start[f + 1];
    for (uint32_t i = a; i < b; i++) addTo(acc, c + 3 * (size_t)fv->idx[i], 1.0);
    double *o = fine + 3 * ((size_t)nv + ne + f);
    for (int k = 0; k < 3; k++) o[k] = acc[k] / (double)(b - a);
  }
  for (uint32_t e = 0; e < ne; e++) {
    const double *p0 = c + 3 * (size_t)lv->edgeVerts[2 * e], *p1 = c + 3 * (size_t)lv->edgeVerts[2 * e + 1];
    uint32_t f0 = lv->edgeFaces[2 * e], f1 = lv->edgeFaces[2 * e + 1];
    double *o = fine + 3 * ((size_t)nv + e);
    if (f1 == LIFT_NONE || f0 == LIFT_NONE) {
      for (int k = 0; k < 3; k++) o[k] = 0.5 * (p0[k] + p1[k]);
    } else {
      const double *q0 = fine + 3 * (size_t)f0, *q1 = fine + 3 * (size_t)f1;
      for (int k = 0; k < 3; k++) o[k] = 0.25 * (p0[k] + p1[k] + q0[k] + q1[k]);
    }
  }
  for (uint32_t v = 0; v < nv; v++) {
    const double *p = c + 3 * (size_t)v;
    double *o = fine + 3 * (size_t)v;
    uint32_t a = lv->vertVerts.start[v], b = lv->vertVerts.start[v + 1];
    if (lv->vertBoundary[v]) {
      const double *l = c + 3 * (size_t)lv->vertVerts.idx[a], *r = c + 3 * (size_t)lv->vertVerts.idx[b - 1];
      for (int k = 0; k < 3; k++) o[k] = 0.125 * (l[k] + r[k]) + 0.75 * p[k];
      continue;
    }
    double n = (double)(b - a), rv[3] = {0, 0, 0}, fv[3] = {0, 0, 0};
    for (uint32_t i = a; i < b; i++) addTo(rv, c + 3 * (size_t)lv->vertVerts.idx[i], 1.0);
    uint32_t fa = lv->vertFaces.start[v], fb = lv->vertFaces.start[v + 1];
    for (uint32_t i = fa; i < fb; i++) addTo(fv, fine + 3 * (size_t)lv->vertFaces.idx[i], 1.0);
    double nf2 = (double)(fb - fa);
    for (int k = 0; k < 3; k++) o[k] = ((n - 2) * p[k] + rv[k] / n + fv[k] / nf2) / n;
  }
}

/* Loop: e = 3/8 (v0 + v1) + 1/8 (w0 + w1); v = alpha v + (1 - alpha)/n sum(ring),
 * alpha = 3/8 + (3/8 + cos(2 pi / n)/4)^2. Boundary: e = (v0 + v1)/2, v = 3/4 v + 1/8 (l + r). */
static void subdivideTri(const lift_Level *lv, const double *c, double *fine) {
  const uint32_t nv = lv->nv, ne = lv->ne;
  const double pi = 3.14159265358979323846;
  for (uint32_t e = 0; e < ne; e++) {
    const double *p0 = c + 3 * (size_t)lv->edgeVerts[2 * e], *p1 = c + 3 * (size_t)lv->edgeVerts[2 * e + 1];
    uint32_t w0 = lv->edgeWings[2 * e], w1 = lv->edgeWings[2 * e + 1];
    double *o = fine + 3 * ((size_t)nv + e);
    if (w0 == LIFT_NONE || w1 == LIFT_NONE) {
      for (int k = 0; k < 3; k++) o[k] = 0.5 * (p0[k] + p1[k]);
    } else {
      const double *q0 = c + 3 * (size_t)w0, *q1 = c + 3 * (size_t)w1;
      for (int k = 0; k < 3; k++) o[k] = 0.375 * (p0[k] + p1[k]) + 0.125 * (q0[k] + q1[k]);
    }
  }
  for (uint32_t v = 0; v < nv; v++) {
    const double *p = c + 3 * (size_t)v;
    double *o = fine + 3 * (size_t)v;
    uint32_t a = lv->vertVerts.start[v], b = lv->vertVerts.start[v + 1];
    if (lv->vertBoundary[v]) {
      const double *l = c + 3 * (size_t)lv->vertVerts.idx[a], *r = c + 3 * (size_t)lv->vertVerts.idx[b - 1];
      for (int k = 0; k < 3; k++) o[k] = 0.125 * (l[k] + r[k]) + 0.75 * p[k];
      continue;
    }
    double n = (double)(b - a), t = 0.375 + 0.25 * cos(2 * pi / n), alpha = 0.375 + t * t;
    double rv[3] = {0, 0, 0};
    for (uint32_t i = a; i < b; i++) addTo(rv, c + 3 * (size_t)lv->vertVerts.idx[i], 1.0);
    for (int k = 0; k < 3; k++) o[k] = alpha * p[k] + (1 - alpha) / n * rv[k];
  }
}

/* Doo-Sabin: corner i of an n-gon = sum_j a_{j-i} v_j, a_0 = (n+5)/(4n), a_j = (3 + 2cos(2 pi j/n))/(4n). */
static void subdivideDual(const lift_Level *lv, const double *c, double *fine) {
  const double pi = 3.14159265358979323846;
  double w[MESH_MAX_FACE_DEGREE];
  uint32_t wn = 0;
  for (uint32_t f = 0; f < lv->nf; f++) {
    uint32_t a = lv->faceVerts.start[f], n = lv->faceVerts.start[f + 1] - a;
    if (n != wn) {
      for (uint32_t j = 0; j < n; j++)
        w[j] = j == 0 ? (n + 5.0) / (4.0 * n) : (3.0 + 2.0 * cos(2 * pi * j / n)) / (4.0 * n);
      wn = n;
    }
    for (uint32_t i = 0; i < n; i++) {
      double *o = fine + 3 * (size_t)lv->faceCorners.idx[a + i];
      o[0] = o[1] = o[2] = 0;
      for (uint32_t j = 0; j < n; j++) addTo(o, c + 3 * (size_t)lv->faceVerts.idx[a + j], w[(j + n - i) % n]);
    }
  }
}

void rm_subdivide(const lift_Level *lev, const double *coarse, double *fine) {
  if (lev->topo == LIFT_TOPO_QUAD) subdivideQuad(lev, coarse, fine);
  else if (lev->topo == LIFT_TOPO_TRI) subdivideTri(lev, coarse, fine);
  else subdivideDual(lev, coarse, fine);
}

int rm_triangulate(const mesh_Mesh *in, mesh_Mesh *out, mesh_Err *err) {
  memset(out, 0, sizeof *out);
  uint64_t nt = 0;
  for (uint32_t f = 0; f < in->nf; f++) {
    uint32_t d = in->faceStart[f + 1] - in->faceStart[f];
    if (d < 3) {
      if (err) snprintf(err->msg, sizeof err->msg, "face %u has %u corners", f, d);
      return MESH_ERR_INVALID;
    }
    nt += d - 2;
  }
  if (nt > MESH_MAX_VERTICES) {
    if (err) snprintf(err->msg, sizeof err->msg, "too many triangles (%llu)", (unsigned long long)nt);
    return MESH_ERR_LIMIT;
  }
  out->nv = in->nv;
  out->nf = (uint32_t)nt;
  out->faceStart = malloc(sizeof(uint32_t) * (nt + 1));
  out->faceIdx = malloc(sizeof(uint32_t) * (3 * nt + 1));
  if (in->fpos) out->fpos = malloc(sizeof(double) * 3 * ((size_t)in->nv + 1));
  if (in->ipos) out->ipos = malloc(sizeof(int32_t) * 3 * ((size_t)in->nv + 1));
  if (!out->faceStart || !out->faceIdx || (in->fpos && !out->fpos) || (in->ipos && !out->ipos)) {
    mesh_free(out);
    if (err) snprintf(err->msg, sizeof err->msg, "out of memory");
    return MESH_ERR_MEMORY;
  }
  if (in->fpos) memcpy(out->fpos, in->fpos, sizeof(double) * 3 * in->nv);
  if (in->ipos) memcpy(out->ipos, in->ipos, sizeof(int32_t) * 3 * in->nv);
  out->hasQuant = in->hasQuant;
  memcpy(out->origin, in->origin, sizeof out->origin);
  out->step = in->step;
  uint32_t t = 0;
  out->faceStart[0] = 0;
  for (uint32_t f = 0; f < in->nf; f++) {
    const uint32_t *c = in->faceIdx + in->faceStart[f];
    uint32_t d = in->faceStart[f + 1] - in->faceStart[f];
    for (uint32_t j = 1; j + 1 < d; j++) {
      uint32_t *o = out->faceIdx + 3 * (size_t)t;
      o[0] = c[0];
      o[1] = c[j];
      o[2] = c[j + 1];
      t++;
      out->faceStart[t] = 3 * t;
    }
  }
  return 0;
}
