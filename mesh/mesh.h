/* mesh.h -- polygon meshes, file I/O, validation, refinement hierarchies, subdivision-connectivity
 * detection. Depends on lift/lift.h (for the lift_Level table type) and libc only.
 *
 * Errors: functions return 0 on success or a negative MESH_ERR_* code, and write a one-line
 * human-readable reason into the caller's mesh_Err (never to stderr). No global state.
 * Ownership: a mesh_Mesh owns its arrays; release with mesh_free(). */
#ifndef MESH_H
#define MESH_H

#include <stddef.h>
#include <stdint.h>
#include "lift.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
  MESH_OK = 0,
  MESH_ERR_IO = -1,       /* cannot open / read / write                        */
  MESH_ERR_FORMAT = -2,   /* malformed or truncated file, unsupported variant  */
  MESH_ERR_INVALID = -3,  /* mesh-level validation failed (indices, manifold)  */
  MESH_ERR_MEMORY = -4,
  MESH_ERR_LIMIT = -5,    /* counts or coordinates beyond supported limits     */
  MESH_ERR_PARAM = -6,
  MESH_ERR_NOSTRUCT = -7  /* no subdivision connectivity (of the requested kind) */
};

typedef struct { char msg[256]; } mesh_Err;

/* Limits (checked before allocating). */
#define MESH_MAX_VERTICES (1u << 28)
#define MESH_MAX_FACE_DEGREE 64u

typedef struct {
  uint32_t nv, nf;
  int32_t *ipos;       /* 3*nv integer coordinates, or NULL when the mesh holds floats      */
  double *fpos;        /* 3*nv float coordinates, or NULL when the mesh holds integers      */
  uint32_t *faceStart; /* nf+1 offsets into faceIdx                                          */
  uint32_t *faceIdx;   /* polygon corner lists, faceStart[nf] entries                        */
  /* quantization: when hasQuant, true position = origin + step * ipos */
  int hasQuant;
  double origin[3], step;
} mesh_Mesh;

void mesh_free(mesh_Mesh *m);          /* frees arrays and zeroes *m; accepts a zeroed mesh */

#ifdef __cplusplus
}
#endif
#endif
