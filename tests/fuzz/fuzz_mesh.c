/* fuzz_mesh.c -- libFuzzer target: the mesh readers, validation, statistics and detection on arbitrary
 * bytes. Input: byte 0 = options (bits 0-1 reader format auto/obj/ply/off, bit 2 allow unreferenced
 * vertices, bits 3-4 detection topology any/quad/tri/dual, bits 5-6 writer format for the round trip
 * PLY binary/PLY ascii/OBJ/OFF), the rest is the file.
 * Properties: no crash, leak, UB or hang; no single allocation beyond 64 bytes per input byte (+1 MB); a
 * read mesh is structurally sound; a valid mesh writes and reads back identically; detection results are
 * permutations that map the input exactly onto the hierarchy rebuilt from the detected base; an integer
 * mesh the encoder accepts decodes back to identical arrays (keep-order). */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "fuzz_util.h"
#include "mesh_hier.h"
#include "sublift.h"

#define FZM_MAX_WORK 20000u /* detection and encoding only for meshes up to this many vertices/faces */

static int fzm_sameDouble(double a, double b) { return (isnan(a) && isnan(b)) || !memcmp(&a, &b, sizeof a); }

static void fzm_roundTrip(const mesh_Mesh *m, int wfmt) {
  static const mesh_Format fmts[4] = {MESH_FMT_PLY, MESH_FMT_PLY, MESH_FMT_OBJ, MESH_FMT_OFF};
  mesh_WriteOpts o;
  memset(&o, 0, sizeof o);
  o.fmt = fmts[wfmt];
  o.ply = wfmt == 1 ? MESH_PLY_ASCII : MESH_PLY_BINARY_LE;
  void *buf = NULL;
  size_t n = 0;
  mesh_Err err;
  int rc = mesh_writeMem(m, &o, &buf, &n, &err);
  FZ_REQUIRE(rc == MESH_OK, "write: %s", err.msg);
  mesh_Mesh r;
  memset(&r, 0, sizeof r);
  rc = mesh_readMem(&r, buf, n, o.fmt, &err);
  FZ_REQUIRE(rc == MESH_OK, "read back (format %d): %s", wfmt, err.msg);
  FZ_REQUIRE(r.nv == m->nv && r.nf == m->nf && !memcmp(r.faceStart, m->faceStart, 4 * ((size_t)m->nf + 1)) &&
                 !memcmp(r.faceIdx, m->faceIdx, 4 * (size_t)m->faceStart[m->nf]),
             "connectivity differs after a write/read round trip (format %d)", wfmt);
  FZ_REQUIRE(!r.ipos == !m->ipos && r.hasQuant == m->hasQuant, "coordinate kind differs (format %d)", wfmt);
  for (size_t i = 0; i < 3 * (size_t)m->nv; i++)
    FZ_REQUIRE(m->ipos ? r.ipos[i] == m->ipos[i] : fzm_sameDouble(r.fpos[i], m->fpos[i]),
               "coordinate %zu differs (format %d)", i, wfmt);
  if (m->hasQuant)
    for (int c = 0; c < 4; c++)
      FZ_REQUIRE(fzm_sameDouble(c < 3 ? r.origin[c] : r.step, c < 3 ? m->origin[c] : m->step), "quantization");
  mesh_free(&r);
  free(buf);
}

/* The detection contract: rebuild the hierarchy from the base; every input face is its fine face. */
static void fzm_detect(const mesh_Mesh *m, int topo) {
  mesh_Detect d;
  mesh_Err err;
  memset(&d, 0, sizeof d);
  int rc = mesh_detect(&d, m, topo, 4, &err);
  FZ_REQUIRE(rc == MESH_OK, "detect failed on a valid mesh: %s", err.msg);
  FZ_REQUIRE(d.levels >= 0 && d.levels <= 4 && d.baseNv > 0 && d.baseNv <= m->nv, "levels %d base %u", d.levels,
             d.baseNv);
  FZ_REQUIRE(fz_facesOk(d.baseNv, d.baseNf, d.baseFaceStart, d.baseFaceIdx), "base faces malformed");
  mesh_Hier h;
  rc = mesh_buildHier(&h, d.topo, d.levels, d.baseNv, d.baseNf, d.baseFaceStart, d.baseFaceIdx, 0, &err);
  FZ_REQUIRE(rc == MESH_OK, "detected base does not build: %s", err.msg);
  const lift_Csr *f = mesh_hierFaces(&h, d.levels);
  FZ_REQUIRE(h.nVerts[d.levels] == m->nv && f->rows == m->nf, "hierarchy has %u/%u, mesh %u/%u",
             h.nVerts[d.levels], f->rows, m->nv, m->nf);
  uint8_t *seen = calloc((size_t)(m->nv > m->nf ? m->nv : m->nf) + 1, 1);
  FZ_REQUIRE(seen != NULL, "calloc");
  for (uint32_t i = 0; i < m->nv; i++) {
    FZ_REQUIRE(d.vertSlot[i] < m->nv && !seen[d.vertSlot[i]], "vertSlot is not a permutation");
    seen[d.vertSlot[i]] = 1;
  }
  memset(seen, 0, (size_t)(m->nv > m->nf ? m->nv : m->nf));
  for (uint32_t j = 0; j < m->nf; j++) {
    uint32_t g = d.faceSlot[j];
    FZ_REQUIRE(g < m->nf && !seen[g], "faceSlot is not a permutation");
    seen[g] = 1;
    uint32_t deg = m->faceStart[j + 1] - m->faceStart[j];
    FZ_REQUIRE(f->start[g + 1] - f->start[g] == deg && d.faceRot[j] < deg, "face %u degree/rotation", j);
    for (uint32_t t = 0; t < deg; t++)
      FZ_REQUIRE(d.vertSlot[m->faceIdx[m->faceStart[j] + t]] == f->idx[f->start[g] + (d.faceRot[j] + t) % deg],
                 "face %u corner %u does not map onto the hierarchy", j, t);
  }
  free(seen);
  mesh_freeHier(&h);
  mesh_freeDetect(&d);
}

/* Any integer mesh: an invalid one is refused (never a crash); a valid one the encoder accepts round trips. */
static void fzm_encode(const mesh_Mesh *m, int valid) {
  sl_Mesh s;
  memset(&s, 0, sizeof s);
  s.vertexCount = m->nv;
  s.pos = m->ipos;
  s.faceCount = m->nf;
  s.faceStart = m->faceStart;
  s.faceIndex = m->faceIdx;
  sl_cParams p;
  sl_defaultCParams(&p);
  p.keepOrder = 1;
  p.maxLevels = 4;
  void *buf = NULL;
  size_t n = 0;
  char why[256] = "";
  int rc = sl_compressAlloc(&buf, &n, &s, &p, NULL, why, sizeof why);
  int inRange = 1;
  for (size_t i = 0; i < 3 * (size_t)m->nv; i++) inRange &= m->ipos[i] <= SL_MAX_COORD && m->ipos[i] >= -SL_MAX_COORD;
  if (!valid || !inRange || !m->nv || !m->nf)
    FZ_REQUIRE(rc == SL_ERR_INVALID_MESH || rc == SL_ERR_RANGE || rc == SL_ERR_PARAM,
               "encode of an invalid or out-of-range mesh: %s (%s)", sl_errorName(rc), why);
  else
    FZ_REQUIRE(rc == SL_OK || rc == SL_ERR_TOPOLOGY || rc == SL_ERR_RANGE, "encode: %s (%s)", sl_errorName(rc), why);
  if (rc == SL_OK) {
    sl_Mesh d;
    rc = sl_decompress(&d, buf, n, NULL);
    FZ_REQUIRE(rc == SL_OK, "decode: %s", sl_errorName(rc));
    FZ_REQUIRE(d.vertexCount == m->nv && d.faceCount == m->nf && !memcmp(d.pos, m->ipos, 12 * (size_t)m->nv) &&
                   !memcmp(d.faceStart, m->faceStart, 4 * ((size_t)m->nf + 1)) &&
                   !memcmp(d.faceIndex, m->faceIdx, 4 * (size_t)m->faceStart[m->nf]),
               "decoded mesh differs from the input");
    sl_freeMesh(&d);
  }
  free(buf);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  static const mesh_Format rfmt[4] = {MESH_FMT_AUTO, MESH_FMT_OBJ, MESH_FMT_PLY, MESH_FMT_OFF};
  int opt = data[0];
  const uint8_t *s = data + 1;
  size_t n = size - 1;
  mesh_Mesh m;
  mesh_Err err;
  memset(&m, 0, sizeof m);
  int watch = fz_allocBegin();
  int rc = mesh_readMem(&m, s, n, rfmt[opt & 3], &err);
  size_t peak = fz_allocEnd();
  if (watch) FZ_REQUIRE(peak <= 64 * n + (1u << 20), "reading %zu bytes allocated %zu bytes", n, peak);
  FZ_REQUIRE(rc <= 0 && rc >= MESH_ERR_NOSTRUCT, "read returned %d", rc);
  if (rc != MESH_OK) {
    FZ_REQUIRE(m.nv == 0 && m.nf == 0 && !m.ipos && !m.fpos && !m.faceStart && !m.faceIdx, "failed read left data");
    FZ_REQUIRE(memchr(err.msg, 0, sizeof err.msg) && err.msg[0], "error without a message");
    return 0;
  }
  FZ_REQUIRE(m.nv == 0 || !m.ipos != !m.fpos, "exactly one coordinate array");
  FZ_REQUIRE(m.faceStart && m.faceStart[0] == 0, "faceStart");
  for (uint32_t j = 0; j < m.nf; j++) FZ_REQUIRE(m.faceStart[j + 1] >= m.faceStart[j], "faceStart decreases");
  mesh_Stats st;
  int rs = mesh_stats(&st, &m, &err);
  int rv = mesh_validate(&m, opt & 4 ? MESH_ALLOW_UNREFERENCED : 0, &err);
  FZ_REQUIRE(rv == MESH_OK || rv == MESH_ERR_INVALID, "validate returned %d", rv);
  if (rv == MESH_OK) {
    FZ_REQUIRE(rs == MESH_OK && st.nv == m.nv && st.nf == m.nf && st.manifold, "stats of a valid mesh");
    fzm_roundTrip(&m, (opt >> 5) & 3);
    if (!(opt & 4) && m.nv <= FZM_MAX_WORK && m.nf <= FZM_MAX_WORK && m.nf > 0) fzm_detect(&m, (opt >> 3) & 3);
  }
  if (m.ipos && m.nv <= FZM_MAX_WORK && m.nf <= FZM_MAX_WORK) {
    int valid = rv == MESH_OK && (!(opt & 4) || mesh_validate(&m, 0, &err) == MESH_OK);
    fzm_encode(&m, valid);
  }
  mesh_free(&m);
  return 0;
}
