/* lift_impl.h -- internal: the per-scheme function table that lift_plan.c dispatches through.
 * One scheme per file (lift_bspline.c, lift_loop.c, lift_cc.c, lift_ds.c, lift_interp.c); each file
 * defines its `const lift_SchemeOps lift_ops<Name>` and nothing else with external linkage except
 * shared helpers declared here. */
#ifndef LIFT_IMPL_H
#define LIFT_IMPL_H

#include "lift.h"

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
  void (*fwd)(const void *state, const lift_Level *lv, int32_t *xyz);
  void (*inv)(const void *state, const lift_Level *lv, int32_t *xyz);
  /* zero-detail float refinement, pos holds nFine*3 doubles with the coarse ones in [0, 3*nv) */
  void (*refineZero)(const void *state, const lift_Level *lv, double *pos);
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

#endif
