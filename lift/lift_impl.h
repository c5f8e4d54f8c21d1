/* lift_impl.h -- internal: the per-scheme function table that lift_plan.c dispatches through.
 * One scheme per file (lift_bspline.c, lift_loop.c, lift_cc.c, lift_ds.c, lift_interp.c,
 * lift_avgdual.c); each file
 * defines its `const lift_SchemeOps lift_ops<Name>` and nothing else with external linkage except
 * shared helpers declared here. */
#ifndef LIFT_IMPL_H
#define LIFT_IMPL_H

#include <stdlib.h>
#include <string.h>
#include <stdint.h>
#include "lift.h"

/* Floating point that decides stream bits (plans, shear frames) must not be contracted into fused multiply-adds
 * (docs/FORMAT.md): the Makefile passes -ffp-contract=off; clang also honours the standard pragma (GCC ignores
 * it with a warning, and its ISO C modes do not contract). */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

typedef struct {
  lift_Scheme id;
  lift_Topology topo;
  const char *name;
  /* Precompute per-level data (fixed-point weights etc.). sigmaFine: nFine scales of the fine slots
   * on input (1.0 at the finest level); on return sigmaCoarse[0..nv) holds the coarse slots' scales
   * (the factor by which stored coarse values exceed true-unit values), and sigmaFine may be
   * updated for detail slots. Must be a deterministic function of connectivity only. */
  int (*prepare)(void **state, const lift_Level *lv, double *sigmaFine, double *sigmaCoarse);
  void (*freeState)(void *state);
  /* Analysis in place; returns nonzero if a result left the int32 range (the step is then not
   * invertible and the caller reports LIFT_ERR_RANGE). Accumulators must not overflow int64 for any
   * int32 input (bound the weights and row lengths at prepare time). */
  int (*fwd)(const void *state, const lift_Level *lv, int32_t *xyz);
  void (*inv)(const void *state, const lift_Level *lv, int32_t *xyz);
  /* zero-detail float refinement, pos holds nFine*3 doubles with the coarse ones in [0, 3*nv) */
  void (*refineZero)(const void *state, const lift_Level *lv, double *pos);
  /* Predict-only schemes (else NULL): lift_predictRange, and synthesis given its predictions. */
  int (*predict)(const void *state, const lift_Level *lv, const int32_t *xyz, uint32_t from, uint32_t to,
                 int64_t *pred, int32_t *frac);
  void (*invPredicted)(const void *state, const lift_Level *lv, int32_t *xyz, const int64_t *pred);
  /* Optional (else NULL): the expensive part of prepare, which only fwd and inv need, so that decoders can
   * defer it (lift_planCreateDeferred, lift_planFinish). sigmaFine and sigmaCoarse are the scales prepare saw
   * and left (sigmaFine NULL: all 1, the finest level). Several threads may call it at once on one state and
   * share the work; the call that completes the step sets *complete and returns the step's result, the others
   * return LIFT_OK (their share done) or LIFT_ERR_MEMORY (they could take no share). Once *cancel is set, callers
   * take no more work and return (the step then never completes: only freeing the plan may follow). Writes only
   * into state. */
  int (*finish)(void *state, const lift_Level *lv, const double *sigmaFine, const double *sigmaCoarse,
                const _Atomic int *cancel, int *complete);
} lift_SchemeOps;

/* Floor division for a positive divisor: the only division kernels may use on signed values. */
static inline int64_t lift_floorDiv(int64_t a, int64_t d) {
  int64_t q = a / d;
  return q - ((a % d != 0) & ((a < 0) != (d < 0)));
}
/* floor(a / 2^s + 1/2) for fixed-point terms, without shifting negative values. */
static inline int64_t lift_roundShift(int64_t a, int s) {
  return lift_floorDiv(a + ((int64_t)1 << (s - 1)), (int64_t)1 << s);
}

/* fix(num / den) through a small direct-mapped cache of operand pairs, for plan set-up: plan weights repeat a
 * few scale ratios (scales are constant over regions), and equal operand bits give the same quotient, so a hit
 * returns exactly what the division would. fix(0.0) must be 0 (the fresh entries are 0.0 / 1.0 -> 0). */
#define LIFT_MEMO_BITS 7
typedef struct {
  uint64_t num[1 << LIFT_MEMO_BITS], den[1 << LIFT_MEMO_BITS];
  int64_t w[1 << LIFT_MEMO_BITS];
} lift_DivMemo;
static inline void lift_memoInit(lift_DivMemo *m) {
  for (int i = 0; i < 1 << LIFT_MEMO_BITS; i++) m->num[i] = 0, m->den[i] = 0x3ff0000000000000u, m->w[i] = 0;
}
static inline uint64_t lift_doubleBits(double x) {
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  return u;
}
static inline int64_t lift_memoFixDiv(lift_DivMemo *m, double num, double den, int64_t (*fix)(double)) {
  uint64_t a = lift_doubleBits(num), b = lift_doubleBits(den);
  unsigned h = (unsigned)(((a ^ (b * 0x9e3779b97f4a7c15u)) * 0xd6e8feb86659fd93u) >> (64 - LIFT_MEMO_BITS));
  if (a != m->num[h] || b != m->den[h]) m->num[h] = a, m->den[h] = b, m->w[h] = fix(num / den);
  return m->w[h];
}

/* Longest neighbour row (valence, face degree) any scheme accepts: keeps int64 sums of int32 values
 * times small integer weights exact (prepare returns LIFT_ERR_TOPOLOGY beyond it). */
#define LIFT_MAX_ROW 1024

/* Store an int64 result into int32 storage; *ovf |= 1 when it does not fit. */
static inline int32_t lift_store(int64_t v, int *ovf) {
  *ovf |= (v < INT32_MIN) | (v > INT32_MAX);
  return (int32_t)(uint32_t)(uint64_t)v;
}

/* cos(2*pi*j/n) from IEEE + - * / only (bit-identical on every conforming compiler): literals for
 * j = 1, n <= 32, otherwise octant reduction and Taylor series (lift_plan.c). */
double lift_cos2pi(uint32_t j, uint32_t n);

/* Doo-Sabin weights of an n-gon, n = 3..64 (lift_ds.c): corner i of the refined face is
 * sum_j a[(j - i) mod n] v_j, a_0 = (n+5)/(4n), a_j = (3 + 2 cos(2 pi j/n))/(4n). */
void lift_dooSabinWeights(int n, double *a);

/* Test hook (lift_loop.c): Loop update weights of edge e in true units; writes up to 4 vertices and
 * weights, returns their count (0: singular system, no update), -1 on bad arguments. */
int lift_loopUpdateWeights(const lift_Level *lv, uint32_t e, uint32_t *verts, double *w);

/* The scheme tables (lift_plan.c indexes them by lift_Scheme). */
extern const lift_SchemeOps lift_opsLinear, lift_opsCubic, lift_opsQuintic, lift_opsLoop;
extern const lift_SchemeOps lift_opsCatmullClark, lift_opsDooSabin; /* lift_cc.c, lift_ds.c */
extern const lift_SchemeOps lift_opsInterpQuad, lift_opsInterpTri;  /* lift_interp.c */
extern const lift_SchemeOps lift_opsInterpDual;                      /* lift_avgdual.c */

#endif
