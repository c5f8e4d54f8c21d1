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
/* Write a formatted one-line reason into err (may be NULL) and return code: `return mesh_fail(err, ...)`. */
int mesh_fail(mesh_Err *err, int code, const char *fmt, ...)
#if defined(__GNUC__)
  __attribute__((format(printf, 3, 4)))
#endif
  ;

/* ---- file I/O (mesh_io.c) -------------------------------------------------------------------------
 * Readers take OBJ, PLY (ascii, binary little/big endian) and OFF. Integer PLY coordinates are kept
 * exactly (ipos; values outside int32 fail with MESH_ERR_LIMIT); float input whose values are all
 * integers within int32 also becomes an integer mesh; other float input stays in fpos (quantize with
 * mesh_quantize). The PLY comment "comment sublift quant origin X Y Z step S" restores hasQuant.
 * Readers check structure only (counts, truncation, syntax, limits); call mesh_validate for
 * index range, degeneracy, manifoldness and orientation. Header counts are checked against the
 * data size and the limits below before anything is allocated. */
typedef enum { MESH_FMT_AUTO = 0, MESH_FMT_OBJ = 1, MESH_FMT_PLY = 2, MESH_FMT_OFF = 3 } mesh_Format;

#define MESH_MAX_FACES (1u << 28)
#define MESH_MAX_CORNERS (1u << 30)

/* Format from the file name's extension (case-insensitive .obj .ply .off), MESH_FMT_AUTO if unknown. */
mesh_Format mesh_formatFromPath(const char *path);
/* Format from content: "ply" or [ST][C][N]OFF magic; otherwise OBJ. */
mesh_Format mesh_sniffFormat(const void *buf, size_t n);
/* Read a whole file. fmt MESH_FMT_AUTO: PLY/OFF magic if present, else the extension, else OBJ.
 * *m must be zeroed or freed; on failure *m is left zeroed. */
int mesh_read(mesh_Mesh *m, const char *path, mesh_Format fmt, mesh_Err *err);
/* Same from memory (fmt MESH_FMT_AUTO: sniff). buf need not be NUL-terminated. */
int mesh_readMem(mesh_Mesh *m, const void *buf, size_t n, mesh_Format fmt, mesh_Err *err);

typedef enum { MESH_PLY_BINARY_LE = 0, MESH_PLY_ASCII = 1, MESH_PLY_BINARY_BE = 2 } mesh_PlyEncoding;
typedef struct {
  mesh_Format fmt;          /* MESH_FMT_AUTO: by extension (mesh_write only), PLY if unknown           */
  mesh_PlyEncoding ply;     /* PLY encoding (default 0: binary little endian)                         */
  int asFloat;              /* write an integer mesh as floats: origin + step * i when hasQuant, else i */
} mesh_WriteOpts;
/* PLY writes int32 xyz for integer meshes (plus the quant comment when hasQuant), float64 for float
 * meshes or asFloat; faces as "list uchar int". Text formats print floats with %.17g, so every round
 * trip is exact. opt may be NULL (defaults). */
int mesh_write(const mesh_Mesh *m, const char *path, const mesh_WriteOpts *opt, mesh_Err *err);
/* Same into a malloc'ed buffer (*buf, *n); the caller frees *buf. */
int mesh_writeMem(const mesh_Mesh *m, const mesh_WriteOpts *opt, void **buf, size_t *n, mesh_Err *err);

/* Quantize a float mesh to integers. bits in 1..24: step = largest bbox extent / (2^bits - 1), origin =
 * bbox min, so values land in [0, 2^bits - 1]. bits == 0 and step > 0: fixed step with origin 0 (an
 * absolute grid, shared by every mesh quantized with the same step); values must fit LIFT_MAX_COORD
 * (MESH_ERR_LIMIT). i = round((x - origin) / step), so |origin + step*i - x| <= step/2 (up to double
 * rounding). Sets hasQuant/origin/step, replaces fpos by ipos. An integer mesh is left unchanged
 * (MESH_OK) when bits == 0 and step == 0; otherwise quantizing an integer mesh is MESH_ERR_PARAM. */
int mesh_quantize(mesh_Mesh *m, int bits, double step, mesh_Err *err);

/* Deep copy (dst must be zeroed or freed). */
int mesh_copy(mesh_Mesh *dst, const mesh_Mesh *src, mesh_Err *err);

/* ---- validation and statistics (mesh_check.c) ------------------------------------------------------ */
#define MESH_ALLOW_UNREFERENCED 1u  /* mesh_validate flag: vertices used by no face are not an error    */
/* Checks, in this order, reporting the first offending face/vertex in err:
 * corner index out of range, faces with < 3 corners or > MESH_MAX_FACE_DEGREE, repeated corners in a
 * face, edges used by > 2 faces, edges used twice in the same direction (inconsistent orientation),
 * vertices whose faces form more than one fan, unreferenced vertices (unless flagged).
 * MESH_OK or MESH_ERR_INVALID. */
int mesh_validate(const mesh_Mesh *m, unsigned flags, mesh_Err *err);

#define MESH_STATS_MAX_VALENCE 32   /* valence histogram: bin MESH_STATS_MAX_VALENCE counts >= that */
typedef struct {
  uint32_t nv, nf;
  uint64_t ne;                /* distinct undirected edges                                          */
  uint64_t corners;           /* faceStart[nf]                                                      */
  uint32_t degreeHist[MESH_MAX_FACE_DEGREE + 1]; /* faces by corner count                          */
  uint32_t valenceHist[MESH_STATS_MAX_VALENCE + 1]; /* referenced vertices by edge count           */
  uint32_t minValence, maxValence;
  uint32_t unreferenced;      /* vertices used by no face                                           */
  uint64_t boundaryEdges;     /* edges with one face                                                */
  uint32_t boundaryLoops;     /* valid only when manifold                                           */
  uint32_t components;        /* connected components of the faces (isolated vertices not counted) */
  uint32_t closedComponents;
  int64_t euler;              /* V - E + F over referenced vertices                                 */
  int64_t genus;              /* sum over components of (2 - chi - boundary loops) / 2; -1 unless manifold */
  int manifold;               /* 1 if mesh_validate(m, MESH_ALLOW_UNREFERENCED) passed               */
  char why[256];              /* its message otherwise                                              */
  int isInteger;              /* ipos != NULL                                                       */
  double bboxMin[3], bboxMax[3]; /* in file units (integer coordinates as they are); 0 if nv == 0   */
  int32_t imin[3], imax[3];   /* integer range (isInteger only)                                     */
} mesh_Stats;
/* Statistics of any mesh whose corner indices are in range (MESH_ERR_INVALID otherwise). Works on
 * non-manifold meshes too (boundaryLoops, genus are then not computed). */
int mesh_stats(mesh_Stats *s, const mesh_Mesh *m, mesh_Err *err);

#ifdef __cplusplus
}
#endif
#endif
