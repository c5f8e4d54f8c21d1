/* mesh_gltf.h -- glTF 2.0 meshes (.gltf with its buffers, or binary .glb) in and out, through Debian's
 * libtinygltf. C++ inside (mesh_gltf.cpp), C outside; built into libslgltf.a only when tiny_gltf.h is installed
 * (the Makefile then defines SL_HAVE_GLTF for the CLI). Same conventions as mesh.h: 0 or a negative MESH_ERR_*
 * with a one-line reason in err, *m zeroed on failure, no global state.
 *
 * Reading: every primitive of every mesh, in file order, as one mesh: primitives that share a POSITION accessor
 * share its vertices, the others' vertices are numbered after the earlier ones'. Triangle primitives only (mode
 * 4; strips, fans, lines and points are refused), POSITION as float VEC3, indices unsigned byte/short/int or
 * none. Node transforms are not applied: the mesh is what the buffers hold. Positions that are all integers
 * within +-2^24 become an integer mesh; a single-mesh file this writer made also gives back its quantization
 * (see below). Untrusted files: every accessor is checked against its buffer view and buffer before it is read;
 * the vertices and corners read may not outnumber the buffers' bytes (no file makes the reader allocate much
 * more than its size); counts are capped by MESH_MAX_VERTICES / MESH_MAX_FACES; a .gltf's buffer files must be
 * regular files inside its directory (at most 1 GB); images are not decoded. Messages start with "glTF:".
 *
 * Writing (.glb binary if the name ends in .glb, else .gltf text with the buffer embedded): one mesh with one
 * triangle primitive; polygons are split into fans from corner 0 (glTF has no polygons, so quad hierarchies read
 * back as triangles). An integer mesh stores its integers as float32 (exact up to 2^24, which covers every
 * coordinate the codec accepts); if it has a quantization, the node's translation and uniform scale are origin
 * and step, so viewers show true positions, and the mesh's extras carry {"sublift": {"origin": [x, y, z],
 * "step": s}} for an exact read-back. A float mesh is stored as float32 (rounded; beyond float32: MESH_ERR_LIMIT).
 */
#ifndef MESH_GLTF_H
#define MESH_GLTF_H

#include "mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

int mesh_readGltf(mesh_Mesh *m, const char *path, mesh_Err *err);
/* The same from memory (binary if it starts with "glTF", else JSON); a .gltf's relative buffer URIs are files
 * under baseDir (NULL: the current directory), data: URIs are decoded. */
int mesh_readGltfMem(mesh_Mesh *m, const void *buf, size_t n, const char *baseDir, mesh_Err *err);
int mesh_writeGltf(const mesh_Mesh *m, const char *path, mesh_Err *err);

#ifdef __cplusplus
}
#endif
#endif
