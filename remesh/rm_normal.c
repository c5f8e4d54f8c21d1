/* rm_normal.c -- normal remeshing (rm_Options.normal): new vertices placed where the codec's interpolating
 * schemes code them in one number.
 *
 * Each level keeps the coarser level's vertices (interpolating refinement). A new vertex starts at the integer
 * prediction p of interp-quad / interp-tri, computed from the final integer values of its sources exactly as the
 * decoder computes it (lift_predictRange), and moves along the normal shear frame of its slot
 * (lift_shearFrames): the lattice line p + t e_lead + sum_c lift_shearTerm(r_c, t) e_c. Its detail is then
 * (t, shear(t), shear(t)), so a level coded in shear frames of the details (docs/FORMAT.md#normal-shear) has a
 * zero residual on both other axes whatever the neighbour prediction of the lead axis, and t is the signed
 * distance to the surface along the normal (Guskov et al.'s normal meshes, on the integer lattice). Of the
 * lattice points around the crossing of the line with F = iso (Newton's from p, else the nearest one), the one
 * nearest the surface is taken; a vertex whose line finds no crossing within the local edge length falls back
 * to the gradient projection of p, rounded (a full 3-axis detail).
 *
 * Dual (interp-dual): levels are not nested; a coarse vertex's value is the rounded mean chain of its corners,
 * and synthesis rebuilds corner i (= k-1 .. 1) from the running mean g as D + g - R(D / (i+1)), D = its
 * predicted chain difference plus its detail. Each corner i >= 1 gets the detail (t, shear(t), shear(t)) in
 * the frame of its vertex, t chosen to put it on the surface as above; the designated corner (slot v) is what
 * the mean leaves, so the corners share its distance from the surface (placeDualVertex). The first normal step
 * starts from the codec's own means of the smooth remesh's corners; where a vertex's corners cannot all come
 * within one grid step, the fewest of them take the smooth remesh's chain differences instead of their lines
 * (all: the smooth corners). Later steps have no such fallback: they stay near the surface only where the
 * corners' mean does, i.e. on fine levels of smooth surfaces (callers check: remesh --normal auto). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "remesh.h"

/* floor(x) as a lattice parameter, clamped to +-2^40 (lift_shearTerm's range; anything that far is refused later
 * as out of range): no float-to-integer overflow on degenerate fields. */
static int64_t latticeFloor(double x) {
  const double lim = 1099511627776.0;
  return x >= lim ? (int64_t)lim : x <= -lim ? -(int64_t)lim : x == x ? (int64_t)floor(x) : 0;
}

/* F - iso and grad F at lattice point x (world = origin + step x); nonzero outside the field. */
static int latticeEval(const rm_Field *f, double iso, const double origin[3], double step, const int64_t x[3],
                       double *fv, double g[3]) {
  double q[3];
  for (int c = 0; c < 3; c++) q[c] = origin[c] + step * (double)x[c];
  if (f->eval(f, q, fv, g) || !isfinite(*fv)) return 1;
  *fv -= iso;
  return 0;
}

/* |F - iso| / |grad F| at lattice point x; HUGE_VAL outside the field. */
static double latticeResidual(const rm_Field *f, double iso, const double origin[3], double step, const int64_t x[3]) {
  double v, g[3];
  if (latticeEval(f, iso, origin, step, x, &v, g)) return HUGE_VAL;
  double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  return gn > 0 ? fabs(v) / gn : HUGE_VAL;
}

/* Lattice point of parameter t on the line of slot frame (lead, r) through p. */
static void linePoint(const int64_t p[3], int lead, const int16_t r[2], int64_t t, int64_t x[3]) {
  for (int c = 0, i = 0; c < 3; c++) x[c] = p[c] + (c == lead ? t : lift_shearTerm(r[i++], t));
}

/* Places detail slot s (prediction p, frame lead/r, reach R lattice units) into xyz. Returns 1 if it lies on its
 * normal line, 0 if it fell back (to the rounded prediction if even the projection failed). */
static int placeSlot(const rm_Field *f, double iso, const rm_ProjectOpts *po, const double origin[3], double step,
                     const int64_t p[3], int lead, const int16_t r[2], double R, int64_t x[3]) {
  double p0[3], dir[3], t, res;
  for (int c = 0, i = 0; c < 3; c++) {
    p0[c] = origin[c] + step * (double)p[c];
    dir[c] = step * (c == lead ? 1.0 : r[i++] / 256.0);
  }
  if (rm_projectLine(f, iso, po, p0, dir, R, &t, &res)) {
    double best = HUGE_VAL;
    const int64_t t0 = latticeFloor(t);
    for (int64_t u = t0 - 1; u <= t0 + 2; u++) { /* the shear's rounding moves lattice points off the line */
      int64_t y[3];
      linePoint(p, lead, r, u, y);
      const double e = latticeResidual(f, iso, origin, step, y);
      if (e < best) {
        best = e;
        memcpy(x, y, sizeof y);
      }
    }
    if (best < HUGE_VAL) return 1;
  }
  double q[3] = {p0[0], p0[1], p0[2]};
  const int ok = rm_projectNear(f, iso, po, q, dir, R * step, &res);
  for (int c = 0; c < 3; c++) x[c] = ok ? latticeFloor((q[c] - origin[c]) / step + 0.5) : p[c];
  return 0;
}

/* Corner i of a dual vertex with running mean g: synthesis' position for chain difference D (per axis). */
static int64_t floorDiv(int64_t a, int64_t d) { /* d > 0 */
  return a >= 0 ? a / d : -((-a + d - 1) / d);
}
static void dualCorner(const int64_t g[3], const int64_t D[3], uint32_t i, int64_t x[3]) {
  for (int c = 0; c < 3; c++) x[c] = D[c] + g[c] - floorDiv(2 * D[c] + (int64_t)i + 1, 2 * ((int64_t)i + 1));
}

#define RM_MAX_CORNERS 1024 /* interp-dual's largest valence (docs/SCHEMES.md 9, lift.h: rows over 1024 entries
                               are LIFT_ERR_TOPOLOGY), so lift_planCreate refuses more before any vertex is placed */

/* One dual vertex under construction: its corners' frames and predictions, and per detail corner i the lattice
 * parameter u[i] of its line (or, off the line, its chain difference D). */
typedef struct {
  uint32_t k;
  const uint32_t *cs; /* vertCorners row */
  int64_t m[3];       /* coarse value: the corners' rounded mean chain */
  int64_t u[RM_MAX_CORNERS], uKeep[RM_MAX_CORNERS];
  uint8_t onLine[RM_MAX_CORNERS];
  int64_t Doff[RM_MAX_CORNERS][3];
  int64_t Dsmooth[8][3]; /* valence <= 7: the smooth corners' chain differences */
} DualVertex;

/* Chain difference of detail corner i for line parameter u. */
static void dualD(const lift_Level *lv, const DualVertex *dv, const int64_t *pred, const uint8_t *lead,
                  const int16_t *ratio, uint32_t i, int64_t u, int64_t D[3]) {
  const uint32_t d = dv->cs[i] - lv->nv;
  linePoint(pred + 3 * (size_t)d, lead[d], ratio + 2 * (size_t)d, u, D);
}

/* Synthesis of dv's corners from its parameters, as the decoder computes them: xs[i] for i = k-1 .. 0. */
static void dualCorners(const lift_Level *lv, const DualVertex *dv, const int64_t *pred, const uint8_t *lead,
                        const int16_t *ratio, const int64_t *delta, int64_t (*xs)[3]) {
  int64_t g[3] = {dv->m[0], dv->m[1], dv->m[2]}, D[3];
  for (uint32_t i = dv->k - 1; i >= 1; i--) {
    if (dv->onLine[i]) dualD(lv, dv, pred, lead, ratio, i, dv->u[i] + (delta ? delta[i] : 0), D);
    else memcpy(D, dv->Doff[i], sizeof D);
    dualCorner(g, D, i, xs[i]);
    for (int c = 0; c < 3; c++) g[c] = xs[i][c] - D[c];
  }
  memcpy(xs[0], g, sizeof g);
}

/* s(x) = (F(x) - iso) / (grad F(x) . dhat): the signed distance along the unit direction dhat from the surface to
 * lattice point x; NaN outside the field or where dhat runs along the surface. */
static double lineOffset(const rm_Field *f, double iso, const double origin[3], double step, const int64_t x[3],
                         const double dhat[3]) {
  double v, g[3];
  if (latticeEval(f, iso, origin, step, x, &v, g)) return NAN;
  const double gd = g[0] * dhat[0] + g[1] * dhat[1] + g[2] * dhat[2];
  return fabs(gd) > 0 ? v / gd : NAN;
}

/* Detail corners i = k-1 .. 1 of dv in turn, each at the lattice point of its line whose offset from the surface
 * along the line is nearest to a (world units); off the line (no crossing), the chain difference that inverts
 * the gradient projection. Sets dv->u / onLine / Doff and dhat (the lines' common direction); returns the number
 * of corners off their line. */
static uint32_t dualSequential(const rm_Field *f, double iso, const rm_ProjectOpts *po, const double origin[3],
                               double step, const lift_Level *lv, DualVertex *dv, const int64_t *pred,
                               const uint8_t *lead, const int16_t *ratio, double a, double dhat[3]) {
  int64_t g[3] = {dv->m[0], dv->m[1], dv->m[2]}, D[3], x[3];
  uint32_t off = 0;
  for (uint32_t i = dv->k - 1; i >= 1; i--) {
    const uint32_t d = dv->cs[i] - lv->nv;
    const int64_t *pd = pred + 3 * (size_t)d;
    const int ld = lead[d];
    const int16_t *r = ratio + 2 * (size_t)d;
    const double w = (double)i / (double)(i + 1); /* corner i moves by about w per unit of D */
    double p0[3], dir[3], R = 4, t, res, best = HUGE_VAL;
    for (int c = 0, j = 0; c < 3; c++) {
      p0[c] = origin[c] + step * ((double)g[c] + w * (double)pd[c]);
      dir[c] = step * w * (c == ld ? 1.0 : r[j++] / 256.0);
      R = fmax(R, 4 + 2 * fabs((double)pd[c]));
    }
    const double dn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (int c = 0; c < 3; c++) dhat[c] = dir[c] / dn; /* the same frame for every corner of v */
    dv->onLine[i] = 0;
    if (rm_projectLine(f, iso, po, p0, dir, R, &t, &res)) {
      const int64_t t0 = latticeFloor(t + fmax(-R, fmin(R, a / dn)));
      for (int64_t u = t0 - 1; u <= t0 + 2; u++) {
        dualD(lv, dv, pred, lead, ratio, i, u, D);
        dualCorner(g, D, i, x);
        const double e = fabs(lineOffset(f, iso, origin, step, x, dhat) - a);
        if (e < best) { /* NaN never wins */
          best = e;
          dv->u[i] = u;
          dv->onLine[i] = 1;
        }
      }
    }
    if (dv->onLine[i]) {
      dualD(lv, dv, pred, lead, ratio, i, dv->u[i], D);
    } else {
      double q[3] = {p0[0], p0[1], p0[2]};
      const int ok = rm_projectNear(f, iso, po, q, dir, R * step, &res);
      for (int c = 0; c < 3; c++)
        D[c] = ok ? latticeFloor(((q[c] - origin[c]) / step - (double)g[c]) / w + 0.5) : pd[c];
      memcpy(dv->Doff[i], D, sizeof D);
      off++;
    }
    dualCorner(g, D, i, x);
    for (int c = 0; c < 3; c++) g[c] = x[c] - D[c];
  }
  return off;
}

/* Largest distance to the surface of corners xs[0..k). */
static double worstResidual(const rm_Field *f, double iso, const double origin[3], double step, const int64_t (*xs)[3],
                            uint32_t k, double stopAt) {
  double e = 0;
  for (uint32_t i = 0; i < k && e < stopAt; i++) e = fmax(e, latticeResidual(f, iso, origin, step, xs[i]));
  return e;
}

/* The next offsets of the detail corners on their lines, each in [-reach, reach], in odometer order; 0 after the
 * last. delta starts at -reach for those corners (0 for the others, which it leaves alone). */
static int nextOffsets(int64_t delta[8], const uint8_t *onLine, uint32_t k, int64_t reach) {
  uint32_t i = 1;
  while (i < k && (!onLine[i] || delta[i] == reach)) {
    if (onLine[i]) delta[i] = -reach;
    i++;
  }
  if (i == k) return 0;
  delta[i]++;
  return 1;
}

/* Detail corner i (valence <= 7) takes its smooth chain difference where bit i-1 of mask is set, its line elsewhere. */
static void useSmooth(DualVertex *dv, uint32_t mask) {
  for (uint32_t i = 1; i < dv->k; i++) {
    dv->onLine[i] = !(mask >> (i - 1) & 1);
    if (!dv->onLine[i]) memcpy(dv->Doff[i], dv->Dsmooth[i], sizeof dv->Doff[i]);
  }
}

/* Places the corners of dual vertex v. The corners' mean is fixed, so the designated corner takes what the others
 * leave: with the others on the surface it lies s0 off it (along their lines' direction), and moving the k-1
 * others by a moves it by about -(k-1) a, so a = s0 / k balances them. The chain's rounding makes that rough:
 * where a corner stays farther than half a grid diagonal from the surface, the others' line parameters are
 * searched around the balanced choice (+-3 for up to 3 detail corners, +-1 for up to 6) for the placement whose
 * largest distance to the surface is smallest. If a corner is still farther than one grid step and the smooth
 * remesh's corners are given (the first normal step: the coarse value is their mean), the fewest detail corners
 * take the smooth chain differences instead, the others rebalanced on their lines (up to 6 detail corners: every
 * subset is tried), or all of them.
 * Returns how many detail corners are off their line. xs: scratch for 2k corners. */
static uint32_t placeDualVertex(const rm_Field *f, double iso, const rm_ProjectOpts *po, const double origin[3],
                                double step, const lift_Level *lv, uint32_t v, const int64_t *pred,
                                const uint8_t *lead, const int16_t *ratio, int32_t *xyz, DualVertex *dv,
                                int64_t (*xs)[3], const int32_t *smooth) {
  dv->cs = lv->vertCorners.idx + lv->vertCorners.start[v];
  dv->k = lv->vertCorners.start[v + 1] - lv->vertCorners.start[v];
  const uint32_t k = dv->k;
  for (int c = 0; c < 3; c++) dv->m[c] = xyz[3 * (size_t)v + c];
  double dhat[3] = {0, 0, 0};
  uint32_t off = dualSequential(f, iso, po, origin, step, lv, dv, pred, lead, ratio, 0, dhat);
  dualCorners(lv, dv, pred, lead, ratio, NULL, xs);
  const double enough = 0.5 * sqrt(3.0) * step;
  double worst = worstResidual(f, iso, origin, step, (const int64_t(*)[3])xs, k, HUGE_VAL);
  if (worst > enough && off == 0 && k >= 2) {
    const double s0 = lineOffset(f, iso, origin, step, xs[0], dhat);
    if (isfinite(s0)) { /* the balanced placement, kept if it is better (every corner is on its line here) */
      memcpy(dv->uKeep, dv->u, sizeof *dv->u * k);
      const uint32_t o = dualSequential(f, iso, po, origin, step, lv, dv, pred, lead, ratio, s0 / k, dhat);
      dualCorners(lv, dv, pred, lead, ratio, NULL, xs + k);
      const double e = o ? HUGE_VAL : worstResidual(f, iso, origin, step, (const int64_t(*)[3])(xs + k), k, worst);
      if (e < worst) {
        worst = e;
        memcpy(xs, xs + k, sizeof *xs * k);
      } else {
        memcpy(dv->u, dv->uKeep, sizeof *dv->u * k);
        memset(dv->onLine + 1, 1, k - 1);
      }
    }
  }
  const int span = k <= 4 ? 3 : 1;
  if (worst > enough && off == 0 && k >= 2 && k <= 7) {
    int64_t delta[8] = {0}, bestDelta[8] = {0};
    for (uint32_t i = 1; i < k; i++) delta[i] = -span; /* every detail corner is on its line here */
    do {
      dualCorners(lv, dv, pred, lead, ratio, delta, xs + k);
      const double e = worstResidual(f, iso, origin, step, (const int64_t(*)[3])(xs + k), k, worst);
      if (e < worst) {
        worst = e;
        memcpy(bestDelta, delta, sizeof delta);
      }
    } while (nextOffsets(delta, dv->onLine, k, span));
    for (uint32_t i = 1; i < k; i++) dv->u[i] += bestDelta[i];
    dualCorners(lv, dv, pred, lead, ratio, NULL, xs);
  }
  if (worst > step && smooth) { /* the smooth remesh's corners: their mean is the coarse value */
    /* Fewest smooth corners first: any detail corner may take its smooth chain difference instead of its line
     * (the designated one then takes what the chain leaves), and the corners left on their lines move by up to
     * +-2 lattice steps (one or two of them; +-1 for three or four) to rebalance; the subset with the fewest
     * that brings every corner within one grid step wins, then the smaller worst distance; all of them if none
     * does. */
    uint32_t bestMask = 0, bestCount = k;
    int64_t bestDelta[8] = {0};
    double bestE = HUGE_VAL;
    if (off == 0 && k >= 2 && k <= 7) { /* every detail corner on its line so far */
      int64_t g[3]; /* the mean chain of the analysis (lift_avgdual.c), which dualCorners inverts */
      for (int c = 0; c < 3; c++) g[c] = smooth[3 * (size_t)dv->cs[0] + c];
      for (uint32_t i = 1; i < k; i++)
        for (int c = 0; c < 3; c++) {
          const int64_t d = smooth[3 * (size_t)dv->cs[i] + c] - g[c];
          dv->Dsmooth[i][c] = d;
          g[c] += floorDiv(2 * d + (int64_t)i + 1, 2 * ((int64_t)i + 1));
        }
      const double within = nextafter(step, HUGE_VAL); /* worstResidual may stop at this, not at step itself */
      for (uint32_t mask = 1; mask + 1 < (1u << (k - 1)); mask++) {
        const uint32_t count = (uint32_t)__builtin_popcount(mask), lines = k - 1 - count;
        if (count > bestCount) continue;
        const int64_t reach = lines <= 2 ? 2 : lines <= 4 ? 1 : 0;
        int64_t delta[8] = {0};
        useSmooth(dv, mask);
        for (uint32_t i = 1; i < k; i++) delta[i] = dv->onLine[i] ? -reach : 0;
        do {
          dualCorners(lv, dv, pred, lead, ratio, delta, xs + k);
          const double e = worstResidual(f, iso, origin, step, (const int64_t(*)[3])(xs + k), k, within);
          if (e <= step && (count < bestCount || e < bestE)) {
            bestMask = mask, bestCount = count, bestE = e;
            memcpy(bestDelta, delta, sizeof delta);
          }
        } while (nextOffsets(delta, dv->onLine, k, reach));
      }
    }
    if (bestMask) {
      useSmooth(dv, bestMask);
      dualCorners(lv, dv, pred, lead, ratio, bestDelta, xs);
      off = bestCount;
    } else {
      for (uint32_t i = 0; i < k; i++)
        for (int c = 0; c < 3; c++) xs[i][c] = smooth[3 * (size_t)dv->cs[i] + c];
      off = k - 1;
    }
  }
  for (uint32_t i = 0; i < k; i++)
    for (int c = 0; c < 3; c++) /* clamped so that the caller's range check sees what left it */
      xyz[3 * (size_t)dv->cs[i] + c] = (int32_t)(xs[i][c] > LIFT_MAX_COORD ? LIFT_MAX_COORD + 1
                                               : xs[i][c] < -LIFT_MAX_COORD ? -LIFT_MAX_COORD - 1 : xs[i][c]);
  return off;
}

/* Reach of a detail slot: 1 + the largest per-axis extent of its sources (edge endpoints, face corners). */
static double slotReach(const int32_t *xyz, const uint32_t *src, uint32_t n) {
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, e = 0;
  for (uint32_t i = 0; i < n; i++)
    for (int c = 0; c < 3; c++) {
      lo[c] = fmin(lo[c], xyz[3 * (size_t)src[i] + c]);
      hi[c] = fmax(hi[c], xyz[3 * (size_t)src[i] + c]);
    }
  for (int c = 0; c < 3; c++) e = fmax(e, hi[c] - lo[c]);
  return 1 + e;
}

int rm_normalLevels(const rm_Field *f, double iso, const rm_ProjectOpts *po, const mesh_Hier *h, int first,
                    const double origin[3], double step, int32_t *xyz, uint32_t *offLine, mesh_Err *err) {
  const int L = h->levels;
  const lift_Scheme s = h->topo == LIFT_TOPO_QUAD ? LIFT_INTERP_QUAD
                       : h->topo == LIFT_TOPO_TRI  ? LIFT_INTERP_TRI : LIFT_INTERP_DUAL;
  *offLine = 0;
  if (L == 0 || first >= L) return 0;
  lift_Scheme schemes[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++) schemes[k] = s;
  lift_Plan *plan = NULL;
  if (lift_planCreate(&plan, h->lev, L, schemes) != LIFT_OK)
    return mesh_fail(err, MESH_ERR_INVALID, "no interpolating plan for this hierarchy (valence or face degree too large)");
  const uint32_t nFine = h->nVerts[L];
  double *pos = malloc(sizeof *pos * 3 * ((size_t)nFine + 1));
  int64_t *pred = malloc(sizeof *pred * 3 * ((size_t)nFine + 1));
  int32_t *frac = malloc(sizeof *frac * 3 * ((size_t)nFine + 1));
  uint8_t *lead = malloc((size_t)nFine + 1);
  int16_t *ratio = malloc(sizeof *ratio * 2 * ((size_t)nFine + 1));
  int64_t (*xs)[3] = s == LIFT_INTERP_DUAL ? malloc(sizeof *xs * 2 * RM_MAX_CORNERS) : NULL; /* a vertex's corners */
  DualVertex *dv = s == LIFT_INTERP_DUAL ? malloc(sizeof *dv) : NULL;
  int32_t *smooth = NULL; /* dual: the smooth remesh's corners of level first+1 */
  int rc = 0;
  if (!pos || !pred || !frac || !lead || !ratio || (s == LIFT_INTERP_DUAL && (!xs || !dv))) {
    rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory (%u vertices)", nFine);
    goto done;
  }
  if (s == LIFT_INTERP_DUAL) { /* the corners' means; the smooth corners stay as the first step's fallback */
    if (!(smooth = malloc(sizeof *smooth * 3 * ((size_t)h->lev[first].nFine + 1)))) {
      rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
      goto done;
    }
    memcpy(smooth, xyz, sizeof *smooth * 3 * (size_t)h->lev[first].nFine);
    if (lift_analyzeStep(plan, first, xyz) != LIFT_OK) {
      rc = mesh_fail(err, MESH_ERR_LIMIT, "coordinates out of range at level %d", first + 1);
      goto done;
    }
  }
  for (int k = first; k < L && !rc; k++) {
    const lift_Level *lv = &h->lev[k];
    for (size_t i = 0; i < 3 * (size_t)lv->nv; i++) pos[i] = xyz[i]; /* interpolating levels: scale 1 */
    if (lift_shearFrames(lv, mesh_hierFaces(h, k), pos, lead, ratio) != LIFT_OK) {
      rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
      break;
    }
    if (s == LIFT_INTERP_DUAL) {
      if (lift_predictRange(plan, k, xyz, lv->nv, lv->nFine, pred, frac) != LIFT_OK) {
        rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
        break;
      }
      for (uint32_t v = 0; v < lv->nv; v++)
        *offLine += placeDualVertex(f, iso, po, origin, step, lv, v, pred, lead, ratio, xyz, dv, xs,
                                    k == first ? smooth : NULL);
      if (lift_checkRange(xyz, lv->nFine) != LIFT_OK)
        rc = mesh_fail(err, MESH_ERR_LIMIT, "a quantized coordinate exceeds +-%d: use a larger step", LIFT_MAX_COORD);
      continue;
    }
    /* edge points from the coarse values, then (quad) face points from the final edge points */
    const uint32_t groups[3] = {lv->nv, lv->nv + lv->ne, lv->nFine};
    for (int g = 0; g < (s == LIFT_INTERP_QUAD ? 2 : 1) && !rc; g++) {
      const uint32_t from = groups[g], to = groups[g + 1];
      if (from == to) continue;
      if (lift_predictRange(plan, k, xyz, from, to, pred, frac) != LIFT_OK) {
        rc = mesh_fail(err, MESH_ERR_INVALID, "prediction failed at level %d", k + 1);
        break;
      }
      for (uint32_t slot = from; slot < to; slot++) {
        const uint32_t i = slot - lv->nv;
        const uint32_t *src;
        uint32_t nsrc;
        if (slot < lv->nv + lv->ne) {
          src = &lv->edgeVerts[2 * (size_t)i];
          nsrc = 2;
        } else {
          const uint32_t face = slot - lv->nv - lv->ne;
          src = lv->faceVerts.idx + lv->faceVerts.start[face];
          nsrc = lv->faceVerts.start[face + 1] - lv->faceVerts.start[face];
        }
        int64_t x[3];
        const int on = placeSlot(f, iso, po, origin, step, pred + 3 * (size_t)(slot - from), lead[i],
                                 ratio + 2 * (size_t)i, slotReach(xyz, src, nsrc), x);
        *offLine += on < 1;
        for (int c = 0; c < 3; c++) {
          if (x[c] < -LIFT_MAX_COORD || x[c] > LIFT_MAX_COORD) {
            rc = mesh_fail(err, MESH_ERR_LIMIT, "quantized coordinate %lld exceeds +-%d: use a larger step",
                           (long long)x[c], LIFT_MAX_COORD);
            break;
          }
          xyz[3 * (size_t)slot + c] = (int32_t)x[c];
        }
        if (rc) break;
      }
    }
  }
done:
  lift_planFree(plan);
  free(pos), free(pred), free(frac), free(lead), free(ratio), free(xs), free(dv), free(smooth);
  return rc;
}
