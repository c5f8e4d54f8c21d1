/* rm_normal.c -- normal remeshing (rm_Options.normal): new vertices placed where the codec's interpolating
 * schemes code them in one number.
 *
 * Each level keeps the coarser level's vertices (interpolating refinement). A new vertex starts at the integer
 * prediction p of interp-quad / interp-tri, computed from the final integer values of its sources exactly as the
 * decoder computes it (lift_predictRange), and moves along the normal shear frame of its slot
 * (lift_shearFrames): the lattice line p + t e_lead + sum_c lift_shearTerm(r_c, t) e_c. Its detail is then
 * (t, shear(t), shear(t)), so a level coded in shear frames (docs/FORMAT.md#normal-shear) has a zero residual on
 * both tangential axes, and t is the signed distance to the surface along the normal (Guskov et al.'s normal
 * meshes, on the integer lattice). The t chosen is the lattice point nearest to where the line crosses F = iso,
 * the crossing nearest to p; a vertex whose line finds no crossing within the local edge length falls back to
 * the gradient projection of p, rounded (a full 3-axis detail). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "remesh.h"

/* |F - iso| / |grad F| at lattice point x (world = origin + step x); HUGE_VAL outside the field. */
static double latticeResidual(const rm_Field *f, double iso, const double origin[3], double step, const int64_t x[3]) {
  double q[3], v, g[3];
  for (int c = 0; c < 3; c++) q[c] = origin[c] + step * (double)x[c];
  if (f->eval(f, q, &v, g) || !isfinite(v)) return HUGE_VAL;
  double gn = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  return gn > 0 ? fabs(v - iso) / gn : HUGE_VAL;
}

/* Lattice point of parameter t on the line of slot frame (lead, r) through p. */
static void linePoint(const int64_t p[3], int lead, const int16_t r[2], int64_t t, int64_t x[3]) {
  for (int c = 0, i = 0; c < 3; c++) x[c] = p[c] + (c == lead ? t : lift_shearTerm(r[i++], t));
}

/* Places detail slot s (prediction p, frame lead/r, reach R lattice units) into xyz. Returns 1 if it lies on its
 * normal line, 0 if it fell back, -1 if no position was found at all (still written: the rounded prediction). */
static int placeSlot(const rm_Field *f, double iso, const rm_ProjectOpts *po, const double origin[3], double step,
                     const int64_t p[3], int lead, const int16_t r[2], double R, int64_t x[3]) {
  double p0[3], dir[3], t, res;
  for (int c = 0, i = 0; c < 3; c++) {
    p0[c] = origin[c] + step * (double)p[c];
    dir[c] = step * (c == lead ? 1.0 : r[i++] / 256.0);
  }
  if (rm_projectLine(f, iso, po, p0, dir, R, &t, &res)) {
    double best = HUGE_VAL;
    const int64_t t0 = (int64_t)floor(t);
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
  for (int c = 0; c < 3; c++) x[c] = ok ? (int64_t)floor((q[c] - origin[c]) / step + 0.5) : p[c];
  return ok ? 0 : -1;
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
                    const double origin[3], double step, int32_t *xyz, uint32_t *offLine, uint32_t *failed,
                    mesh_Err *err) {
  const int L = h->levels;
  const lift_Scheme s = h->topo == LIFT_TOPO_QUAD ? LIFT_INTERP_QUAD : LIFT_INTERP_TRI;
  *offLine = *failed = 0;
  if (h->topo != LIFT_TOPO_QUAD && h->topo != LIFT_TOPO_TRI)
    return mesh_fail(err, MESH_ERR_PARAM, "normal remeshing needs quad or tri topology");
  if (L == 0) return 0;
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
  int rc = 0;
  if (!pos || !pred || !frac || !lead || !ratio) {
    rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory (%u vertices)", nFine);
    goto done;
  }
  for (int k = first; k < L && !rc; k++) {
    const lift_Level *lv = &h->lev[k];
    for (size_t i = 0; i < 3 * (size_t)lv->nv; i++) pos[i] = xyz[i]; /* interpolating levels: scale 1 */
    if (lift_shearFrames(lv, mesh_hierFaces(h, k), pos, lead, ratio) != LIFT_OK) {
      rc = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
      break;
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
        *failed += on < 0;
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
  free(pos), free(pred), free(frac), free(lead), free(ratio);
  return rc;
}
