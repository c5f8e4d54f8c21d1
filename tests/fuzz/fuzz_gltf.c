/* fuzz_gltf.c -- libFuzzer target: the glTF reader (mesh_readGltfMem, mesh/mesh_gltf.h) on arbitrary bytes, as
 * binary .glb when they start with "glTF", else as .gltf JSON; external buffer files are never found (the base
 * directory does not exist). Built only with libtinygltf (the Makefile links it as C++).
 * Properties: no crash, leak, UB or hang; no single allocation beyond 64 bytes per input byte (+1 MB); a mesh
 * that reads is sound: triangles only, every index below the vertex count, integers or floats (not both), finite
 * floats, integers within +-2^24, a quantization only on integers and with a positive finite step; a failure
 * has a message. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "fuzz_util.h"
#include "mesh_gltf.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  mesh_Mesh m;
  mesh_Err err;
  err.msg[0] = 0;
  const int watch = fz_allocBegin();
  const int rc = mesh_readGltfMem(&m, data, size, "/nonexistent/sublift-fuzz", &err);
  const size_t peak = fz_allocEnd();
  if (watch) FZ_REQUIRE(peak <= 64 * size + (1u << 20), "largest allocation %zu for %zu input bytes", peak, size);
  if (rc != MESH_OK) {
    FZ_REQUIRE(rc == MESH_ERR_FORMAT || rc == MESH_ERR_INVALID || rc == MESH_ERR_LIMIT || rc == MESH_ERR_MEMORY,
               "returned %d", rc);
    FZ_REQUIRE(err.msg[0] != 0 && !strncmp(err.msg, "glTF: ", 6), "message '%s'", err.msg);
    FZ_REQUIRE(!m.ipos && !m.fpos && !m.faceStart && !m.faceIdx && !m.nv && !m.nf, "failure left a mesh");
    return 0;
  }
  FZ_REQUIRE(m.nv > 0 && m.nf > 0 && m.faceStart && m.faceIdx && !m.ipos != !m.fpos, "mesh shape");
  for (uint32_t f = 0; f <= m.nf; f++) FZ_REQUIRE(m.faceStart[f] == 3 * f, "face %u not a triangle", f);
  for (uint32_t k = 0; k < 3 * m.nf; k++) FZ_REQUIRE(m.faceIdx[k] < m.nv, "index %u of %u", m.faceIdx[k], m.nv);
  for (size_t i = 0; i < 3 * (size_t)m.nv; i++) {
    if (m.ipos) FZ_REQUIRE(m.ipos[i] >= -(1 << 24) && m.ipos[i] <= (1 << 24), "integer %d", m.ipos[i]);
    else FZ_REQUIRE(isfinite(m.fpos[i]), "float not finite");
  }
  if (m.hasQuant) FZ_REQUIRE(m.ipos && isfinite(m.step) && m.step > 0, "quantization");
  mesh_free(&m);
  return 0;
}
