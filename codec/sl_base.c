/* sl_base.c -- prediction of the base coefficients from base vertices decoded before them
 * (FORMAT.md#base_block). Shared by the encoder and the decoder. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "sl_internal.h"

void sl_freeBasePred(sl_BasePred *bp) {
  free(bp->pstart);
  free(bp->par);
  free(bp->nstart);
  free(bp->nbr);
  memset(bp, 0, sizeof *bp);
}

/* Parallelograms: quad faces in which vertex s has its two face neighbours a, c and the opposite corner b
 * all below s, and triangles (a, s, c) whose neighbour across edge (a, c) has its third vertex b below s
 * (prediction a + c - b). Neighbours: face neighbours below s (once per face shared with s).
 * Two passes over the faces: count, then fill through cursors. */
int sl_buildBasePred(sl_BasePred *bp, uint32_t nv, uint32_t nf, const uint32_t *fs, const uint32_t *fx) {
  memset(bp, 0, sizeof *bp);
  sl_HeMap third = {0}; /* triangles by half-edge: x -> y => the third vertex */
  for (uint32_t f = 0; f < nf; f++)
    for (uint32_t k = 0; k < 3 && fs[f + 1] - fs[f] == 3; k++)
      if (sl_heMapPut(&third, fx[fs[f] + k], fx[fs[f] + (k + 1) % 3], fx[fs[f] + (k + 2) % 3]) != SL_OK) {
        sl_heMapFree(&third);
        return SL_ERR_MEMORY;
      }
  bp->nv = nv;
  bp->pstart = lift_allocZero((size_t)nv + 1, sizeof *bp->pstart);
  bp->nstart = lift_allocZero((size_t)nv + 1, sizeof *bp->nstart);
  uint32_t *pcur = NULL, *ncur = NULL;
  if (!bp->pstart || !bp->nstart) goto oom;
  for (int pass = 0; pass < 2; pass++) {
    for (uint32_t f = 0; f < nf; f++) {
      uint32_t a0 = fs[f], n = fs[f + 1] - a0;
      for (uint32_t k = 0; k < n; k++) {
        uint32_t s = fx[a0 + k], prev = fx[a0 + (k + n - 1) % n], next = fx[a0 + (k + 1) % n];
        uint32_t opp = n == 4 ? fx[a0 + (k + 2) % 4] : LIFT_NONE;
        if (n == 3) opp = sl_heMapGet(&third, prev, next); /* the triangle across the edge next -> prev */
        int para = (n == 4 || n == 3) && prev < s && next < s && opp < s;
        if (pass == 0) {
          bp->nstart[s + 1] += (prev < s) + (next < s);
          bp->pstart[s + 1] += para;
          continue;
        }
        if (prev < s) bp->nbr[ncur[s]++] = prev;
        if (next < s) bp->nbr[ncur[s]++] = next;
        if (para) {
          uint32_t *t = bp->par + 3 * (size_t)pcur[s]++;
          t[0] = prev;
          t[1] = opp;
          t[2] = next;
        }
      }
    }
    if (pass == 0) {
      for (uint32_t v = 0; v < nv; v++) {
        bp->pstart[v + 1] += bp->pstart[v];
        bp->nstart[v + 1] += bp->nstart[v];
      }
      bp->par = malloc(3 * (size_t)bp->pstart[nv] * sizeof *bp->par + 1);
      bp->nbr = malloc((size_t)bp->nstart[nv] * sizeof *bp->nbr + 1);
      pcur = malloc(((size_t)nv + 1) * sizeof *pcur);
      ncur = malloc(((size_t)nv + 1) * sizeof *ncur);
      if (!bp->par || !bp->nbr || !pcur || !ncur) goto oom;
      memcpy(pcur, bp->pstart, ((size_t)nv + 1) * sizeof *pcur);
      memcpy(ncur, bp->nstart, ((size_t)nv + 1) * sizeof *ncur);
    }
  }
  free(pcur);
  free(ncur);
  sl_heMapFree(&third);
  return SL_OK;
oom:
  free(pcur);
  free(ncur);
  sl_heMapFree(&third);
  sl_freeBasePred(bp);
  return SL_ERR_MEMORY;
}


static int64_t floor_mean(int64_t sum, int64_t n) {
  int64_t t = 2 * sum + n, d = 2 * n, q = t / d; /* floor(sum / n + 1/2) */
  return q - ((t % d != 0) & (t < 0));
}

/* Coefficient of u on s's scale: scale-tracked schemes store sigma * position with sigma varying by valence,
 * so neighbours are compared in true units. Ratio q = Q24(sigma_s / sigma_u) clamped to [2^-6, 2^6]; then
 * R_24(q * c), exact (q = 2^24 when the scales are equal). |q c| <= 2^30 * 2^31, |result| < 2^37. */
static int64_t rescaled(const double *scale, uint32_t s, uint32_t u, const int32_t *coef, int a) {
  int64_t c = coef[3 * (size_t)u + a];
  if (!scale || scale[s] == scale[u]) return c;
  double r = scale[s] / scale[u];
  r = !(r >= 0x1p-6) ? 0x1p-6 : r > 0x1p6 ? 0x1p6 : r; /* a NaN ratio would take the lower clamp */
  int64_t q = (int64_t)floor(r * 16777216.0 + 0.5);
  return floor_mean(q * c, 16777216);
}

void sl_basePredict(const sl_BasePred *bp, uint32_t s, const int32_t *coef, const double *scale, int32_t pred[3]) {
  uint32_t p0 = bp->pstart[s], p1 = bp->pstart[s + 1], n0 = bp->nstart[s], n1 = bp->nstart[s + 1];
  for (int a = 0; a < 3; a++) {
    int64_t sum = 0;
    if (p1 > p0) {
      for (uint32_t k = p0; k < p1; k++) {
        const uint32_t *t = bp->par + 3 * (size_t)k;
        sum += rescaled(scale, s, t[0], coef, a) + rescaled(scale, s, t[2], coef, a) - rescaled(scale, s, t[1], coef, a);
      }
      /* a quarter of the neighbour mean smooths the parallelograms (-0.4% on elephant); a parallelogram's
       * a and c are face neighbours below s, so the neighbour list is not empty */
      int64_t nm = 0;
      for (uint32_t k = n0; k < n1; k++) nm += rescaled(scale, s, bp->nbr[k], coef, a);
      sum = floor_mean(3 * floor_mean(sum, p1 - p0) + floor_mean(nm, n1 - n0), 4);
    } else if (n1 > n0) {
      for (uint32_t k = n0; k < n1; k++) sum += rescaled(scale, s, bp->nbr[k], coef, a);
      sum = floor_mean(sum, n1 - n0);
    } else {
      sum = s ? rescaled(scale, s, s - 1, coef, a) : 0;
    }
    /* a prediction only has to be deterministic: clamp it to the coefficient range */
    pred[a] = (int32_t)(sum > (1 << 30) ? (1 << 30) : sum < -(1 << 30) ? -(1 << 30) : sum);
  }
}
