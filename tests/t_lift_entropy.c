/* t_lift_entropy.c -- order-0 entropy of the B-spline coefficients of the two-blobs preset at 5 quad
 * levels (MATH.md section 6: cubic about 11.3 KB; cubic < quintic < linear). */
#include <math.h>
#include <string.h>
#include "lift.h"
#include "mesh_hier.h"
#include "remesh.h"
#include "test.h"

/* One histogram over all coefficients (every slot and axis), in bytes. */
static double entropyBytes(const int32_t *x, size_t n) {
  int32_t lo = x[0], hi = x[0];
  for (size_t i = 0; i < n; i++) { lo = x[i] < lo ? x[i] : lo; hi = x[i] > hi ? x[i] : hi; }
  size_t range = (size_t)((int64_t)hi - lo + 1);
  if (range > (1u << 26)) return -1;
  unsigned *cnt = calloc(range, sizeof *cnt);
  for (size_t i = 0; i < n; i++) cnt[x[i] - lo]++;
  double bits = 0;
  for (size_t i = 0; i < range; i++)
    if (cnt[i]) bits -= cnt[i] * log2((double)cnt[i] / (double)n);
  free(cnt);
  return bits / 8;
}

int main(void) {
  t_Counts tc = {0, 0};
  const int L = 5;
  mesh_Err err = {{0}};
  rm_Preset pre;
  mesh_Mesh m;
  memset(&m, 0, sizeof m);
  int rc = rm_preset(&pre, "two-blobs", &err);
  CHECKF(&tc, rc == 0, "preset: %s", err.msg);
  if (rc) return t_report("t_lift_entropy", &tc);
  rc = rm_presetMesh("two-blobs", LIFT_TOPO_QUAD, L, &m, NULL, &err);
  CHECKF(&tc, rc == 0 && m.ipos, "preset mesh: %s", err.msg);
  mesh_Hier h;
  int hrc = mesh_buildHier(&h, LIFT_TOPO_QUAD, L, pre.base.nv, pre.base.nf, pre.base.faceStart, pre.base.faceIdx, 0, &err);
  CHECKF(&tc, hrc == 0, "hierarchy: %s", err.msg);
  if (rc == 0 && hrc == 0) {
    /* the preset mesh must be in hierarchy slot order with the hierarchy's faces */
    const lift_Csr *ff = mesh_hierFaces(&h, L);
    int same = m.nv == h.nVerts[L] && m.nf == ff->rows &&
               memcmp(m.faceStart, ff->start, (m.nf + 1) * sizeof *ff->start) == 0 &&
               memcmp(m.faceIdx, ff->idx, ff->start[ff->rows] * sizeof *ff->idx) == 0;
    CHECKF(&tc, same, "preset mesh is not in hierarchy order (%u vs %u vertices)", m.nv, h.nVerts[L]);
    const lift_Scheme schemes[3] = {LIFT_LINEAR, LIFT_CUBIC, LIFT_QUINTIC};
    double kb[3] = {0, 0, 0};
    int32_t *x = malloc(3 * (size_t)m.nv * sizeof *x);
    printf("two-blobs, %d quad levels, %u vertices: order-0 entropy of all coefficients\n", L, m.nv);
    for (int s = 0; s < 3 && same; s++) {
      lift_Scheme sch[MESH_MAX_LEVELS];
      for (int k = 0; k < L; k++) sch[k] = schemes[s];
      lift_Plan *plan = NULL;
      CHECK(&tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
      memcpy(x, m.ipos, 3 * (size_t)m.nv * sizeof *x);
      CHECK(&tc, lift_analyze(plan, x) == LIFT_OK);
      kb[s] = entropyBytes(x, 3 * (size_t)m.nv) / 1024;
      lift_synthesize(plan, x, L);
      CHECK(&tc, memcmp(x, m.ipos, 3 * (size_t)m.nv * sizeof *x) == 0);
      printf("  %-8s %7.2f KB  %5.2f bits/vertex\n", lift_schemeName(schemes[s]), kb[s], kb[s] * 8192 / m.nv);
      lift_planFree(plan);
    }
    free(x);
    if (same) {
      CHECKF(&tc, fabs(kb[1] - 11.3) <= 1.13, "cubic %.2f KB, expected 11.3 KB +- 10%%", kb[1]);
      CHECKF(&tc, kb[1] < kb[2] && kb[2] < kb[0], "expected cubic < quintic < linear: %.2f %.2f %.2f", kb[1], kb[2], kb[0]);
    }
  }
  mesh_freeHier(&h);
  mesh_free(&m);
  rm_freePreset(&pre);
  return t_report("t_lift_entropy", &tc);
}
