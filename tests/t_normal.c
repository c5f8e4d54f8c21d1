/* t_normal.c -- normal remeshing (rm_Options.normal): every new vertex on the lattice line of its slot's normal
 * shear frame through its interpolating prediction (checked with the lift kernels' analysis, not the remesher's
 * own prediction path), every vertex within half a grid diagonal of the surface (dual: one grid step), the same
 * counts as the smooth remesh, lossless round trips with every level in shear frames, smaller streams than the smooth remesh,
 * determinism and the option's errors. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "mesh_hier.h"
#include "remesh.h"
#include "sublift.h"
#include "t_slview.h"
#include "test.h"

static void testPreset(t_Counts *tc, const char *name, lift_Topology topo, int L, int N) {
  const int K = L - N; /* levels 1..K: the smooth remesh */
  mesh_Err err;
  rm_Preset p;
  CHECK(tc, rm_preset(&p, name, &err) == 0);
  mesh_Mesh m, s, m2;
  memset(&m, 0, sizeof m), memset(&s, 0, sizeof s), memset(&m2, 0, sizeof m2);
  rm_Report r, rs;
  int rc = rm_presetMeshNormal(name, topo, L, N, &m, &r, &err);
  CHECKF(tc, rc == 0, "%s topo %d: %s", name, (int)topo, err.msg);
  CHECK(tc, rm_presetMeshNormal(name, topo, L, 0, &s, &rs, &err) == 0);
  if (rc || !s.ipos) goto done;
  CHECK(tc, m.nv == s.nv && m.nf == s.nf && !memcmp(m.faceStart, s.faceStart, 4 * ((size_t)m.nf + 1)) &&
                !memcmp(m.faceIdx, s.faceIdx, 4 * (size_t)m.faceStart[m.nf]));
  CHECK(tc, m.hasQuant && m.step == p.step && r.nonConverged == 0);
  /* dual: 2%, which needs the fallback's fewest smooth corners (all of them: 1.8% and 3.1% on the presets) */
  CHECKF(tc, r.offLine <= (m.nv - r.nVerts[K]) / (topo == LIFT_TOPO_DUAL ? 50 : 100), "%s topo %d: %u off their line",
         name, (int)topo, r.offLine);
  CHECKF(tc, r.flipped == 0 && r.minAngle > 10.0, "%s topo %d: flipped %u, min angle %g", name, (int)topo, r.flipped,
         r.minAngle);

  /* the lattice line, checked by analysis under the all-interpolating plan */
  mesh_Hier h;
  rm_Preset *pp = &p;
  mesh_Mesh tri;
  memset(&tri, 0, sizeof tri);
  const mesh_Mesh *b = &pp->base;
  if (topo == LIFT_TOPO_TRI) {
    CHECK(tc, rm_triangulate(&pp->base, &tri, &err) == 0);
    b = &tri;
  }
  CHECK(tc, mesh_buildHier(&h, topo, L, b->nv, b->nf, b->faceStart, b->faceIdx, 0, &err) == 0);
  lift_Scheme sch[MESH_MAX_LEVELS];
  for (int k = 0; k < L; k++)
    sch[k] = topo == LIFT_TOPO_QUAD ? LIFT_INTERP_QUAD : topo == LIFT_TOPO_TRI ? LIFT_INTERP_TRI : LIFT_INTERP_DUAL;
  lift_Plan *plan = NULL;
  CHECK(tc, lift_planCreate(&plan, h.lev, L, sch) == LIFT_OK);
  int32_t *det = malloc(12 * (size_t)m.nv);
  double *pos = malloc(24 * (size_t)m.nv);
  uint8_t *lead = malloc(m.nv);
  int16_t *ratio = malloc(4 * (size_t)m.nv);
  uint32_t off = 0, total = 0;
  if (plan && det && pos && lead && ratio) {
    memcpy(det, m.ipos, 12 * (size_t)m.nv);
    for (int k = L - 1; k >= K; k--) { /* step by step: level k's values are then det's first slots */
      const lift_Level *lv = &h.lev[k];
      CHECK(tc, lift_analyzeStep(plan, k, det) == LIFT_OK);
      for (size_t i = 0; i < 3 * (size_t)lv->nv; i++) pos[i] = det[i];
      if (topo != LIFT_TOPO_DUAL) CHECK(tc, memcmp(det, m.ipos, 12 * (size_t)lv->nv) == 0); /* nested levels */
      CHECK(tc, lift_shearFrames(lv, mesh_hierFaces(&h, k), pos, lead, ratio) == LIFT_OK);
      for (uint32_t s2 = lv->nv; s2 < lv->nFine; s2++) {
        const int32_t *d = det + 3 * (size_t)s2;
        const uint32_t i = s2 - lv->nv;
        int ok = 1;
        for (int c = 0, t = 0; c < 3; c++)
          if (c != lead[i]) ok &= d[c] == lift_shearTerm(ratio[2 * (size_t)i + t++], d[lead[i]]);
        off += !ok;
        total++;
      }
    }
  }
  /* dual fallbacks give corners the smooth chain differences, whose details may happen to lie on their lines (a zero
   * detail does) */
  CHECKF(tc, total == m.nv - h.nVerts[K] && (topo == LIFT_TOPO_DUAL ? off <= r.offLine : off == r.offLine), "%s topo %d: %u of %u slots off their line, report %u",
         name, (int)topo, off, total, r.offLine);
  lift_planFree(plan);
  free(det), free(pos), free(lead), free(ratio);
  mesh_freeHier(&h);
  mesh_free(&tri);

  /* every vertex within half a grid diagonal of the surface (the field, evaluated here) */
  double worst = 0;
  for (uint32_t i = 0; i < m.nv; i++) {
    double q[3], v, g[3];
    for (int k = 0; k < 3; k++) q[k] = m.step * m.ipos[3 * i + k];
    p.field.eval(&p.field, q, &v, g);
    worst = fmax(worst, fabs(v - p.iso) / sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]));
  }
  /* dual, one normal level: within one grid step, else the smooth corners (rm_normal.c) */
  const double bound = topo == LIFT_TOPO_DUAL ? m.step * 1.0001 : 0.5 * sqrt(3.0) * m.step * 1.01;
  CHECKF(tc, worst <= bound && fabs(worst - r.maxResQ) <= 1e-12 * (1 + worst),
         "%s topo %d: residual %g (report %g, step %g)", name, (int)topo, worst, r.maxResQ, m.step);

  /* lossless, every level in shear frames, smaller than the smooth remesh */
  sl_Mesh in = t_slView(&m), ins = t_slView(&s), out;
  sl_cParams cp;
  sl_defaultCParams(&cp);
  sl_encodeInfo info, infos;
  void *buf = NULL, *bufs = NULL;
  size_t n = 0, ns = 0;
  CHECK(tc, sl_compressAlloc(&buf, &n, &in, &cp, &info, NULL, 0) == SL_OK);
  CHECK(tc, sl_compressAlloc(&bufs, &ns, &ins, &cp, &infos, NULL, 0) == SL_OK);
  int sheared = 0; /* the detector may start from the dual base of a quad mesh, and code level 1 otherwise */
  for (int k = 0; k < info.levels; k++) sheared += info.levelShear[k] != 0;
  CHECKF(tc, info.levels == L && info.levelShear[L - 1] && (N < L || sheared >= L - 1),
         "%s topo %d: %d of %d levels sheared", name, (int)topo, sheared, info.levels);
  /* the details on their normal lines leave zeros on both other axes in the frames of the detail */
  CHECKF(tc, info.levels == L && info.levelShear[L - 1] == SL_FORM_DETAIL, "%s topo %d: finest level's shear form %d",
         name, (int)topo, info.levelShear[L - 1]);
  /* the whole hierarchy normal can cost more than the smooth remesh (two-blobs tri at 4 levels: coarse normal
   * offsets cost more than Loop's coarse wavelets); the finest two levels normal always paid when measured (dual:
   * the finest one) */
  if (N == (topo == LIFT_TOPO_DUAL ? 1 : 2)) CHECKF(tc, n < ns, "%s topo %d: %zu bytes, smooth remesh %zu", name, (int)topo, n, ns);
  free(buf);
  buf = NULL;
  cp.keepOrder = 1; /* the exact arrays back */
  CHECK(tc, sl_compressAlloc(&buf, &n, &in, &cp, NULL, NULL, 0) == SL_OK);
  memset(&out, 0, sizeof out);
  CHECK(tc, buf && sl_decompress(&out, buf, n, NULL) == SL_OK);
  CHECK(tc, out.vertexCount == m.nv && out.faceCount == m.nf && !memcmp(out.pos, m.ipos, 12 * (size_t)m.nv) &&
                !memcmp(out.faceStart, m.faceStart, 4 * ((size_t)m.nf + 1)) &&
                !memcmp(out.faceIndex, m.faceIdx, 4 * (size_t)m.faceStart[m.nf]));
  sl_freeMesh(&out);
  free(buf), free(bufs);

  /* determinism */
  CHECK(tc, rm_presetMeshNormal(name, topo, L, N, &m2, NULL, &err) == 0 && m2.ipos &&
                !memcmp(m2.ipos, m.ipos, 12 * (size_t)m.nv));
done:
  mesh_free(&m), mesh_free(&s), mesh_free(&m2);
  rm_freePreset(&p);
}

static void testErrors(t_Counts *tc) {
  mesh_Err err;
  mesh_Mesh m;
  rm_Preset p;
  CHECK(tc, rm_preset(&p, "two-blobs", &err) == 0);
  rm_Options o;
  rm_defaultOptions(&o);
  o.levels = 2;
  o.iso = p.iso;
  o.normal = 1;
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == MESH_ERR_PARAM); /* no quantization */
  o.step = p.step;
  o.levels = 0; /* the base alone: the smooth path's quantized base */
  mesh_Mesh s;
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == 0);
  o.normal = 0;
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &s, NULL, &err) == 0);
  CHECK(tc, m.nv == s.nv && m.ipos && s.ipos && !memcmp(m.ipos, s.ipos, 12 * (size_t)m.nv));
  mesh_free(&m), mesh_free(&s);
  o.normal = 1;
  o.levels = 2;
  o.step = p.step * 1e-7; /* coordinates beyond LIFT_MAX_COORD */
  CHECK(tc, rm_remesh(&p.field, &p.base, &o, &m, NULL, &err) == MESH_ERR_LIMIT);
  rm_freePreset(&p);
}

int main(void) {
  t_Counts tc = {0, 0};
  const char *names[2] = {"two-blobs", "five-blobs"};
  for (int i = 0; i < 2; i++) {
    for (int N = 1; N <= 4; N += 1 + (N == 2)) { /* finest 1, 2 and all 4 levels normal */
      testPreset(&tc, names[i], LIFT_TOPO_QUAD, 4, N);
      testPreset(&tc, names[i], LIFT_TOPO_TRI, 4, N);
    }
    testPreset(&tc, names[i], LIFT_TOPO_DUAL, 5, 1); /* the mean constraint needs fine levels (rm_normal.c) */
  }
  testErrors(&tc);
  return t_report("t_normal", &tc);
}
