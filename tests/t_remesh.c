/* t_remesh.c -- remesher core: fields, projection, subdivision rules, preset counts per level for every
 * topology, residual bounds, quantized output read back and detected, determinism. */
#define _POSIX_C_SOURCE 200809L /* mkdtemp */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "mesh_hier.h"
#include "remesh.h"
#include "test.h"

static char g_dir[256]; /* scratch directory for files, removed at the end */

static int near3(const double *p, double x, double y, double z, double tol) {
  return fabs(p[0] - x) <= tol && fabs(p[1] - y) <= tol && fabs(p[2] - z) <= tol;
}

/* ---- fields and projection -------------------------------------------------------------------------- */
static void testGaussField(t_Counts *tc) {
  rm_Gaussian g = {{1.0, -2.0, 0.5}, 0.8, 2.0};
  rm_Field f;
  mesh_Err err;
  CHECK(tc, rm_gaussField(&f, &g, 1, &err) == 0);
  /* gradient against central differences */
  unsigned long long s = 7;
  int gradOk = 1;
  for (int i = 0; i < 50; i++) {
    double p[3], v, gr[3];
    for (int k = 0; k < 3; k++) p[k] = g.c[k] + ((double)(t_rand(&s) % 2001) / 1000.0 - 1.0) * 1.5;
    f.eval(&f, p, &v, gr);
    for (int k = 0; k < 3; k++) {
      double a[3] = {p[0], p[1], p[2]}, b[3] = {p[0], p[1], p[2]}, va, vb, dummy[3];
      a[k] += 1e-6;
      b[k] -= 1e-6;
      f.eval(&f, a, &va, dummy);
      f.eval(&f, b, &vb, dummy);
      if (fabs((va - vb) / 2e-6 - gr[k]) > 1e-6) gradOk = 0;
    }
  }
  CHECK(tc, gradOk);
  /* projection onto a sphere of radius sigma*sqrt(ln(w/iso)), also from far away (tiny gradient, capped steps)
   * and from near the centre */
  const double iso = 0.5, r = g.sigma * sqrt(log(g.weight / iso));
  int conv = 1, onSphere = 1;
  for (int i = 0; i < 200; i++) {
    double d[3], n = 0;
    for (int k = 0; k < 3; k++) {
      d[k] = (double)(t_rand(&s) % 2001) / 1000.0 - 1.0;
      n += d[k] * d[k];
    }
    n = sqrt(n);
    if (n < 1e-3) continue;
    double dist = i < 50 ? 0.05 : i < 100 ? 6.0 * g.sigma : (double)(t_rand(&s) % 3000) / 1000.0;
    double p[3], res;
    for (int k = 0; k < 3; k++) p[k] = g.c[k] + d[k] / n * dist;
    if (!rm_project(&f, iso, NULL, p, &res) || !(res <= 1e-9)) conv = 0;
    double q = sqrt((p[0] - g.c[0]) * (p[0] - g.c[0]) + (p[1] - g.c[1]) * (p[1] - g.c[1]) +
                    (p[2] - g.c[2]) * (p[2] - g.c[2]));
    if (fabs(q - r) > 1e-8) onSphere = 0;
  }
  CHECK(tc, conv);
  CHECK(tc, onSphere);
  /* no surface: iso above the maximum value */
  double p[3] = {1.5, -2.0, 0.5}, res;
  CHECK(tc, rm_project(&f, 3.0, NULL, p, &res) == 0);
  /* at the centre the gradient vanishes: plain Newton fails, the hint line (here +z) finds the sphere at
   * distance r, beyond the first search radius (reach 0.3, then 1.2) */
  double c[3] = {1.0, -2.0, 0.5}, c2[3] = {1.0, -2.0, 0.5}, dir[3] = {0, 0, 2};
  CHECK(tc, rm_project(&f, iso, NULL, c, &res) == 0);
  CHECK(tc, rm_projectNear(&f, iso, NULL, c2, dir, 0.3, &res) == 1 && res <= 1e-9);
  CHECK(tc, c2[0] == 1.0 && c2[1] == -2.0 && fabs(fabs(c2[2] - 0.5) - r) < 1e-8);
  /* from just inside the sphere, Newton's result stays within the reach */
  double c3[3] = {1.0 + 0.9 * r, -2.0, 0.5}, far[3] = {0, 1, 0};
  CHECK(tc, rm_projectNear(&f, iso, NULL, c3, far, 0.2, &res) == 1 && fabs(c3[0] - 1.0 - r) < 1e-8 &&
                fabs(c3[1] + 2.0) < 1e-12);
  rm_freeField(&f);
  CHECK(tc, f.eval == NULL && f.ctx == NULL);
  /* invalid Gaussians */
  rm_Gaussian bad = {{0, 0, 0}, 0.0, 1.0};
  CHECK(tc, rm_gaussField(&f, &bad, 1, &err) == MESH_ERR_PARAM);
  bad.sigma = NAN;
  CHECK(tc, rm_gaussField(&f, &bad, 1, &err) == MESH_ERR_PARAM);
  CHECK(tc, rm_gaussField(&f, &g, 0, &err) == MESH_ERR_PARAM);
}

static void testGaussFile(t_Counts *tc) {
  char path[300];
  snprintf(path, sizeof path, "%s/gauss.txt", g_dir);
  FILE *fp = fopen(path, "w");
  CHECK(tc, fp != NULL);
  if (!fp) return;
  fprintf(fp, "# two blobs\n-1 0 0 1 1\n\n  1 0 0 1 1   # right\r\n0 0 2.5 0.5 -0.25\n");
  fclose(fp);
  rm_Gaussian *g = NULL;
  int n = 0;
  mesh_Err err;
  CHECK(tc, rm_readGaussians(path, &g, &n, &err) == 0);
  CHECK(tc, n == 3);
  if (n == 3) {
    CHECK(tc, g[0].c[0] == -1 && g[1].c[0] == 1 && g[2].c[2] == 2.5 && g[2].sigma == 0.5 && g[2].weight == -0.25);
  }
  free(g);
  const char *bad[] = {"1 2 3 4\n", "1 2 3 4 5 6\n", "1 2 x 4 5\n", "# only a comment\n", ""};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    fp = fopen(path, "w");
    fputs(bad[i], fp);
    fclose(fp);
    g = NULL;
    int r = rm_readGaussians(path, &g, &n, &err);
    CHECKF(tc, r == MESH_ERR_FORMAT && g == NULL, "case %zu: %d", i, r);
  }
  remove(path);
  CHECK(tc, rm_readGaussians("/nonexistent/t_remesh.txt", &g, &n, &err) == MESH_ERR_IO);
}

/* ---- subdivision rules ------------------------------------------------------------------------------ */
static const uint32_t k_cubeFaces[24] = {0, 1, 3, 2, 0, 4, 5, 1, 2, 3, 7, 6, 0, 2, 6, 4, 1, 5, 7, 3, 4, 6, 7, 5};
static void cubePos(double *p) {
  for (int i = 0; i < 8; i++) {
    p[3 * i] = (i & 4) ? 1 : -1;
    p[3 * i + 1] = (i & 2) ? 1 : -1;
    p[3 * i + 2] = (i & 1) ? 1 : -1;
  }
}

static void testSubdivRules(t_Counts *tc) {
  mesh_Err err;
  uint32_t cs[7] = {0, 4, 8, 12, 16, 20, 24};
  double c[24], fine[3 * 64];
  cubePos(c);
  mesh_Hier h;
  /* Catmull-Clark on the cube: corner (valence 3) -> 5/9, edge point -> (3/4, 3/4, 0)-type, face point = centre */
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 1, 8, 6, cs, k_cubeFaces, 0, &err) == 0);
  const lift_Level *lv = &h.lev[0];
  rm_subdivide(lv, c, fine);
  int ok = 1;
  for (uint32_t v = 0; v < 8; v++)
    ok &= near3(fine + 3 * v, c[3 * v] * 5 / 9, c[3 * v + 1] * 5 / 9, c[3 * v + 2] * 5 / 9, 1e-15);
  for (uint32_t e = 0; e < lv->ne; e++) {
    const double *a = c + 3 * lv->edgeVerts[2 * e], *b = c + 3 * lv->edgeVerts[2 * e + 1], *q = fine + 3 * (8 + e);
    for (int k = 0; k < 3; k++) ok &= fabs(q[k] - (a[k] == b[k] ? 0.75 * a[k] : 0.0)) < 1e-15;
  }
  for (uint32_t f = 0; f < 6; f++) {
    const double *q = fine + 3 * (8 + 12 + f);
    double s = fabs(q[0]) + fabs(q[1]) + fabs(q[2]);
    ok &= fabs(s - 1.0) < 1e-15 && (fabs(q[0]) == 1 || fabs(q[1]) == 1 || fabs(q[2]) == 1);
  }
  CHECK(tc, ok);
  mesh_freeHier(&h);

  /* Doo-Sabin on the cube: corner of v in a face = 9/16 v + 3/16 (two neighbours) + 1/16 opposite,
   * e.g. (1,1,1) in the face x = 1 -> (1, 1/2, 1/2) */
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_DUAL, 1, 8, 6, cs, k_cubeFaces, 0, &err) == 0);
  lv = &h.lev[0];
  rm_subdivide(lv, c, fine);
  ok = lv->nFine == 24;
  for (uint32_t f = 0; f < 6; f++)
    for (uint32_t j = 0; j < 4; j++) {
      const double *v = c + 3 * lv->faceVerts.idx[4 * f + j], *q = fine + 3 * lv->faceCorners.idx[4 * f + j];
      /* the face's normal axis keeps its value; the other two coordinates halve */
      int axis = -1;
      for (int k = 0; k < 3; k++) {
        int same = 1;
        for (uint32_t i = 0; i < 4; i++) same &= c[3 * lv->faceVerts.idx[4 * f + i] + k] == v[k];
        if (same) axis = k;
      }
      for (int k = 0; k < 3; k++) ok &= fabs(q[k] - (k == axis ? v[k] : 0.5 * v[k])) < 1e-15;
    }
  CHECK(tc, ok);
  mesh_freeHier(&h);

  /* Loop on the octahedron: vertex (valence 4) -> 33/64 v, edge (a, b) -> 3/8 (a + b) */
  static const double oct[18] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  static const uint32_t of[24] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  uint32_t os[9] = {0, 3, 6, 9, 12, 15, 18, 21, 24};
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_TRI, 1, 6, 8, os, of, 0, &err) == 0);
  lv = &h.lev[0];
  rm_subdivide(lv, oct, fine);
  ok = lv->nFine == 18;
  for (uint32_t v = 0; v < 6; v++)
    ok &= near3(fine + 3 * v, oct[3 * v] * 33 / 64, oct[3 * v + 1] * 33 / 64, oct[3 * v + 2] * 33 / 64, 1e-15);
  for (uint32_t e = 0; e < 12; e++) {
    const double *a = oct + 3 * lv->edgeVerts[2 * e], *b = oct + 3 * lv->edgeVerts[2 * e + 1];
    ok &= near3(fine + 3 * (6 + e), 0.375 * (a[0] + b[0]), 0.375 * (a[1] + b[1]), 0.375 * (a[2] + b[2]), 1e-15);
  }
  CHECK(tc, ok);
  mesh_freeHier(&h);

  /* boundary rules on an open 2x1 strip of quads: boundary edge points are midpoints, boundary vertices
   * (l + 6v + r)/8; the interior edge (shared by both quads) uses the face points */
  static const double strip[18] = {0, 0, 0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 1, 1, 0, 2, 1, 0};
  static const uint32_t sf[8] = {0, 1, 4, 3, 1, 2, 5, 4};
  uint32_t ss[3] = {0, 4, 8};
  CHECK(tc, mesh_buildHier(&h, LIFT_TOPO_QUAD, 1, 6, 2, ss, sf, 0, &err) == 0);
  lv = &h.lev[0];
  rm_subdivide(lv, strip, fine);
  ok = 1;
  for (uint32_t e = 0; e < lv->ne; e++) {
    uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
    const double *q = fine + 3 * (6 + e);
    if ((a == 1 && b == 4) || (a == 4 && b == 1)) ok &= near3(q, 1.0, 0.5, 0.0, 1e-15); /* interior */
    else ok &= near3(q, 0.5 * (strip[3 * a] + strip[3 * b]), 0.5 * (strip[3 * a + 1] + strip[3 * b + 1]), 0, 1e-15);
  }
  /* vertex 1 = (1,0,0): boundary neighbours (0,0,0) and (2,0,0) -> stays; vertex 0: (1,0,0), (0,1,0) */
  ok &= near3(fine + 3 * 1, 1.0, 0.0, 0.0, 1e-15);
  ok &= near3(fine + 3 * 0, 0.125, 0.125, 0.0, 1e-15);
  CHECK(tc, ok);
  mesh_freeHier(&h);

  /* triangulation: fan from corner 0 */
  mesh_Mesh pm = {0}, tm;
  uint32_t pfs[3] = {0, 4, 9}, pfi[9] = {0, 1, 2, 3, 0, 3, 4, 5, 6};
  pm.nv = 7;
  pm.nf = 2;
  pm.faceStart = pfs;
  pm.faceIdx = pfi;
  CHECK(tc, rm_triangulate(&pm, &tm, &err) == 0);
  static const uint32_t expTri[15] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5, 0, 5, 6};
  CHECK(tc, tm.nf == 5 && tm.faceStart[5] == 15 && !memcmp(tm.faceIdx, expTri, sizeof expTri));
  mesh_free(&tm);
}

/* ---- presets ----------------------------------------------------------------------------------------- */
static int64_t distinctEdges(const uint32_t *fs, const uint32_t *fi, uint32_t nf) {
  int64_t e = 0;
  /* O(H^2) is fine for base meshes: count each undirected edge once, at its first occurrence */
  for (uint32_t f = 0; f < nf; f++)
    for (uint32_t j = fs[f]; j < fs[f + 1]; j++) {
      uint32_t a = fi[j], b = fi[j + 1 < fs[f + 1] ? j + 1 : fs[f]];
      int seen = 0;
      for (uint32_t g = 0; g <= f && !seen; g++)
        for (uint32_t i = fs[g]; i < fs[g + 1] && !seen; i++) {
          if (g == f && i >= j) break;
          uint32_t c = fi[i], d = fi[i + 1 < fs[g + 1] ? i + 1 : fs[g]];
          seen = (a == c && b == d) || (a == d && b == c);
        }
      e += !seen;
    }
  return e;
}

static void testPreset(t_Counts *tc, const char *name, lift_Topology topo, int L) {
  mesh_Err err;
  rm_Preset p;
  CHECK(tc, rm_preset(&p, name, &err) == 0);
  mesh_Mesh b = p.base, tri;
  memset(&tri, 0, sizeof tri);
  if (topo == LIFT_TOPO_TRI) {
    CHECK(tc, rm_triangulate(&p.base, &tri, &err) == 0);
    b = tri;
  }
  /* expected counts from the base counts */
  uint64_t V = b.nv, F = b.nf, H = b.faceStart[b.nf], E = (uint64_t)distinctEdges(b.faceStart, b.faceIdx, b.nf);
  uint64_t expV[MESH_MAX_LEVELS + 1], expF[MESH_MAX_LEVELS + 1], expE = 0;
  expV[0] = V;
  expF[0] = F;
  for (int k = 0; k < L; k++) {
    uint64_t V2, E2, F2, H2;
    if (topo == LIFT_TOPO_QUAD) { V2 = V + E + F; E2 = 2 * E + H; F2 = H; H2 = 4 * H; }
    else if (topo == LIFT_TOPO_TRI) { V2 = V + E; E2 = 2 * E + 3 * F; F2 = 4 * F; H2 = 3 * F2; }
    else { V2 = H; E2 = 2 * H; F2 = F + E + V; H2 = 2 * H + 4 * E; } /* Doo-Sabin: H = 2E on a closed mesh */
    V = V2; E = E2; F = F2; H = H2;
    expV[k + 1] = V;
    expF[k + 1] = F;
  }
  expE = E;
  mesh_Mesh m;
  rm_Report r;
  int rc = rm_presetMesh(name, topo, L, &m, &r, &err);
  CHECKF(tc, rc == 0, "%s topo %d: %s", name, (int)topo, err.msg);
  if (rc) {
    rm_freePreset(&p);
    mesh_free(&tri);
    return;
  }
  int countsOk = r.levels == L;
  for (int k = 0; k <= L; k++) countsOk &= r.nVerts[k] == expV[k] && r.nFaces[k] == expF[k];
  CHECKF(tc, countsOk, "%s topo %d: level counts", name, (int)topo);
  CHECKF(tc, m.nv == expV[L] && m.nf == expF[L] && r.nv == m.nv && r.nf == m.nf && r.ne == expE,
         "%s topo %d: %u V %u F, expected %llu %llu", name, (int)topo, m.nv, m.nf, (unsigned long long)expV[L],
         (unsigned long long)expF[L]);
  CHECK(tc, r.components == 1 && r.genus == 0);
  CHECKF(tc, r.nonConverged == 0 && r.maxRes <= 1e-9 && r.rmsRes <= r.maxRes, "%s topo %d: %u, %g", name, (int)topo,
         r.nonConverged, r.maxRes);
  CHECKF(tc, r.flipped == 0 && r.minAngle > 20.0, "%s topo %d: flipped %u, min angle %g", name, (int)topo,
         r.flipped, r.minAngle);
  /* quantized output: the preset's quantum, origin 0; every vertex within half a grid diagonal of the surface,
   * checked here independently with the field */
  CHECK(tc, m.ipos && !m.fpos && m.hasQuant && m.step == p.step && m.origin[0] == 0 && m.origin[1] == 0 &&
                m.origin[2] == 0);
  double worst = 0;
  for (uint32_t i = 0; m.ipos && i < m.nv; i++) {
    double q[3], v, g[3];
    for (int k = 0; k < 3; k++) q[k] = m.step * m.ipos[3 * i + k];
    p.field.eval(&p.field, q, &v, g);
    double res = fabs(v - p.iso) / sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
    if (res > worst) worst = res;
  }
  CHECKF(tc, worst <= 0.5 * sqrt(3.0) * m.step * 1.01 && fabs(worst - r.maxResQ) <= 1e-12 * (1 + worst),
         "%s topo %d: quantized residual %g (report %g, step %g)", name, (int)topo, worst, r.maxResQ, m.step);
  CHECK(tc, mesh_validate(&m, 0, &err) == 0);

  /* written file read back: identical coordinates, faces and quantization */
  char path[300];
  snprintf(path, sizeof path, "%s/%s_%d.ply", g_dir, name, (int)topo);
  CHECK(tc, rm_writePly(path, &m, &err) == 0);
  mesh_Mesh back;
  memset(&back, 0, sizeof back);
  rc = mesh_read(&back, path, MESH_FMT_AUTO, &err);
  CHECKF(tc, rc == 0, "%s", err.msg);
  if (!rc) {
    CHECK(tc, back.nv == m.nv && back.nf == m.nf && back.ipos && back.hasQuant && back.step == m.step &&
                  !memcmp(back.origin, m.origin, sizeof m.origin));
    CHECK(tc, back.ipos && !memcmp(back.ipos, m.ipos, sizeof(int32_t) * 3 * m.nv));
    CHECK(tc, !memcmp(back.faceStart, m.faceStart, sizeof(uint32_t) * (m.nf + 1)) &&
                  !memcmp(back.faceIdx, m.faceIdx, sizeof(uint32_t) * m.faceStart[m.nf]));
    mesh_Detect d;
    memset(&d, 0, sizeof d);
    rc = mesh_detect(&d, &back, (int)topo, MESH_MAX_LEVELS, &err);
    /* Quad splits and Doo-Sabin steps are symmetric under duality (v <-> f points, V- <-> F-faces), so the
     * detector may legitimately find the dual base (F0 vertices, V0 faces) for those topologies. */
    int sameBase = d.baseNv == expV[0] && d.baseNf == expF[0];
    int dualBase = topo != LIFT_TOPO_TRI && d.baseNv == expF[0] && d.baseNf == expV[0];
    CHECKF(tc, rc == 0 && d.levels == L && (sameBase || dualBase),
           "%s topo %d: detected %d levels, base %u V %u F (%s)", name, (int)topo, d.levels, d.baseNv, d.baseNf,
           err.msg);
    mesh_freeDetect(&d);
  }
  mesh_free(&back);
  remove(path);

  /* determinism: a second run gives the same bytes */
  mesh_Mesh m2;
  CHECK(tc, rm_presetMesh(name, topo, L, &m2, NULL, &err) == 0);
  void *b1 = NULL, *b2 = NULL;
  size_t n1 = 0, n2 = 0;
  CHECK(tc, mesh_writeMem(&m, NULL, &b1, &n1, &err) == 0 && mesh_writeMem(&m2, NULL, &b2, &n2, &err) == 0);
  CHECK(tc, n1 == n2 && n1 > 0 && b1 && b2 && !memcmp(b1, b2, n1));
  free(b1);
  free(b2);
  mesh_free(&m2);
  mesh_free(&m);
  mesh_free(&tri);
  rm_freePreset(&p);
}

/* o.foldRepair: 0 is the preset path byte for byte; > 0 (projection along the mesh normal + fold repair per
 * level) still lands every vertex on the surface, keeps the counts, flips nothing, keeps the smallest angle
 * within 5% (five-blobs gains 5-11 degrees), and is deterministic. */
static void testFoldRepair(t_Counts *tc, const char *name, lift_Topology topo) {
  mesh_Err err;
  rm_Preset p;
  if (rm_preset(&p, name, &err)) {
    CHECK(tc, 0);
    return;
  }
  const int L = 3;
  rm_Options o;
  rm_defaultOptions(&o);
  o.topo = topo;
  o.levels = L;
  o.iso = p.iso;
  o.step = p.step;
  CHECK(tc, o.foldRepair == 0);
  mesh_Mesh m0, m1, m2, mp;
  rm_Report r0, r1;
  memset(&r1, 0, sizeof r1);
  int rc0 = rm_remesh(&p.field, &p.base, &o, &m0, &r0, &err);
  o.foldRepair = 10;
  int rc1 = rm_remesh(&p.field, &p.base, &o, &m1, &r1, &err);
  int rc2 = rm_remesh(&p.field, &p.base, &o, &m2, NULL, &err);
  int rcp = rm_presetMesh(name, topo, L, &mp, NULL, &err);
  CHECKF(tc, rc0 == 0 && rc1 == 0 && rc2 == 0 && rcp == 0, "%s topo %d: %s", name, (int)topo, err.msg);
  if (rc0 == 0 && rc1 == 0 && rc2 == 0 && rcp == 0) {
    void *b[4] = {NULL, NULL, NULL, NULL};
    size_t n[4] = {0, 0, 0, 0};
    const mesh_Mesh *ms[4] = {&m0, &mp, &m1, &m2};
    int ok = 1;
    for (int i = 0; i < 4; i++) ok &= mesh_writeMem(ms[i], NULL, &b[i], &n[i], &err) == 0;
    CHECK(tc, ok);
    CHECKF(tc, ok && n[0] == n[1] && !memcmp(b[0], b[1], n[0]), "%s topo %d: foldRepair 0 differs from the preset path",
           name, (int)topo);
    CHECKF(tc, ok && n[2] == n[3] && !memcmp(b[2], b[3], n[2]), "%s topo %d: foldRepair not deterministic", name,
           (int)topo);
    CHECKF(tc, ok && !(n[0] == n[2] && !memcmp(b[0], b[2], n[0])), "%s topo %d: foldRepair changed nothing", name,
           (int)topo);
    for (int i = 0; i < 4; i++) free(b[i]);
    CHECK(tc, m1.nv == m0.nv && m1.nf == m0.nf && r1.ne == r0.ne && r1.genus == r0.genus &&
                  r1.components == r0.components);
    CHECK(tc, !memcmp(m1.faceIdx, m0.faceIdx, sizeof(uint32_t) * m0.faceStart[m0.nf]));
    CHECKF(tc, r1.nonConverged == 0 && r1.maxRes <= 1e-9, "%s topo %d: foldRepair: %u not converged, max res %g", name,
           (int)topo, r1.nonConverged, r1.maxRes);
    CHECKF(tc, r1.flipped == 0 && r1.minAngle >= 0.95 * r0.minAngle && r1.minAngle > 25.0, "%s topo %d: foldRepair: flipped %u, min angle %.3f "
           "(without %.3f)", name, (int)topo, r1.flipped, r1.minAngle, r0.minAngle);
    CHECK(tc, mesh_validate(&m1, 0, &err) == 0);
    printf("t_remesh: %s topo %d, %d levels: min angle %.2f -> %.2f deg with foldRepair\n", name, (int)topo, L,
           r0.minAngle, r1.minAngle);
  }
  if (!rc0) mesh_free(&m0);
  if (!rc1) mesh_free(&m1);
  if (!rc2) mesh_free(&m2);
  if (!rcp) mesh_free(&mp);
  rm_freePreset(&p);
}

static void testPipelineErrors(t_Counts *tc) {
  mesh_Err err;
  rm_Preset p;
  CHECK(tc, rm_preset(&p, "no-such-preset", &err) == MESH_ERR_PARAM);
  CHECK(tc, rm_preset(&p, "two-blobs", &err) == 0);
  rm_Options o;
  rm_defaultOptions(&o);
  o.levels = 2;
  mesh_Mesh m;
  o.iso = 5.0; /* the field never exceeds ~1.2 */
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == MESH_ERR_INVALID);
  CHECK(tc, m.nv == 0 && m.ipos == NULL && m.fpos == NULL);
  o.iso = 0.5;
  o.levels = MESH_MAX_LEVELS + 1;
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == MESH_ERR_PARAM);
  o.levels = 9;
  o.maxVertices = 100000; /* level 9 has 3.67 M vertices: refused before allocating */
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == MESH_ERR_LIMIT);
  o.maxVertices = 0;
  o.levels = 2;
  o.step = 1e-9; /* coordinates beyond LIFT_MAX_COORD */
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == MESH_ERR_LIMIT);
  o.step = 0;
  o.bits = 12; /* bounding-box quantization: values in [0, 4095], extent exactly 4095 steps */
  rm_Report r;
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, &r, &err) == 0);
  int32_t lo = INT32_MAX, hi = INT32_MIN;
  for (uint32_t i = 0; m.ipos && i < 3 * m.nv; i++) {
    if (m.ipos[i] < lo) lo = m.ipos[i];
    if (m.ipos[i] > hi) hi = m.ipos[i];
  }
  CHECK(tc, lo == 0 && hi == 4095 && m.hasQuant);
  mesh_free(&m);
  o.bits = 0; /* no quantization: float output */
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, &r, &err) == 0);
  CHECK(tc, m.fpos && !m.ipos && !m.hasQuant && m.nv == 226);
  mesh_free(&m);
  rm_freePreset(&p);
  /* writing into a missing directory fails and leaves nothing */
  CHECK(tc, rm_presetMesh("five-blobs", LIFT_TOPO_QUAD, 1, &m, NULL, &err) == 0);
  CHECK(tc, rm_writePly("/nonexistent-dir/x.ply", &m, &err) == MESH_ERR_IO);
  mesh_free(&m);
}

int main(void) {
  t_Counts tc = {0, 0};
  const char *tmp = getenv("TMPDIR");
  snprintf(g_dir, sizeof g_dir, "%s/t_remesh.XXXXXX", tmp && *tmp ? tmp : "/tmp");
  if (!mkdtemp(g_dir)) {
    perror("t_remesh: mkdtemp");
    return 1;
  }
  testGaussField(&tc);
  testGaussFile(&tc);
  testSubdivRules(&tc);
  const char *names[2] = {"two-blobs", "five-blobs"};
  const lift_Topology topos[3] = {LIFT_TOPO_QUAD, LIFT_TOPO_TRI, LIFT_TOPO_DUAL};
  for (int i = 0; i < 2; i++)
    for (int t = 0; t < 3; t++) testPreset(&tc, names[i], topos[t], 5);
  /* the paper's count */
  mesh_Mesh m;
  mesh_Err err;
  CHECK(&tc, rm_presetMesh("two-blobs", LIFT_TOPO_QUAD, 5, &m, NULL, &err) == 0 && m.nv == 14338);
  mesh_free(&m);
  CHECK(&tc, rm_presetMesh("five-blobs", LIFT_TOPO_QUAD, 5, &m, NULL, &err) == 0 && m.nv == 14338);
  mesh_free(&m);
  for (int i = 0; i < 2; i++)
    for (int t = 0; t < 3; t++) testFoldRepair(&tc, names[i], topos[t]);
  testPipelineErrors(&tc);
  rmdir(g_dir);
  return t_report("t_remesh", &tc);
}
