/* lift_shear.c -- normal shear frames of a step's detail slots (docs/FORMAT.md#normal-shear): the geometry the
 * codec codes noisy levels in, and that the remesher's normal mode places vertices on. One implementation, so
 * both compute the same bits. */
#include <math.h>
#include <stdlib.h>
#include "lift_impl.h"

/* Every step below is a binary64 operation in the order written (no fused multiply-add, lift_impl.h), so every
 * caller gets the same bits, whichever thread and however many ranges compute them. */
int lift_shearBegin(lift_ShearState *st, const lift_Level *lv, const lift_Csr *faces, const double *pos) {
  const uint32_t nv = lv->nv, n = lv->nFine - nv;
  st->nv = nv;
  st->n = n;
  st->vn = lift_poolAllocZero(st->pool, 3 * (size_t)nv + 1, sizeof *st->vn); /* sums: read before written */
  st->owner = lv->topo == LIFT_TOPO_DUAL ? lift_poolAlloc(st->pool, n, sizeof *st->owner) : NULL;
  if (!st->vn || (lv->topo == LIFT_TOPO_DUAL && !st->owner)) {
    lift_shearEnd(st);
    return LIFT_ERR_MEMORY;
  }
  /* vertex normals: the Newell vectors of the level's faces, added to each corner in face order */
  double *vn = st->vn;
  for (uint32_t f = 0; f < faces->rows; f++) {
    const uint32_t a = faces->start[f], b = faces->start[f + 1];
    double nn[3] = {0, 0, 0};
    for (uint32_t i = a; i < b; i++) {
      const double *p = pos + 3 * (size_t)faces->idx[i], *q = pos + 3 * (size_t)faces->idx[i + 1 < b ? i + 1 : a];
      nn[0] += (p[1] - q[1]) * (p[2] + q[2]);
      nn[1] += (p[2] - q[2]) * (p[0] + q[0]);
      nn[2] += (p[0] - q[0]) * (p[1] + q[1]);
    }
    for (uint32_t i = a; i < b; i++)
      for (int c = 0; c < 3; c++) vn[3 * (size_t)faces->idx[i] + c] += nn[c];
  }
  if (st->owner)
    for (uint32_t v = 0; v < nv; v++)
      for (uint32_t i = lv->vertCorners.start[v]; i < lv->vertCorners.start[v + 1]; i++)
        if (lv->vertCorners.idx[i] >= nv) st->owner[lv->vertCorners.idx[i] - nv] = v;
  return LIFT_OK;
}

void lift_shearRange(const lift_ShearState *st, const lift_Level *lv, uint32_t from, uint32_t to, uint8_t *lead,
                     int16_t *ratio) {
  const uint32_t nv = lv->nv;
  const double *vn = st->vn;
  for (uint32_t i = from; i < to; i++) {
    const uint32_t s = nv + i;
    double nn[3] = {0, 0, 0};
    if (st->owner) { /* Doo-Sabin corner: its vertex */
      for (int c = 0; c < 3; c++) nn[c] = vn[3 * (size_t)st->owner[i] + c];
    } else if (s < nv + lv->ne) { /* edge point: its endpoints */
      const uint32_t *ev = &lv->edgeVerts[2 * (size_t)(s - nv)];
      for (int c = 0; c < 3; c++) nn[c] = vn[3 * (size_t)ev[0] + c] + vn[3 * (size_t)ev[1] + c];
    } else { /* quad face point: its corners */
      const uint32_t f = s - nv - lv->ne;
      for (uint32_t k = lv->faceVerts.start[f]; k < lv->faceVerts.start[f + 1]; k++)
        for (int c = 0; c < 3; c++) nn[c] += vn[3 * (size_t)lv->faceVerts.idx[k] + c];
    }
    const double m0 = fabs(nn[0]), m1 = fabs(nn[1]), m2 = fabs(nn[2]);
    const int k = m0 >= m1 ? (m0 >= m2 ? 0 : 2) : (m1 >= m2 ? 1 : 2);
    lead[i] = (uint8_t)k;
    for (int c = 0, t = 0; c < 3; c++) {
      if (c == k) continue;
      const double q = 256.0 * nn[c] / nn[k]; /* in [-256, 256], or NaN when nn[k] is 0 */
      ratio[2 * (size_t)i + t++] = (int16_t)(q >= -256.0 && q <= 256.0 ? floor(q + 0.5) : 0.0);
    }
  }
}

void lift_shearEnd(lift_ShearState *st) {
  lift_poolRelease(st->pool, st->vn, 3 * (size_t)st->nv + 1, sizeof *st->vn);
  lift_poolRelease(st->pool, st->owner, st->n, sizeof *st->owner);
  st->vn = NULL;
  st->owner = NULL;
}

int lift_shearFrames(const lift_Level *lv, const lift_Csr *faces, const double *pos, uint8_t *lead, int16_t *ratio) {
  lift_ShearState st = {NULL, NULL, 0, 0, NULL};
  if (lift_shearBegin(&st, lv, faces, pos) != LIFT_OK) return LIFT_ERR_MEMORY;
  lift_shearRange(&st, lv, 0, lv->nFine - lv->nv, lead, ratio);
  lift_shearEnd(&st);
  return LIFT_OK;
}
