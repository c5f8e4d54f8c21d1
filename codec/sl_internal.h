/* sl_internal.h -- codec internals shared by the encoder (sl_enc.c) and the decoder (sl_dec.c).
 * Every constant here is part of the stream format: docs/FORMAT.md is the specification. */
#ifndef SL_INTERNAL_H
#define SL_INTERNAL_H

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "ent.h"
#include "lift.h"
#include "mesh_hier.h"
#include "sublift.h"

/* Floating point that decides stream bits (plans, shear frames) must not be contracted into fused multiply-adds
 * (docs/FORMAT.md): the Makefile passes -ffp-contract=off; clang also honours the standard pragma (GCC ignores
 * it with a warning, and its ISO C modes do not contract). */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

#define SL_MAGIC "SLFT"                 /* FORMAT.md#header */
#define SL_FLAG_QUANT 0x01u
#define SL_FLAG_ORDER 0x02u
#define SL_FLAGS_KNOWN (SL_FLAG_QUANT | SL_FLAG_ORDER)
#define SL_BLOCK_CODED 0                /* FORMAT.md#blocks: payload is range-coded */
#define SL_BLOCK_RAW 1                  /* payload is stored little-endian          */
#define SL_PRED_MAX 8                   /* FORMAT.md#level_blockj: predictor nibbles are 0..8 */
#define SL_DEFAULT_MAX_VERTICES (1u << 26)
#define SL_HEADER_MAX 1024              /* no valid header is longer                */

/* ---- byte helpers ---------------------------------------------------------------------------------- */
uint32_t sl_crc32(const uint8_t *p, size_t n);
/* LEB128: at most 5 bytes, value < 2^32. Returns bytes used, 0 if more input is needed, -1 if invalid. */
int sl_readVarint(const uint8_t *p, size_t n, uint32_t *v);
size_t sl_writeVarint(uint8_t *p, uint32_t v); /* writes 1..5 bytes */
void sl_put32(uint8_t *p, uint32_t v);
uint32_t sl_get32(const uint8_t *p);
void sl_putF64(uint8_t *p, double v);
double sl_getF64(const uint8_t *p);
void sl_setWhy(char *why, size_t cap, const char *fmt, ...);
/* FORMAT.md: every coefficient (base and details) lies within +-SL_MAX_COEF; decoders reject anything else. */
#define SL_MAX_COEF (1 << 30)

/* splitmix64's finalizer: hash tables keyed by vertex ids a stream chooses (no cheap clustering). */
static inline uint64_t sl_mix64(uint64_t x) {
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9u;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebu;
  return x ^ (x >> 31);
}

/* ---- coefficient context model (FORMAT.md#coefficients) -------------------------------------------- */
#define SL_CTX_LEVELS 3   /* finest, next finest, all coarser                                     */
#define SL_CTX_TYPES 2    /* quad: edge point / face point; other topologies: one type            */
#define SL_CTX_SAME 8     /* buckets of the same-level neighbour magnitude                        */
#define SL_CTX_COARSE 3   /* buckets of the coarser-level neighbour magnitude                      */
#define SL_CTX_COUNT (SL_CTX_LEVELS * SL_CTX_TYPES * SL_CTX_SAME * SL_CTX_COARSE)
/* The class-and-type part of a model index (levelClass * SL_CTX_TYPES + type): a shear slot's off bit model. */
static inline int sl_ctxClassType(int ctx) { return ctx / (SL_CTX_SAME * SL_CTX_COARSE); }
#define SL_CTX_SIGN 9     /* per model: sign of (same-level sum - n * prediction) x sign of the coarser sum   */

/* Per level: for each detail slot, the neighbours whose coefficients the decoder knows before it (the encoder's
 * explicit lists; the decoder gets the same sums from running totals, sl_dec.c decode_coded: a change to the
 * neighbour rules must be made in both, tests/t_codec.c round trips catch a mismatch). */
typedef struct {
  uint32_t first, end;        /* detail slots [first, end) of this level                           */
  uint32_t typeSplit;         /* slots >= typeSplit are of type 1 (quad face points)               */
  uint32_t *sameStart, *same; /* CSR over detail slots: earlier detail slots of the same level     */
  uint32_t *coarseStart, *coarse; /* CSR: coarser slots that hold details of coarser levels          */
} sl_LevelCtx;

int sl_buildLevelCtx(sl_LevelCtx *c, const lift_Level *lv, uint32_t baseVerts);
void sl_freeLevelCtx(sl_LevelCtx *c);

/* Model sets of SL_CTX_COUNT models each: [0] plain residuals and a shear frame's lead axis; [1] the two other
 * axes of a shear frame (much smaller than their neighbours' raw magnitudes suggest); [2 + b] residuals of
 * predict-only levels whose prediction's rounding offset falls in bin b (FORMAT.md#rounding-offsets). */
#define SL_CTX_SHEARED SL_CTX_COUNT
#define SL_FRAC_BINS 8
#define SL_CTX_FRAC(b) ((2 + (b)) * SL_CTX_COUNT)
#define SL_CTX_SETS (2 + SL_FRAC_BINS)
typedef struct {
  ent_IntModel m[SL_CTX_SETS * SL_CTX_COUNT];
  ent_Bit sign[SL_CTX_SETS * SL_CTX_COUNT][SL_CTX_SIGN]; /* the sign bits, instead of m[i].sign */
  ent_Bit off[SL_CTX_LEVELS * SL_CTX_TYPES]; /* a shear slot's "off its line" bit, by level class and type */
} sl_CoefModels;

/* ---- rounding offsets (FORMAT.md#rounding-offsets) --------------------------------------------------------
 * A predict-only level codes x - floor(P + 1/2) where the prediction P is a fixed-point sum the decoder knows
 * before the residual. On smooth dense levels the residual is mostly the rounding of x and of P: where P lay
 * between integers tells its distribution (about 0 when P was near an integer; 0 or +1 when P was just below
 * a half). frac = 2^16 (P - floor(P + 1/2)) in [-2^15, 2^15) picks the model set by |frac| and mirrors the
 * residual (and its sign context) when frac < 0, so both halves share the models. */
static inline int sl_fracBin(int32_t frac) {
  const uint32_t m = frac < 0 ? (uint32_t)(-(int64_t)frac) : (uint32_t)frac, b = (m * SL_FRAC_BINS) >> 15;
  return b < SL_FRAC_BINS ? (int)b : SL_FRAC_BINS - 1;
}
/* The sign context of the mirrored residual: both signs (same-level, coarser) swapped. */
static inline int sl_mirrorSignCtx(int sctx) {
  static const int8_t k[SL_CTX_SIGN] = {0, 2, 1, 6, 8, 7, 3, 5, 4};
  return k[sctx];
}
/* Model index and sign context of a residual whose prediction has offset frac; it is coded negated if frac < 0. */
static inline int sl_fracModel(int ctx, int sctx, int32_t frac, int *signCtx) {
  *signCtx = frac < 0 ? sl_mirrorSignCtx(sctx) : sctx;
  return SL_CTX_FRAC(sl_fracBin(frac)) + ctx;
}
/* Rounding offsets of level j's details (3 per detail slot) if Scheme[j-1] is predict-only, else frac = NULL.
 * Edge points first (sl_fracEdges: xyz holds level j-1's values in slots < V_(j-1)); quad face points predict
 * from the final edge points, so they follow once the edge details are known (sl_fracFaces: stores the final
 * edge points into xyz's edge-point slots, which the caller must restore to details before synthesis). */
typedef struct {
  int32_t *frac;
  int64_t *pred; /* the edge points' predictions, then the face points' */
  lift_Pool *pool; /* where they come from (the caller sets it: a decoding context's, or NULL) */
  size_t nd;       /* their length: 3 nd entries each */
} sl_Frac;
int sl_fracEdges(sl_Frac *fr, const lift_Plan *plan, const mesh_Hier *h, int j, const int32_t *xyz); /* SL_ERR_MEMORY */
void sl_fracFaces(sl_Frac *fr, const lift_Plan *plan, const mesh_Hier *h, int j, int32_t *xyz, const int32_t *coef);
void sl_freeFrac(sl_Frac *fr);
void sl_initCoefModels(sl_CoefModels *cm);

static inline uint32_t sl_bitlen(uint32_t x) { return x ? 32u - (uint32_t)__builtin_clz(x) : 0u; }

/* min(bitlength(min(floor(2 sum / n), 2^24 - 1)), maxBucket), 0 for an empty list (maxBucket < 24).
 * Without a division: with q = floor(2 sum / n) and d = bitlength(2 sum) - bitlength(n), bitlength(q) is d + 1
 * if 2 sum >= n * 2^d, else d (tests/t_fastpath.c checks this against the definition). */
static inline uint32_t sl_bucket(uint64_t sum, uint32_t n, uint32_t maxBucket) {
  uint64_t t = 2 * sum;
  if (n == 0 || t < n) return 0;
  uint32_t d = (uint32_t)(__builtin_clzll(n) - __builtin_clzll(t)); /* n fits in 32 bits: n << d <= t */
  uint32_t b = d + (t >= (uint64_t)n << d);
  return b > maxBucket ? maxBucket : b;
}

static inline int sl_sign3(int64_t x) { return x > 0 ? 2 : x < 0 ? 1 : 0; }

/* Model index, sign context and prediction of axis a of a slot (sl_axisFinish), or of all three (sl_slotFinish),
 * from its neighbour sums (FORMAT.md#coefficients): sum and mag are the signed and absolute sums of the ns
 * same-level neighbours, csum and cmag those of the nc coarser neighbours; ctxBase = (levelClass *
 * SL_CTX_TYPES + type) * SL_CTX_SAME. */
static inline void sl_axisFinish(int ctxBase, const int64_t sum[3], const uint64_t mag[3], uint32_t ns,
                                 const int64_t csum[3], const uint64_t cmag[3], uint32_t nc, int alphaQ, int a,
                                 int ctx[3], int sctx[3], int32_t pred[3]) {
  ctx[a] = (int)((ctxBase + sl_bucket(mag[a], ns, SL_CTX_SAME - 1)) * SL_CTX_COARSE +
                 sl_bucket(cmag[a], nc, SL_CTX_COARSE - 1));
  if (ns == 0 || alphaQ == 0) {
    pred[a] = 0;
  } else { /* floor((alphaQ * sum + 4 ns) / (8 ns)) */
    int64_t d = 8 * (int64_t)ns, t = sum[a] * alphaQ + d / 2, q = t / d;
    pred[a] = (int32_t)(q - ((t % d != 0) & (t < 0)));
  }
  /* ns < 2^32 and |pred| <= 2^30, so |ns * pred| < 2^62; |sum| < ns * 2^31 likewise: no int64 overflow */
  sctx[a] = sl_sign3(sum[a] - (int64_t)ns * pred[a]) * 3 + sl_sign3(csum[a]);
}
static inline void sl_slotFinish(int ctxBase, const int64_t sum[3], const uint64_t mag[3], uint32_t ns,
                                 const int64_t csum[3], const uint64_t cmag[3], uint32_t nc, int alphaQ,
                                 int ctx[3], int sctx[3], int32_t pred[3]) {
  for (int a = 0; a < 3; a++) sl_axisFinish(ctxBase, sum, mag, ns, csum, cmag, nc, alphaQ, a, ctx, sctx, pred);
}

/* Model index (FORMAT.md#coefficients) and prediction of the three axes of detail slot s, from the
 * coefficients known so far, with prediction weight alphaQ / 8. One pass over the neighbour lists. */
static inline void sl_slotModel(const sl_LevelCtx *c, int levelClass, uint32_t s, const int32_t *coef, int alphaQ,
                                int ctx[3], int sctx[3], int32_t pred[3]) {
  uint32_t i = s - c->first;
  uint64_t mag[3] = {0, 0, 0};
  int64_t sum[3] = {0, 0, 0};
  uint32_t n0 = c->sameStart[i], n1 = c->sameStart[i + 1], ns = n1 - n0;
  for (uint32_t k = n0; k < n1; k++) {
    const int32_t *x = coef + 3 * (size_t)c->same[k];
    for (int a = 0; a < 3; a++) {
      int64_t v = x[a];
      sum[a] += v;
      mag[a] += (uint64_t)(v < 0 ? -v : v);
    }
  }
  uint64_t cmag[3] = {0, 0, 0};
  int64_t csum[3] = {0, 0, 0};
  uint32_t m0 = c->coarseStart[i], m1 = c->coarseStart[i + 1];
  for (uint32_t k = m0; k < m1; k++) {
    const int32_t *x = coef + 3 * (size_t)c->coarse[k];
    for (int a = 0; a < 3; a++) {
      int64_t v = x[a];
      csum[a] += v;
      cmag[a] += (uint64_t)(v < 0 ? -v : v);
    }
  }
  int base = (levelClass * SL_CTX_TYPES + (s >= c->typeSplit)) * SL_CTX_SAME;
  sl_slotFinish(base, sum, mag, ns, csum, cmag, m1 - m0, alphaQ, ctx, sctx, pred);
}
/* The predictor byte that opens a coded level payload: a nibble alphaQ (0..8) per type. */
static inline int sl_predAlpha(int predByte, uint32_t s, const sl_LevelCtx *c) {
  return (predByte >> (s >= c->typeSplit ? 4 : 0)) & 15;
}
static inline int sl_levelClass(int level, int levels) {
  return level == levels ? 0 : level == levels - 1 ? 1 : 2;
}

/* ---- normal shear (FORMAT.md#normal-shear) ------------------------------------------------------------
 * Details of noisy levels point mostly along the surface normal. A level coded in shear frames codes each slot's
 * lead axis k (where the coarse normal n is largest) first, then each other axis c minus the share of the lead
 * that n predicts for it: lift_shearTerm(r_c, x) with r_c = round(256 n_c / n_k), so |r_c| <= 256. Two forms:
 * x = the lead residual (after the neighbour prediction, which then applies to every axis), or x = the lead
 * detail itself (the neighbour prediction applies to the lead only), which leaves exactly zero on both other
 * axes of a detail on its normal line (a normal remesh's). Exactly invertible given n, which both sides compute
 * from level j-1 (lift_shearFrames). */
typedef struct {
  uint8_t *lead;  /* per detail slot of the level: k                                        */
  int16_t *ratio; /* per detail slot: r_c of the two other axes, in increasing axis order     */
  int form;       /* SL_FORM_RESIDUAL or SL_FORM_DETAIL (sublift.h)                          */
  lift_Pool *pool; /* where lead and ratio come from (the caller sets it), or NULL              */
  uint32_t n;     /* detail slots: their length                                             */
} sl_Shear;
/* Shear frames of level j's details from the synthesized values of level j-1 (xyz, slots < V_(j-1)) under
 * plan. SL_OK or SL_ERR_MEMORY. */
int sl_buildShear(sl_Shear *sh, const lift_Plan *plan, const mesh_Hier *h, int j, const int32_t *xyz);
/* The same in parts: sh's arrays allocated and st's vertex normals computed (lift_shearBegin), so that
 * lift_shearRange can fill sh in chunks (the decoder's helper thread); lift_shearEnd(st) after. SL_OK, or
 * SL_ERR_MEMORY with nothing left to free. */
int sl_shearBegin(sl_Shear *sh, lift_ShearState *st, const lift_Plan *plan, const mesh_Hier *h, int j,
                  const int32_t *xyz);
void sl_freeShear(sl_Shear *sh);

/* ---- base mesh models (FORMAT.md#base_block) -------------------------------------------------------- */
typedef struct {
  /* [c] of inPrev and prevIndex: c = 1 if the previous face's last corner was a new vertex (the strip then
   * goes on through the first free edge; after an old corner it mostly turns to the next one) */
  ent_IntModel degree, oldIndex, prevIndex[2], predIndex, succIndex, coord[3];
  ent_Bit isNew[3];  /* [0] corner 0 of a face; the others: [1] no gate at edge 1, [2] a gate at edge 1 */
  ent_Bit inPrev[2]; /* corners 0, 1: an edge of the previous face, reversed        */
  ent_Bit inPred;    /* corner j > 0: an open predecessor of corner j-1             */
  ent_Bit inSucc;    /* the last corner, not inPred: an open successor of corner 0  */
} sl_BaseModels;
void sl_initBaseModels(sl_BaseModels *bm);

/* Boundary lists of the base connectivity coding (FORMAT.md#base_block), over the half-edges of the faces
 * coded so far: pred(v) = the x of the half-edges x -> v, succ(v) = the y of the half-edges v -> y, newest
 * first. An entry is open while its twin (v -> x, resp. y -> v) has not been coded: the open entries run
 * along the boundary of the coded region, where a face's next old corner almost always lies. */
#define SL_PRED_SEARCH 64 /* a lookup scans at most the 64 newest entries of a list */

/* Half-edge map x -> y => a value, open addressing kept at most half full, growing as entries come (a hostile
 * header's counts allocate nothing). Zeroed = empty. */
typedef struct {
  uint64_t *key; /* x << 32 | y, UINT64_MAX: empty slot */
  uint32_t *val;
  size_t mask, n; /* table size - 1 (a power of two), entries */
} sl_HeMap;
int sl_heMapPut(sl_HeMap *m, uint32_t x, uint32_t y, uint32_t val); /* an existing entry stays; SL_ERR_MEMORY */
uint32_t sl_heMapGet(const sl_HeMap *m, uint32_t x, uint32_t y);   /* LIFT_NONE if absent */
void sl_heMapFree(sl_HeMap *m);

typedef struct {
  uint32_t *head[2];  /* per vertex: newest entry of pred (0) and succ (1), or LIFT_NONE */
  uint32_t *link[2];  /* per entry: the next older entry of the same list               */
  uint32_t *other[2]; /* per entry k, half-edge x -> y: other[0][k] = x, other[1][k] = y  */
  sl_HeMap edges;     /* the half-edges so far                                          */
  size_t cap;         /* entries allocated                                               */
  uint32_t n, nv;
} sl_PredLists;
/* Tables grow with the faces added (a hostile header's corner count allocates nothing). */
int sl_predInit(sl_PredLists *pl, uint32_t nv); /* SL_OK or SL_ERR_MEMORY */
void sl_predFree(sl_PredLists *pl);
int sl_predAddFace(sl_PredLists *pl, const uint32_t *corner, uint32_t n); /* its n half-edges; SL_ERR_MEMORY */
/* Position of x among the open entries of list dir (0 pred, 1 succ) of v, within the scan limit, or -1. */
int sl_openFind(const sl_PredLists *pl, int dir, uint32_t v, uint32_t x);
/* Open entry u of list dir of v, or LIFT_NONE if there is none within the scan limit. */
uint32_t sl_openAt(const sl_PredLists *pl, int dir, uint32_t v, uint32_t u);

/* ---- base coefficient prediction (sl_base.c, FORMAT.md#base_block) --------------------------------- */
typedef struct {
  uint32_t nv;
  uint32_t *pstart, *par;  /* CSR: parallelograms (a, b, c) of vertex s, all < s: predict a + c - b    */
  uint32_t *nstart, *nbr;  /* CSR: face neighbours of s below s                                        */
} sl_BasePred;
int sl_buildBasePred(sl_BasePred *bp, uint32_t nv, uint32_t nf, const uint32_t *faceStart, const uint32_t *faceIdx);
void sl_freeBasePred(sl_BasePred *bp);
/* scale: the base slots' scales (lift_levelScale of level 0), or NULL for none (no levels): a neighbour's
 * coefficient enters s's prediction rescaled to s's scale (FORMAT.md#base_block). */
void sl_basePredict(const sl_BasePred *bp, uint32_t s, const int32_t *coef, const double *scale, int32_t pred[3]);

#endif
