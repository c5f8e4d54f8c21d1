/* rm_remesh.c -- the remeshing pipeline (subdivide + project per level, quantize), its quality report and the
 * atomic PLY writer. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "remesh.h"


static double nowSeconds(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void rm_defaultOptions(rm_Options *o) {
  memset(o, 0, sizeof *o);
  o->topo = LIFT_TOPO_QUAD;
  o->levels = 5;
  o->iso = 0.5;
}

int rm_defaultNormal(lift_Topology topo, int levels) {
  const int n = topo == LIFT_TOPO_DUAL ? 1 : 2;
  return levels < n ? levels : n;
}

/* Per-vertex hints for the projection: area-weighted normal (sum of Newell normals) and reach = twice the
 * longest incident edge (subdivision moves a vertex by a fraction of its edges). */
static void projectHints(const lift_Csr *F, const double *pos, uint32_t nv, float *nrm, float *reach) {
  memset(nrm, 0, sizeof(float) * 3 * (size_t)nv);
  memset(reach, 0, sizeof(float) * (size_t)nv);
  for (uint32_t q = 0; q < F->rows; q++) {
    uint32_t a = F->start[q], d = F->start[q + 1] - a;
    double n[3] = {0, 0, 0};
    for (uint32_t j = 0; j < d; j++) {
      uint32_t iv = F->idx[a + j], in = F->idx[a + (j + 1) % d];
      const double *p = pos + 3 * (size_t)iv, *pn = pos + 3 * (size_t)in;
      n[0] += (p[1] - pn[1]) * (p[2] + pn[2]);
      n[1] += (p[2] - pn[2]) * (p[0] + pn[0]);
      n[2] += (p[0] - pn[0]) * (p[1] + pn[1]);
      double dx = pn[0] - p[0], dy = pn[1] - p[1], dz = pn[2] - p[2];
      float l = (float)(2.0 * sqrt(dx * dx + dy * dy + dz * dz));
      if (l > reach[iv]) reach[iv] = l;
      if (l > reach[in]) reach[in] = l;
    }
    for (uint32_t j = 0; j < d; j++)
      for (int k = 0; k < 3; k++) nrm[3 * (size_t)F->idx[a + j] + k] += (float)n[k];
  }
}

/* Projection along the mesh normal d (normal offsets leave the parametrization alone): Newton on
 * t -> F(p + t d) within |t| <= reach; 0 if it does not converge there (p unchanged). */
static int projectAlong(const rm_Field *f, double iso, double tolAbs, double p[3], const double dir[3], double reach,
                        double *res) {
  double dn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]), t = 0;
  if (!(dn > 0) || !isfinite(dn)) return 0;
  const double d[3] = {dir[0] / dn, dir[1] / dn, dir[2] / dn};
  for (int it = 0; it < 30; it++) {
    double q[3] = {p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]}, v, g[3];
    if (f->eval(f, q, &v, g) || !isfinite(v)) return 0;
    double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]), gd = g[0] * d[0] + g[1] * d[1] + g[2] * d[2];
    if (gn > 0 && fabs(v - iso) / gn <= tolAbs) {
      for (int k = 0; k < 3; k++) p[k] = q[k];
      *res = fabs(v - iso) / gn;
      return 1;
    }
    if (!(fabs(gd) > 0.3 * gn)) return 0; /* the normal runs nearly along the surface */
    t -= (v - iso) / gd;
    if (!(fabs(t) <= reach)) return 0;
  }
  return 0;
}

/* Project n vertices; res[i] gets the residual (world units), returns the non-converged count. alongNormal:
 * first try the mesh normal within half the reach, then the gradient-based projection. */
static uint32_t projectAll(const rm_Field *f, double iso, const rm_ProjectOpts *po, double *pos, size_t n,
                           const float *nrm, const float *reach, double *res, int alongNormal) {
  const double tolAbs = po->tol * (f->unit > 0 ? f->unit : 1.0);
  uint32_t bad = 0;
  for (size_t i = 0; i < n; i++) {
    double r, d[3] = {nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]};
    if (alongNormal && projectAlong(f, iso, tolAbs, pos + 3 * i, d, 0.5 * reach[i], &r)) {
      res[i] = r;
      continue;
    }
    if (!rm_projectNear(f, iso, po, pos + 3 * i, d, reach[i], &r)) bad++;
    res[i] = r;
  }
  return bad;
}

/* One Jacobi step of tangential smoothing on one level (faces F): every vertex with only[i] != 0 moves to the
 * mean of its edge neighbours within its tangent plane (mesh normal), then is projected along the normal
 * (gradient fallback); one whose projection fails keeps its previous position. tmp: 3n doubles, rch: n doubles
 * (scratch). Returns the non-converged count of the level. */
static uint32_t smoothMarked(const rm_Field *f, double iso, const rm_ProjectOpts *po, const lift_Csr *F, double *pos,
                             double *tmp, double *rch, size_t n, float *nrm, float *reach, double *res,
                             const uint8_t *only) {
  const double tolAbs = po->tol * (f->unit > 0 ? f->unit : 1.0);
  uint32_t bad = 0;
  projectHints(F, pos, (uint32_t)n, nrm, reach);
  memset(tmp, 0, sizeof(double) * 3 * n);
  /* neighbour sums: every directed face edge a->b adds b to a (closed manifold: each neighbour once) */
  float *cnt = reach; /* reach is kept in rch: reuse it as the neighbour count */
  for (size_t i = 0; i < n; i++) {
    rch[i] = reach[i];
    cnt[i] = 0;
  }
  for (uint32_t q = 0; q < F->rows; q++) {
    uint32_t a = F->start[q], d = F->start[q + 1] - a;
    for (uint32_t j = 0; j < d; j++) {
      uint32_t u = F->idx[a + j], v = F->idx[a + (j + 1) % d];
      for (int k = 0; k < 3; k++) tmp[3 * (size_t)u + k] += pos[3 * (size_t)v + k];
      cnt[u] += 1;
    }
  }
  for (size_t i = 0; i < n; i++) {
    double *t = tmp + 3 * i, *p = pos + 3 * i, nv[3] = {nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]};
    double nn = nv[0] * nv[0] + nv[1] * nv[1] + nv[2] * nv[2], dn = 0, dlt[3];
    for (int k = 0; k < 3; k++) dlt[k] = cnt[i] > 0 ? t[k] / cnt[i] - p[k] : 0;
    if (nn > 0) {
      for (int k = 0; k < 3; k++) dn += dlt[k] * nv[k];
      for (int k = 0; k < 3; k++) dlt[k] -= dn / nn * nv[k];
    }
    for (int k = 0; k < 3; k++) t[k] = p[k] + dlt[k];
  }
  for (size_t i = 0; i < n; i++) {
    if (!only[i]) { /* not moved: keeps its residual */
      bad += !(res[i] <= tolAbs);
      continue;
    }
    double q[3] = {tmp[3 * i], tmp[3 * i + 1], tmp[3 * i + 2]}, d[3] = {nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]}, rr;
    if (projectAlong(f, iso, tolAbs, q, d, 0.25 * rch[i], &rr) || rm_projectNear(f, iso, po, q, d, rch[i], &rr)) {
      for (int k = 0; k < 3; k++) pos[3 * i + k] = q[k];
      res[i] = rr;
    } else {
      double rp; /* keep the previous (projected) position; recompute its residual */
      double v[3] = {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]};
      if (!rm_projectNear(f, iso, po, v, d, rch[i], &rp)) bad++;
      for (int k = 0; k < 3; k++) pos[3 * i + k] = v[k];
      res[i] = rp;
    }
  }
  return bad;
}

/* Faces flipped against the gradient (Newell normal . grad F at the centroid > 0): their corners (mark 2) and
 * the corners' neighbours (mark 1) are marked. Returns the flipped count. */
static uint32_t markFolds(const rm_Field *f, const lift_Csr *F, const double *pos, size_t n, uint8_t *mark) {
  uint32_t nf = 0;
  memset(mark, 0, n);
  for (int pass = 0; pass < 2; pass++)
    for (uint32_t q = 0; q < F->rows; q++) {
      uint32_t a = F->start[q], d = F->start[q + 1] - a;
      int hit = 0;
      if (pass == 0) {
        double nr[3] = {0, 0, 0}, c[3] = {0, 0, 0}, v, g[3];
        for (uint32_t j = 0; j < d; j++) {
          const double *p = pos + 3 * (size_t)F->idx[a + j], *pn = pos + 3 * (size_t)F->idx[a + (j + 1) % d];
          nr[0] += (p[1] - pn[1]) * (p[2] + pn[2]);
          nr[1] += (p[2] - pn[2]) * (p[0] + pn[0]);
          nr[2] += (p[0] - pn[0]) * (p[1] + pn[1]);
          for (int k = 0; k < 3; k++) c[k] += p[k] / d;
        }
        hit = f->eval(f, c, &v, g) == 0 && nr[0] * g[0] + nr[1] * g[1] + nr[2] * g[2] > 0;
        nf += (uint32_t)hit;
        if (hit) for (uint32_t j = 0; j < d; j++) mark[F->idx[a + j]] = 2;
      } else { /* grow: faces touching a corner of a flipped face */
        for (uint32_t j = 0; j < d; j++) hit |= mark[F->idx[a + j]] == 2;
        if (hit) for (uint32_t j = 0; j < d; j++) if (!mark[F->idx[a + j]]) mark[F->idx[a + j]] = 1;
      }
    }
  return nf;
}

/* Fold repair of one level: up to `rounds` full tangential Laplacian steps of the vertices around faces flipped
 * against the gradient (and their neighbours), until none is left. Smoothing every vertex instead was measured
 * to cost bytes (tangential details) except on unsmoothed label fields. Returns the non-converged count. */
static uint32_t repairFolds(const rm_Field *f, double iso, const rm_ProjectOpts *po, const lift_Csr *F, double *pos,
                            double *tmp, size_t n, float *nrm, float *reach, double *res, int rounds, uint32_t bad) {
  double *rch = malloc(sizeof(double) * (n + 1));
  uint8_t *mark = malloc(n + 1);
  if (!rch || !mark) { /* the repair is optional: the projected level is valid without it */
    free(rch);
    free(mark);
    return bad;
  }
  for (int r = 0; r < rounds; r++) {
    if (!markFolds(f, F, pos, n, mark)) break;
    bad = smoothMarked(f, iso, po, F, pos, tmp, rch, n, nrm, reach, res, mark);
  }
  free(rch);
  free(mark);
  return bad;
}

static uint32_t ufFind(uint32_t *par, uint32_t x) {
  while (par[x] != x) {
    par[x] = par[par[x]];
    x = par[x];
  }
  return x;
}

static int cmpU64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

/* Distinct undirected edges of a small mesh (used only for level-0 outputs). */
static int64_t countEdges(const lift_Csr *faces) {
  uint32_t nh = faces->start[faces->rows];
  uint64_t *k = malloc(sizeof *k * ((size_t)nh + 1));
  if (!k) return -1;
  for (uint32_t f = 0; f < faces->rows; f++) {
    uint32_t a = faces->start[f], d = faces->start[f + 1] - a;
    for (uint32_t j = 0; j < d; j++) {
      uint64_t u = faces->idx[a + j], v = faces->idx[a + (j + 1) % d];
      k[a + j] = u < v ? (u << 32 | v) : (v << 32 | u);
    }
  }
  qsort(k, nh, sizeof *k, cmpU64);
  int64_t e = 0;
  for (uint32_t i = 0; i < nh; i++) e += i == 0 || k[i] != k[i - 1];
  free(k);
  return e;
}

/* Topology, angles and orientation of the final mesh (float positions). */
static int quality(const rm_Field *f, const mesh_Hier *h, const double *pos, rm_Report *rep) {
  const int L = h->levels;
  const lift_Csr *F = mesh_hierFaces(h, L);
  const uint32_t nv = h->nVerts[L], nf = F->rows, nh = F->start[nf];
  int64_t ne;
  if (L == 0) ne = countEdges(F);
  else {
    const lift_Level *lv = &h->lev[L - 1];
    uint64_t H = lv->faceVerts.start[lv->nf];
    ne = h->topo == LIFT_TOPO_QUAD ? 2 * (int64_t)lv->ne + (int64_t)H
       : h->topo == LIFT_TOPO_TRI  ? 2 * (int64_t)lv->ne + 3 * (int64_t)lv->nf
                                   : 2 * (int64_t)H;
  }
  if (ne < 0) return MESH_ERR_MEMORY;
  uint32_t *par = malloc(sizeof *par * ((size_t)nv + 1));
  if (!par) return MESH_ERR_MEMORY;
  for (uint32_t v = 0; v < nv; v++) par[v] = v;
  double minAng = 180.0;
  uint32_t flipped = 0;
  for (uint32_t q = 0; q < nf; q++) {
    uint32_t a = F->start[q], d = F->start[q + 1] - a;
    double nrm[3] = {0, 0, 0}, cen[3] = {0, 0, 0};
    for (uint32_t j = 0; j < d; j++) {
      uint32_t iv = F->idx[a + j], ip = F->idx[a + (j + d - 1) % d], in = F->idx[a + (j + 1) % d];
      uint32_t ra = ufFind(par, iv), rb = ufFind(par, in);
      if (ra != rb) par[ra < rb ? rb : ra] = ra < rb ? ra : rb;
      const double *p = pos + 3 * (size_t)iv, *pp = pos + 3 * (size_t)ip, *pn = pos + 3 * (size_t)in;
      double u[3] = {pn[0] - p[0], pn[1] - p[1], pn[2] - p[2]}, w[3] = {pp[0] - p[0], pp[1] - p[1], pp[2] - p[2]};
      double lu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]), lw = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
      double cs = lu > 0 && lw > 0 ? (u[0] * w[0] + u[1] * w[1] + u[2] * w[2]) / (lu * lw) : 1.0;
      double ang = acos(fmax(-1.0, fmin(1.0, cs))) * (180.0 / 3.14159265358979323846);
      if (ang < minAng) minAng = ang;
      /* Newell normal */
      nrm[0] += (p[1] - pn[1]) * (p[2] + pn[2]);
      nrm[1] += (p[2] - pn[2]) * (p[0] + pn[0]);
      nrm[2] += (p[0] - pn[0]) * (p[1] + pn[1]);
      for (int k = 0; k < 3; k++) cen[k] += p[k] / d;
    }
    double v, g[3];
    if (f->eval(f, cen, &v, g) == 0 && nrm[0] * g[0] + nrm[1] * g[1] + nrm[2] * g[2] > 0) flipped++;
  }
  uint32_t comps = 0;
  for (uint32_t v = 0; v < nv; v++) comps += ufFind(par, v) == v;
  free(par);
  int64_t chi = (int64_t)nv - ne + (int64_t)nf, boundaryEdges = 2 * ne - (int64_t)nh;
  rep->nv = nv;
  rep->nf = nf;
  rep->ne = (uint32_t)ne;
  rep->components = (int)comps;
  rep->genus = boundaryEdges == 0 ? (long)((2 * (int64_t)comps - chi) / 2) : -1;
  rep->minAngle = minAng;
  rep->flipped = flipped;
  return 0;
}

int rm_remesh(const rm_Field *f, const mesh_Mesh *base, const rm_Options *o, mesh_Mesh *out, rm_Report *repOut,
              mesh_Err *err) {
  const double t0 = nowSeconds();
  memset(out, 0, sizeof *out);
  rm_Report rep;
  memset(&rep, 0, sizeof rep);
  if (!f || !f->eval || !base || !o) return mesh_fail(err, MESH_ERR_PARAM, "missing field, base mesh or options");
  if (o->topo != LIFT_TOPO_QUAD && o->topo != LIFT_TOPO_TRI && o->topo != LIFT_TOPO_DUAL)
    return mesh_fail(err, MESH_ERR_PARAM, "unknown topology %d", (int)o->topo);
  if (o->normal && !(o->bits > 0 || o->step > 0))
    return mesh_fail(err, MESH_ERR_PARAM, "normal remeshing places vertices on the integer lattice: give bits or a step");
  if (o->levels < 0 || o->levels > MESH_MAX_LEVELS)
    return mesh_fail(err, MESH_ERR_PARAM, "levels must be 0..%d", MESH_MAX_LEVELS);
  if (o->bits < 0 || o->bits > 24) return mesh_fail(err, MESH_ERR_PARAM, "bits must be 1..24");
  if (!(o->step >= 0) || !isfinite(o->step)) return mesh_fail(err, MESH_ERR_PARAM, "step must be positive");
  if (!isfinite(o->iso)) return mesh_fail(err, MESH_ERR_PARAM, "iso value must be finite");
  if (!base->nv || !base->nf || (!base->fpos && !base->ipos))
    return mesh_fail(err, MESH_ERR_PARAM, "empty base mesh");

  mesh_Mesh tri;
  memset(&tri, 0, sizeof tri);
  const mesh_Mesh *b = base;
  int rc = 0;
  if (o->topo == LIFT_TOPO_TRI && base->faceStart[base->nf] != 3 * base->nf) {
    if ((rc = rm_triangulate(base, &tri, err))) return rc;
    b = &tri;
  }
  mesh_Hier h;
  rc = mesh_buildHier(&h, o->topo, o->levels, b->nv, b->nf, b->faceStart, b->faceIdx,
                      o->maxVertices ? o->maxVertices : MESH_MAX_VERTICES, err);
  if (rc) {
    mesh_free(&tri);
    return rc;
  }
  const int L = o->levels;
  const uint32_t nFine = h.nVerts[L];
  double *base0 = NULL, *cur = malloc(sizeof(double) * 3 * ((size_t)nFine + 1));
  double *nxt = malloc(sizeof(double) * 3 * ((size_t)nFine + 1));
  double *res = malloc(sizeof(double) * ((size_t)nFine + 1));
  float *nrm = malloc(sizeof(float) * 3 * ((size_t)nFine + 1)), *reach = malloc(sizeof(float) * ((size_t)nFine + 1));
  if (!cur || !nxt || !res || !nrm || !reach) {
    rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory (%u vertices)", nFine);
    goto done;
  }
  for (uint32_t i = 0; i < b->nv; i++)
    for (int k = 0; k < 3; k++)
      cur[3 * i + k] = b->fpos ? b->fpos[3 * i + k]
                               : (b->hasQuant ? b->origin[k] + b->step * b->ipos[3 * i + k] : b->ipos[3 * i + k]);
  rm_ProjectOpts po;
  rm_defaultProjectOpts(&po, f);
  if (o->proj.maxIter > 0) po.maxIter = o->proj.maxIter;
  if (o->proj.tol > 0) po.tol = o->proj.tol;
  if (o->proj.maxStep > 0) po.maxStep = o->proj.maxStep;

  projectHints(mesh_hierFaces(&h, 0), cur, b->nv, nrm, reach);
  uint32_t bad = projectAll(f, o->iso, &po, cur, b->nv, nrm, reach, res, 0);
  if (bad == b->nv) {
    rc = mesh_fail(err, MESH_ERR_INVALID, "no isosurface F = %g reachable from the base mesh (no vertex converged)", o->iso);
    goto done;
  }
  /* normal remeshing places the finest `normal` levels; it starts from the smooth remesh of the levels below */
  const int K = o->normal <= 0 ? L : o->normal >= L ? 0 : L - o->normal;
  const int K0 = K < L && o->topo == LIFT_TOPO_DUAL ? K + 1 : K; /* dual starts from level K+1's corners */
  if (K < L && !(base0 = malloc(sizeof(double) * 3 * (size_t)h.nVerts[K0]))) {
    rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    goto done;
  }
  if (K0 == 0 && base0) memcpy(base0, cur, sizeof(double) * 3 * b->nv);
  rep.levels = L;
  for (int k = 0; k <= L; k++) {
    rep.nVerts[k] = h.nVerts[k];
    rep.nFaces[k] = h.nFaces[k];
  }
  if (o->progress) o->progress(o->progressUd, 0, L, b->nv);
  for (int k = 0; k < L; k++) {
    rm_subdivide(&h.lev[k], cur, nxt);
    projectHints(&h.lev[k].fineFaces, nxt, h.nVerts[k + 1], nrm, reach);
    bad = projectAll(f, o->iso, &po, nxt, h.nVerts[k + 1], nrm, reach, res, o->foldRepair > 0);
    if (o->foldRepair > 0)
      bad = repairFolds(f, o->iso, &po, &h.lev[k].fineFaces, nxt, cur, h.nVerts[k + 1], nrm, reach, res,
                        o->foldRepair, bad);
    double *t = cur;
    cur = nxt;
    nxt = t;
    if (k + 1 == K0 && base0) memcpy(base0, cur, sizeof(double) * 3 * (size_t)h.nVerts[K0]);
    if (o->progress) o->progress(o->progressUd, k + 1, L, h.nVerts[k + 1]);
  }
  rep.nonConverged = bad;
  const double unit = f->unit > 0 ? f->unit : 1.0;
  double origin[3] = {0, 0, 0}, step = o->step, maxResNormal = 0;
  if (o->bits > 0) { /* the quantum: bits over the largest extent of the smooth remesh */
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, ext = 0;
    for (uint32_t i = 0; i < nFine; i++)
      for (int k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], cur[3 * i + k]);
        hi[k] = fmax(hi[k], cur[3 * i + k]);
      }
    for (int k = 0; k < 3; k++) {
      origin[k] = lo[k];
      ext = fmax(ext, hi[k] - lo[k]);
    }
    step = ext > 0 ? ext / (double)((1u << o->bits) - 1) : 1.0;
    if (K < L) /* a centred lattice: normal vertices may stray a little outside the smooth remesh's box */
      for (int k = 0; k < 3; k++) origin[k] += step * (double)(1u << (o->bits - 1));
  }
  if (K < L) {
    rep.normalLevels = L - K;
    if (!(out->ipos = malloc(sizeof(int32_t) * 3 * ((size_t)nFine + 1)))) {
      rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
      goto done;
    }
    for (uint32_t i = 0; i < 3 * h.nVerts[K0]; i++) {
      const double t = floor((base0[i] - origin[i % 3]) / step + 0.5);
      if (!(fabs(t) <= (double)LIFT_MAX_COORD)) {
        rc = mesh_fail(err, MESH_ERR_LIMIT, "quantized coordinate %.0f exceeds +-%d: use a larger step", t, LIFT_MAX_COORD);
        goto done;
      }
      out->ipos[i] = (int32_t)t;
    }
    if ((rc = rm_normalLevels(f, o->iso, &po, &h, K, origin, step, out->ipos, &rep.offLine, err))) goto done;
    for (size_t i = 0; i < 3 * (size_t)nFine; i++) cur[i] = origin[i % 3] + step * out->ipos[i];
    rep.nonConverged = 0;
    for (uint32_t i = 0; i < nFine; i++) { /* residuals of the lattice positions (maxResQ below: the same ones) */
      double v, g[3];
      const int outside = f->eval(f, cur + 3 * (size_t)i, &v, g) != 0;
      const double gn = outside ? 0 : sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
      res[i] = gn > 0 ? fabs(v - o->iso) / gn : HUGE_VAL;
      rep.nonConverged += !(res[i] <= 2 * step);
      if (!outside && !(res[i] / unit <= maxResNormal)) maxResNormal = res[i] / unit;
    }
  }
  double sum2 = 0, mx = 0;
  for (uint32_t i = 0; i < nFine; i++) {
    double r = res[i] / unit;
    if (!(r <= mx)) mx = r; /* also propagates HUGE_VAL */
    sum2 += isfinite(r) ? r * r : 0;
  }
  rep.maxRes = mx;
  rep.rmsRes = sqrt(sum2 / nFine);
  if ((rc = quality(f, &h, cur, &rep))) {
    rc = mesh_fail(err, rc, "out of memory");
    goto done;
  }

  /* output mesh */
  const lift_Csr *F = mesh_hierFaces(&h, L);
  out->nv = nFine;
  out->nf = F->rows;
  out->faceStart = malloc(sizeof(uint32_t) * ((size_t)F->rows + 1));
  out->faceIdx = malloc(sizeof(uint32_t) * ((size_t)F->start[F->rows] + 1));
  if (!out->faceStart || !out->faceIdx) {
    rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    goto done;
  }
  memcpy(out->faceStart, F->start, sizeof(uint32_t) * ((size_t)F->rows + 1));
  memcpy(out->faceIdx, F->idx, sizeof(uint32_t) * F->start[F->rows]);
  if (o->bits > 0 || o->step > 0) {
    if (!out->ipos && !(out->ipos = malloc(sizeof(int32_t) * 3 * ((size_t)nFine + 1)))) {
      rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
      goto done;
    }
    double mq = maxResNormal; /* normal remeshing set ipos and its residuals already */
    for (uint32_t i = 0; K == L && i < nFine; i++) {
      double q[3];
      for (int k = 0; k < 3; k++) {
        double t = floor((cur[3 * i + k] - origin[k]) / step + 0.5);
        if (!(fabs(t) <= (double)LIFT_MAX_COORD)) {
          rc = mesh_fail(err, MESH_ERR_LIMIT, "quantized coordinate %.0f exceeds +-%d: use a larger step", t,
                    LIFT_MAX_COORD);
          goto done;
        }
        out->ipos[3 * i + k] = (int32_t)t;
        q[k] = origin[k] + step * t;
      }
      double v, g[3];
      if (f->eval(f, q, &v, g) == 0) {
        double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        double r = gn > 0 ? fabs(v - o->iso) / gn / unit : HUGE_VAL;
        if (!(r <= mq)) mq = r;
      }
    }
    rep.maxResQ = mq;
    out->hasQuant = 1;
    memcpy(out->origin, origin, sizeof origin);
    out->step = step;
  } else {
    out->fpos = cur;
    cur = NULL;
  }
  rep.seconds = nowSeconds() - t0;
  if (repOut) *repOut = rep;
done:
  if (rc) mesh_free(out);
  free(base0);
  free(cur);
  free(nxt);
  free(res);
  free(nrm);
  free(reach);
  mesh_freeHier(&h);
  mesh_free(&tri);
  return rc;
}

int rm_presetMesh(const char *name, lift_Topology topo, int levels, mesh_Mesh *out, rm_Report *rep, mesh_Err *err) {
  return rm_presetMeshNormal(name, topo, levels, 0, out, rep, err);
}

int rm_presetMeshNormal(const char *name, lift_Topology topo, int levels, int normal, mesh_Mesh *out, rm_Report *rep,
                        mesh_Err *err) {
  rm_Preset p;
  memset(out, 0, sizeof *out);
  int rc = rm_preset(&p, name, err);
  if (rc) return rc;
  rm_Options o;
  rm_defaultOptions(&o);
  o.topo = topo;
  o.levels = levels;
  o.iso = p.iso;
  o.step = p.step;
  o.normal = normal;
  rc = rm_remesh(&p.field, &p.base, &o, out, rep, err);
  rm_freePreset(&p);
  return rc;
}

void rm_printReport(const rm_Report *r, FILE *fp) {
  fprintf(fp, "levels      %d:", r->levels);
  for (int k = 0; k <= r->levels; k++) fprintf(fp, " %u", r->nVerts[k]);
  fprintf(fp, " vertices\n");
  fprintf(fp, "mesh        %u vertices, %u edges, %u faces, %d component%s, genus %ld%s\n", r->nv, r->ne, r->nf,
          r->components, r->components == 1 ? "" : "s", r->genus, r->genus < 0 ? " (has boundary)" : "");
  fprintf(fp, "projection  %u of %u vertices not converged\n", r->nonConverged, r->nv);
  if (r->normalLevels > 0)
    fprintf(fp, "normal      the finest %d of %d levels; %u of %u new vertices there off their normal line\n",
            r->normalLevels, r->levels, r->offLine, r->nv - r->nVerts[r->levels - r->normalLevels]);
  fprintf(fp, "residual    max %.3g, rms %.3g (|F-iso|/|grad F|, field units)", r->maxRes, r->rmsRes);
  if (r->maxResQ > 0) fprintf(fp, "; max %.3g after quantization", r->maxResQ);
  fprintf(fp, "\nquality     min angle %.2f deg, %u face%s flipped against the gradient\n", r->minAngle, r->flipped,
          r->flipped == 1 ? "" : "s");
}

/* ---- PLY output --------------------------------------------------------------------------------------- */
int rm_writePly(const char *path, const mesh_Mesh *m, mesh_Err *err) {
  mesh_WriteOpts wo = {MESH_FMT_PLY, MESH_PLY_BINARY_LE, 0};
  void *buf = NULL;
  size_t n = 0;
  int rc = mesh_writeMem(m, &wo, &buf, &n, err);
  if (rc) return rc;
  size_t plen = strlen(path);
  char *tmp = malloc(plen + 5);
  if (!tmp) {
    free(buf);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  }
  memcpy(tmp, path, plen);
  memcpy(tmp + plen, ".tmp", 5);
  FILE *fp = fopen(tmp, "wb");
  if (!fp) {
    rc = mesh_fail(err, MESH_ERR_IO, "cannot create '%s': %s", tmp, strerror(errno));
  } else {
    int ok = fwrite(buf, 1, n, fp) == n;
    ok &= fflush(fp) == 0;
    ok &= fclose(fp) == 0;
    if (!ok) rc = mesh_fail(err, MESH_ERR_IO, "error writing '%s'", tmp);
    else if (rename(tmp, path))
      rc = mesh_fail(err, MESH_ERR_IO, "cannot rename '%s' to '%s': %s", tmp, path, strerror(errno));
    if (rc) remove(tmp);
  }
  free(tmp);
  free(buf);
  return rc;
}
