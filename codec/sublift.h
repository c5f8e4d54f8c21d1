/* sublift.h -- the public API of the sublift codec: lossless compression of integer meshes with
 * subdivision connectivity by integer lifting wavelets and adaptive arithmetic coding.
 *
 * Stream layout (docs/FORMAT.md): header, base mesh, then one block per refinement level, coarse level
 * first, so a prefix of a stream decodes to a coarser mesh (see the progressive decoder below).
 *
 * Conventions
 *  - Return values: int, negative = error (SL_ERR_*), 0 = SL_OK, positive = informational (SL_AGAIN,
 *    SL_DONE). `if (rc < 0)` always means stop. sl_errorName(rc) gives a short English name.
 *  - Ownership: arrays passed in are caller-owned and never kept or freed by the library. Arrays the
 *    library allocates for you are released with sl_freeMesh().
 *  - No global state: every function is reentrant; distinct contexts may be used from distinct threads. A
 *    decoding context may run one thread of its own (sl_dParams.threads), joined by sl_freeDCtx.
 *  - Untrusted input: the decoders are safe on any input (truncated, corrupted, hostile): they return an
 *    error and never read or write out of bounds, and every count in a header is checked against
 *    sl_dParams.maxVertices before anything is allocated. A stream that passes all checks but was
 *    modified may still decode to a different mesh only if the modification also fixed its CRC-32s.
 *  - Coordinates: int32, |x| <= SL_MAX_COORD (2^24) per component.
 */
#ifndef SUBLIFT_H
#define SUBLIFT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SL_FORMAT_VERSION 6
#define SL_MAX_LEVELS 12
#define SL_MAX_COORD (1 << 24)

enum {
  SL_OK = 0,
  SL_AGAIN = 1,             /* progressive decoder: feed more bytes                              */
  SL_DONE = 2,              /* progressive decoder: the finest level has been returned            */
  SL_ERR_PARAM = -1,        /* invalid argument (NULL pointer, unknown scheme, bad option)       */
  SL_ERR_DST_SMALL = -2,    /* destination buffer too small                                      */
  SL_ERR_TRUNCATED = -3,    /* the stream ends before the frame does                             */
  SL_ERR_CORRUPT = -4,      /* a CRC, a reserved bit or a structural check failed                */
  SL_ERR_VERSION = -5,      /* not a sublift stream, or a newer format version                   */
  SL_ERR_LIMIT = -6,        /* counts beyond this decoder's limits (sl_dParams.maxVertices)      */
  SL_ERR_MEMORY = -7,       /* allocation failed                                                 */
  SL_ERR_TOPOLOGY = -8,     /* the mesh has no subdivision connectivity usable by the scheme     */
  SL_ERR_RANGE = -9,        /* a coordinate outside +-SL_MAX_COORD                               */
  SL_ERR_TRAILING = -10,    /* bytes after the end of the frame                                  */
  SL_ERR_INVALID_MESH = -11 /* the input mesh is not a valid oriented manifold                   */
};
const char *sl_errorName(int code);

/* Wavelet schemes (the numbers are the stream's scheme ids). */
typedef enum {
  SL_SCHEME_AUTO = 0,       /* encoder: choose per level by measured cost                        */
  SL_SCHEME_LINEAR = 1, SL_SCHEME_CUBIC = 2, SL_SCHEME_QUINTIC = 3, /* Bertram B-spline, quad      */
  SL_SCHEME_LOOP = 4,                                               /* triangles                   */
  SL_SCHEME_CATMULL_CLARK = 5,                                      /* quad                        */
  SL_SCHEME_DOO_SABIN = 6,                                          /* dual                        */
  SL_SCHEME_INTERP_QUAD = 7, SL_SCHEME_INTERP_TRI = 8,              /* predict-only interpolating  */
  SL_SCHEME_INTERP_DUAL = 9                                         /* average-interpolating, dual */
} sl_Scheme;
const char *sl_schemeName(int scheme);        /* "cubic", ...; NULL if unknown        */
int sl_schemeFromName(const char *name);      /* scheme id, SL_SCHEME_AUTO for "auto", <0 if unknown */
int sl_topologyOfScheme(int scheme);          /* SL_TOPO_* a scheme runs on; 0 for auto or unknown */

typedef enum { SL_TOPO_ANY = 0, SL_TOPO_QUAD = 1, SL_TOPO_TRI = 2, SL_TOPO_DUAL = 3 } sl_Topology;

/* A polygon mesh with integer coordinates. Faces in CSR form: face f has corners
 * faceIndex[faceStart[f] .. faceStart[f+1]-1]; faceStart has faceCount+1 entries. */
typedef struct {
  uint32_t vertexCount;
  int32_t *pos;             /* 3 * vertexCount, interleaved x y z                               */
  uint32_t faceCount;
  uint32_t *faceStart;      /* faceCount + 1                                                     */
  uint32_t *faceIndex;      /* faceStart[faceCount]                                              */
  int hasQuant;             /* when set, true position = origin + step * pos (carried verbatim)  */
  double origin[3], step;
} sl_Mesh;
void sl_freeMesh(sl_Mesh *m); /* frees the arrays of a mesh the library allocated; zeroes *m      */

/* ---- encoding ------------------------------------------------------------------------------------- */
typedef struct {
  int scheme;               /* SL_SCHEME_AUTO (default) or one scheme for every level           */
  int topology;             /* SL_TOPO_ANY (default): the detected topology with most levels    */
  int maxLevels;            /* at most this many levels (default SL_MAX_LEVELS)                 */
  int keepOrder;            /* store the vertex and face order: decode gives the input arrays   */
  int best;                 /* with SL_SCHEME_AUTO: try every scheme at every level (slower)    */
  int shear;                /* normal shear frames (FORMAT.md#normal-shear): SL_SHEAR_AUTO (default)
                               per level where they code smaller, in the smaller form; SL_SHEAR_OFF;
                               SL_SHEAR_ON on every coded level, in the smaller form; SL_SHEAR_RESIDUAL,
                               SL_SHEAR_DETAIL on every coded level, in that form                  */
} sl_cParams;
enum { SL_SHEAR_AUTO = 0, SL_SHEAR_OFF = 1, SL_SHEAR_ON = 2, SL_SHEAR_RESIDUAL = 3, SL_SHEAR_DETAIL = 4 };
/* The two forms of shear frames: the other axes sheared by the lead axis's residual, or by its detail. */
enum { SL_FORM_RESIDUAL = 1, SL_FORM_DETAIL = 2 };
void sl_defaultCParams(sl_cParams *p);

/* What the encoder did (optional output). */
typedef struct {
  int topology, levels;
  int scheme[SL_MAX_LEVELS];               /* scheme of step k (level k -> k+1)                 */
  uint32_t vertexCount[SL_MAX_LEVELS + 1];
  uint32_t faceCount[SL_MAX_LEVELS + 1];
  size_t headerBytes, baseBytes, orderBytes;
  size_t levelBytes[SL_MAX_LEVELS];        /* block k+1 (details of level k+1)                  */
  int levelShear[SL_MAX_LEVELS];           /* block k+1 is coded in normal shear frames: 0 no, else
                                              their form, SL_FORM_RESIDUAL or SL_FORM_DETAIL          */
  size_t totalBytes;
  double order0Bytes;                      /* order-0 entropy of all coefficients (one static histogram,
                                              the method of Bertram et al.), for comparison with the
                                              coded base and level blocks                              */
  double order0DetailBytes;                /* the same for the detail coefficients only (levels 1..L), for
                                              comparison with the level blocks                          */
} sl_encodeInfo;

/* Upper bound of the compressed size of m (any scheme, keepOrder included). */
size_t sl_compressBound(const sl_Mesh *m);
/* One shot into a caller buffer: SL_ERR_DST_SMALL if dstCap is too small (sl_compressBound is always
 * enough). Detects the subdivision hierarchy of m first (SL_ERR_TOPOLOGY if there is none). On any
 * error a one-line reason is written to why[0..whyCap) (why may be NULL). info may be NULL. */
int sl_compress(void *dst, size_t dstCap, size_t *dstSize, const sl_Mesh *m, const sl_cParams *p,
                sl_encodeInfo *info, char *why, size_t whyCap);
/* Same, into a buffer the library allocates (free it with free()). */
int sl_compressAlloc(void **dst, size_t *dstSize, const sl_Mesh *m, const sl_cParams *p,
                     sl_encodeInfo *info, char *why, size_t whyCap);

/* ---- decoding ------------------------------------------------------------------------------------- */
typedef struct {
  uint64_t maxVertices;     /* reject streams whose finest level exceeds this (default 2^26).
                               Decoding needs about 300 bytes per finest-level vertex, so this also
                               bounds what a hostile stream can make the decoder allocate: lower it
                               for untrusted input when the meshes you expect are smaller.         */
  int threads;              /* at most this many threads: 1 = only the calling thread; 2 or more = a
                               second thread works beside the caller: it builds the Loop levels'
                               update weights, and once those are done, on each predict-only level
                               coded in shear frames (interp-tri from 4096 detail slots, interp-quad
                               from 12288), computes the frames ahead of the range decoding and the
                               final positions behind it; <= 0 (default 0) = the same when this thread may run on
                               more than one CPU (the weights: when the Loop levels have 4096 edges
                               or more). The output is the same whatever the setting. Do not fork()
                               while a decoding context of the parent may still run its thread
                               (create contexts after the fork, or free them before).               */
} sl_dParams;
void sl_defaultDParams(sl_dParams *p);

typedef struct {
  uint32_t formatVersion, topology, levels, flags;
  int scheme[SL_MAX_LEVELS];
  uint32_t vertexCount[SL_MAX_LEVELS + 1];
  uint32_t faceCount[SL_MAX_LEVELS + 1];
  uint32_t cornerCount[SL_MAX_LEVELS + 1];  /* face index entries of each level                   */
  int hasQuant, keepOrder;
  double origin[3], step;
  size_t headerSize;
} sl_frameInfo;
/* Parse the header only: SL_OK, SL_AGAIN if n is too short to hold it, or an error. */
int sl_getFrameInfo(sl_frameInfo *fi, const void *src, size_t n);

/* One shot. The library allocates out's arrays (release with sl_freeMesh). The whole frame must be
 * src[0..n) exactly: trailing bytes are SL_ERR_TRAILING. dp may be NULL (defaults). */
int sl_decompress(sl_Mesh *out, const void *src, size_t n, const sl_dParams *dp);

/* A decoding context: the state of one stream at a time (the progressive decoder below), reusable. */
typedef struct sl_DCtx_s sl_DCtx;

/* Caller-owned arrays for the decoded mesh, capacities in elements. A stream's finest level L needs
 * posCap >= 3 * vertexCount[L], faceStartCap >= faceCount[L] + 1, faceIndexCap >= cornerCount[L]
 * (sl_getFrameInfo's counts, L = levels; sl_buffersFor gives them). */
typedef struct {
  int32_t *pos;
  size_t posCap;
  uint32_t *faceStart;
  size_t faceStartCap;
  uint32_t *faceIndex;
  size_t faceIndexCap;
} sl_Buffers;
/* The capacities fi's stream needs (the pointers NULL): allocate each array with its *Cap elements. fi must come
 * from an sl_getFrameInfo that returned SL_OK (else, for levels beyond SL_MAX_LEVELS, all capacities are 0). A
 * header that parses promises at most 3 faces and 8 corners per finest vertex when levels > 0, so the arrays
 * take at most about 56 bytes per vertex it promises (a base-only stream, levels = 0, may promise up to 2^28
 * faces and 2^29 + 64 corners whatever its vertex count: the default limit's). Check the counts against what
 * you accept before allocating for an untrusted stream. */
sl_Buffers sl_buffersFor(const sl_frameInfo *fi);
/* One shot with a context kept from stream to stream (sl_createDCtx; its dParams apply): the context keeps its
 * large arrays for the next stream, so decoding many streams in a row does not have the kernel map and zero
 * their pages again each time (bench/README.md, "Decoding context reuse"). dst NULL: the library allocates out's
 * arrays, as sl_decompress (release with sl_freeMesh); else out's arrays are dst's (never sl_freeMesh them).
 * When the header parses, dst is checked before anything is decoded: SL_ERR_PARAM if a pointer is NULL,
 * SL_ERR_DST_SMALL if an array is too short for the header's counts (a header that does not parse gives the
 * error sl_decompress gives). On any error out is zeroed and dst's contents are unspecified. The context is reset
 * first (sl_resetDCtx). Memory: after the call the context still holds the stream's working set (about the
 * 300 bytes per finest vertex of sl_dParams.maxVertices' note), and the next stream's reset frees what that
 * stream did not reuse; only sl_freeDCtx gives all of it back. */
int sl_decompressDCtx(sl_DCtx *d, sl_Mesh *out, const sl_Buffers *dst, const void *src, size_t n);
/* Typical loop over many streams, into arrays the caller keeps:
 *
 *   sl_DCtx *d = sl_createDCtx(NULL);
 *   for each stream (src, n):
 *     sl_frameInfo fi;
 *     if (sl_getFrameInfo(&fi, src, n) != SL_OK) continue;
 *     sl_Buffers need = sl_buffersFor(&fi);           // grow the caller's arrays to these capacities
 *     sl_Buffers dst = {pos, posCap, fs, fsCap, fx, fxCap};
 *     sl_Mesh m;
 *     if (sl_decompressDCtx(d, &m, &dst, src, n) == SL_OK) use(&m);   // m's arrays are pos, fs, fx
 *   sl_freeDCtx(d);
 */

/* ---- progressive decoding ------------------------------------------------------------------------
 * Feed bytes as they arrive; each time a level's block is complete, sl_nextLevel returns that level's
 * mesh. A context takes one stream; sl_resetDCtx readies it for the next. Typical loop:
 *
 *   sl_DCtx *d = sl_createDCtx(NULL);
 *   while ((n = read(sock, buf, sizeof buf)) > 0) {
 *     if ((rc = sl_feed(d, buf, n)) < 0) break;
 *     while ((rc = sl_nextLevel(d, &lvl)) == SL_OK) show(&lvl);   // coarse first
 *     if (rc == SL_DONE || rc < 0) break;                          // rc == SL_AGAIN: read more
 *   }
 *   sl_freeDCtx(d);
 */
typedef struct {
  int level, levels;        /* this level, and the stream's finest level                        */
  uint32_t vertexCount, faceCount;
  const double *preview;    /* 3*vertexCount true-scale positions (docs/SCHEMES.md 0.5)         */
  const int32_t *pos;       /* level == levels: the exact decoded coordinates; else NULL         */
  const uint32_t *faceStart, *faceIndex; /* faces of this level (hierarchy order)               */
} sl_Level;               /* all pointers are owned by the context, valid until the next call  */

sl_DCtx *sl_createDCtx(const sl_dParams *dp);   /* NULL on allocation failure; dp may be NULL   */
void sl_freeDCtx(sl_DCtx *d);                   /* accepts NULL                                  */
/* Back to the state of a new context (same dParams; its threads joined), for the next stream, keeping the large
 * arrays of the previous one for reuse; the pointers of its sl_Level results become invalid. Accepts NULL. */
void sl_resetDCtx(sl_DCtx *d);
int sl_feed(sl_DCtx *d, const void *data, size_t size);  /* copies; <0 on error (sticky)          */
/* SL_OK: *out holds the next level (levels 0..L in order, the finest in hierarchy vertex order);
 * SL_AGAIN: feed more; SL_DONE: the frame is complete (after the vertex-order block, if any). */
int sl_nextLevel(sl_DCtx *d, sl_Level *out);
/* Call after the last byte: SL_OK if the frame was complete and nothing trailed it. */
int sl_endOfInput(sl_DCtx *d);

#ifdef __cplusplus
}
#endif
#endif
