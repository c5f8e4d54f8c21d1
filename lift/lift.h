/* lift.h -- integer-to-integer lifting wavelet transforms over subdivision hierarchies.
 *
 * lift/ depends on nothing but libc. It defines the flat neighbour tables of one refinement step
 * (lift_Level, filled by mesh/mesh_hier.c) and the kernels that walk them.
 *
 * Conventions shared by every scheme (see docs/FORMAT.md, "Hierarchy numbering"):
 *  - Levels run from 0 (base mesh) to L (finest). lift_Level k describes the step level k -> k+1.
 *  - Slot numbering of level k+1 (the "fine" level of step k):
 *      quad (Catmull-Clark topology): [0,nv) old vertices (type v), [nv,nv+ne) edge points (type e),
 *                                     [nv+ne, nv+ne+nf) face points (type f);
 *      tri  (Loop 1-to-4 split):      [0,nv) old vertices, [nv,nv+ne) edge points;
 *      dual (Doo-Sabin):              one slot per (vertex, face) corner; the designated corner of coarse
 *                                     vertex v has slot v, so coarse levels are again a prefix.
 *    Hence level k's vertices are a prefix of level k+1's for all three topologies.
 *  - Every table holds slot indices of the fine level (so kernels index the coordinate array directly),
 *    except where a comment says "coarse face index".
 *  - Coordinates are interleaved int32 xyz: slot i is xyz[3*i .. 3*i+2].
 *  - LIFT_NONE marks a missing neighbour (the second face of a boundary edge, a boundary edge's wing).
 */
#ifndef LIFT_H
#define LIFT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define LIFT_NONE UINT32_MAX

typedef enum { LIFT_TOPO_QUAD = 1, LIFT_TOPO_TRI = 2, LIFT_TOPO_DUAL = 3 } lift_Topology;

/* Compressed sparse rows: row r is idx[start[r] .. start[r+1]-1]. */
struct lift_Pool; /* lift_mem.c: large freed blocks kept for reuse ("Memory" below) */

typedef struct {
  uint32_t rows;
  const uint32_t *start; /* rows + 1 entries, start[0] == 0 */
  const uint32_t *idx;   /* start[rows] entries */
} lift_Csr;

/* One refinement step, coarse level k (nv vertices, ne edges, nf faces) -> fine level k+1 (nFine slots).
 * Rings around a vertex are in rotation order, consistent with face orientation (counter-clockwise seen
 * from the side the faces' normals point to); for a boundary vertex the ring starts at a boundary edge
 * and walks through the faces, ending at the other boundary edge. */
typedef struct {
  lift_Topology topo;
  uint32_t nv, ne, nf; /* coarse counts */
  uint32_t nFine;      /* fine slot count (vertices of level k+1) */

  /* quad and tri ---------------------------------------------------------------------------------- */
  const uint32_t *edgeVerts; /* 2*ne: endpoints (slots < nv); edge point of edge e is slot nv+e     */
  const uint32_t *edgeFaces; /* 2*ne, quad: face-point slots of the 1..2 adjacent faces, LIFT_NONE  */
  const uint32_t *edgeWings; /* 2*ne, tri: opposite vertex of the triangle left/right of the edge,
                                LIFT_NONE on a boundary                                             */
  lift_Csr faceVerts;        /* nf rows: corners in face order (slots < nv)                         */
  lift_Csr faceEdges;        /* nf rows: edge-point slots, entry j = edge (corner j, corner j+1)    */
  lift_Csr vertEdges;        /* nv rows: edge-point slots of incident edges, in ring order          */
  lift_Csr vertVerts;        /* nv rows: the other endpoint of vertEdges entry j, same order        */
  lift_Csr vertFaces;        /* nv rows: quad: face-point slots; tri: coarse face indices; in ring
                                order (face j lies between ring edges j and j+1)                    */
  const uint8_t *vertBoundary; /* nv: 1 if the vertex lies on a boundary                            */

  /* dual (Doo-Sabin) ------------------------------------------------------------------------------ */
  lift_Csr faceCorners;      /* nf rows: fine slot of each corner of coarse face f, in face order
                                (corner j belongs to coarse vertex faceVerts[f][j])                 */
  lift_Csr vertCorners;      /* nv rows: fine slots of v's corners in ring (face) order; the first
                                entry is the designated corner, slot v                              */

  /* the refined mesh, all topologies --------------------------------------------------------------- */
  lift_Csr fineFaces;        /* faces of level k+1 as slot lists                                    */
} lift_Level;

/* ---- schemes ----------------------------------------------------------------------------------- */
typedef enum {
  LIFT_LINEAR = 1,         /* Bertram linear B-spline wavelet, quad topology                         */
  LIFT_CUBIC = 2,          /* Bertram cubic (six-step integer form, last s-lift halved), quad        */
  LIFT_QUINTIC = 3,        /* Bertram quintic (last s-lift divided by four), quad                    */
  LIFT_LOOP = 4,           /* Loop wavelets with update and scale tracking, tri                      */
  LIFT_CATMULL_CLARK = 5,  /* Catmull-Clark wavelets (F-E-V factorization, scale tracking), quad     */
  LIFT_DOO_SABIN = 6,      /* Doo-Sabin wavelets (LDL^T face lifts + V-face ladder), dual            */
  LIFT_INTERP_QUAD = 7,    /* predict-only interpolating (Kobbelt-style 4-point / tensor), quad      */
  LIFT_INTERP_TRI = 8,     /* predict-only interpolating (modified butterfly), tri                   */
  LIFT_INTERP_DUAL = 9,    /* average-interpolating (corner means + predicted differences), dual     */
  LIFT_SCHEME_COUNT = 10
} lift_Scheme;

enum { LIFT_OK = 0, LIFT_ERR_PARAM = -1, LIFT_ERR_MEMORY = -2, LIFT_ERR_RANGE = -3, LIFT_ERR_TOPOLOGY = -4,
       LIFT_BUSY = 1 /* lift_planFinish: another thread is completing the step */ };

/* Supported input coordinate range: |x| <= LIFT_MAX_COORD. Larger input is rejected (LIFT_ERR_RANGE)
 * so that no intermediate overflows int32 storage or int64 accumulators. */
#define LIFT_MAX_COORD (1 << 24)

const char *lift_schemeName(lift_Scheme s);      /* "cubic", ...; NULL for an unknown id              */
int lift_schemeTopology(lift_Scheme s);          /* LIFT_TOPO_* the scheme runs on, 0 if unknown      */

/* A plan holds everything that depends on connectivity only: fixed-point weights, per-slot scales (scale
 * tracking, docs/SCHEMES.md 0.5) and scratch. (interp-quad and interp-tri plans keep no stencils where every
 * rule fits: they evaluate each one where it is used, which gives the same weights and costs less than
 * streaming a stored table.) schemes[k] is the scheme of step k (level k -> k+1), so
 * each level may use its own scheme of the hierarchy's topology. Plans are immutable after creation
 * (and, for deferred plans, after lift_planFinish of every step) and may be shared by threads. */
typedef struct lift_Plan lift_Plan;
/* lev[0..levels) is copied shallowly: the arrays it points to (the mesh_Hier) must outlive the plan.
 * Fails with LIFT_ERR_PARAM (unknown/unimplemented scheme), LIFT_ERR_TOPOLOGY (scheme/topology mismatch,
 * a neighbour row over 1024 entries, Loop valence over 512), LIFT_ERR_RANGE (a fixed-point weight out of
 * range), LIFT_ERR_MEMORY. */
int  lift_planCreate(lift_Plan **plan, const lift_Level *lev, int levels, const lift_Scheme *schemes);
void lift_planFree(lift_Plan *plan); /* accepts NULL */
/* For decoders: like lift_planCreate, but the expensive tables of some steps (Loop's update weights, most of a
 * Loop plan's set-up) are left for lift_planFinish. Scales, previews, lift_refineZero and predictions work at
 * once; lift_analyzeStep and lift_synthesizeStep of step k need lift_planStatus(plan, k) == LIFT_OK first
 * (before that, analysis returns LIFT_ERR_PARAM and synthesis does nothing). The tables are lift_planCreate's.
 * lift_planFinish(plan, k) builds step k's tables and returns LIFT_OK, or the error lift_planCreate would have
 * returned (LIFT_ERR_RANGE, LIFT_ERR_TOPOLOGY, LIFT_ERR_MEMORY); once a step is complete it returns that
 * result again at once. Threads may call it at the same time, for the same step or others: callers of one
 * step share its work, one of them completes it, and the others return LIFT_BUSY when their share is done
 * (then wait until lift_planStatus is no longer LIFT_BUSY), or LIFT_ERR_MEMORY if they could take no share.
 * No thread may transform with a step while it is being finished. pool (or NULL): where the plan's scale arrays
 * come from and go back to (from the creating thread only: it must outlive the plan). */
int  lift_planCreateDeferred(lift_Plan **plan, const lift_Level *lev, int levels, const lift_Scheme *schemes,
                             struct lift_Pool *pool);
int  lift_planFinish(lift_Plan *plan, int k);
/* LIFT_OK, LIFT_BUSY (not complete), finish's error, or LIFT_ERR_PARAM (no plan, k out of range) */
int  lift_planStatus(const lift_Plan *plan, int k);
/* Callers of lift_planFinish, now and later, stop taking work and return LIFT_BUSY soon (within a chunk of
 * their work): for abandoning a deferred plan, which then may only be freed. */
void lift_planCancel(lift_Plan *plan);

/* One step in place over the first lev[k].nFine slots of xyz (interleaved xyz, int32):
 * analysis turns level k+1 positions into level k scaling values (slots < nv) + details (the rest);
 * synthesis is its exact inverse. */
int  lift_analyzeStep(const lift_Plan *plan, int k, int32_t *xyz); /* LIFT_ERR_RANGE if a value left int32 */
void lift_synthesizeStep(const lift_Plan *plan, int k, int32_t *xyz);
/* All steps: analysis from L down to 0; synthesis from 0 up to level `upto` (0..L).
 * lift_analyze returns LIFT_ERR_RANGE if the input exceeds LIFT_MAX_COORD or a coefficient would leave
 * int32 (then xyz is garbage: keep a copy to retry with another scheme). Worst-case gains from full-range
 * input (tests/t_lift.c): linear 8, cubic 17, Loop 17 at any depth; quintic 64, 95, 103, 123-145,
 * 130-181, 240 for L = 1..6 (regular torus and small bases), so quintic with L >= 5 can reject
 * adversarial input near 2^24 (smooth data has tiny details and never comes close). */
int  lift_analyze(const lift_Plan *plan, int32_t *xyz);
void lift_synthesize(const lift_Plan *plan, int32_t *xyz, int upto);

/* True-scale preview of level k (0..L) from its stored scaling values (after synthesis to level k):
 * out[3*i+c] = xyz[3*i+c] / scale(k, i). scale(k, i) = sigma, the factor by which stored values exceed
 * true-unit values (docs/SCHEMES.md 0.5), a product over the levels above k: each B-spline level
 * contributes b^2 of its last s-lift (linear 1, cubic 1/4, quintic 1/16), a scale-tracked level beta (or
 * its scheme's factor) per slot, an interpolating level 1; scale(L, i) = 1. */
void lift_preview(const lift_Plan *plan, int k, const int32_t *xyz, double *out);
/* scale(k, i) for the slots of level k (nVerts(k) values). */
void lift_levelScale(const lift_Plan *plan, int k, double *scaleOut);

/* Predict-only steps (interp-quad, interp-tri, interp-dual): the predictions of detail slots [from, to) of step
 * k, which must lie in one synthesis group (tri: the edge points; quad: the edge points, or the face points;
 * dual: the detail corners), from xyz holding final (synthesized) values in the group's sources: coarse slots
 * for edge points and corners, coarse slots and edge points for face points. pred[3*i+c] = floor(S + 1/2) for
 * the fixed-point sum S = P * 2^16 of the prediction (what synthesis adds; dual: the predicted chain
 * difference, SCHEMES.md 9.2), frac[3*i+c] = 2^16 (P - pred) rounded down, in [-2^15, 2^15): where P lay
 * between integers, which the codec uses as a context. LIFT_ERR_PARAM for other schemes or ranges; an empty
 * range (from == to, pred and frac may be NULL) asks whether step k is predict-only. */
int  lift_predictRange(const lift_Plan *plan, int k, const int32_t *xyz, uint32_t from, uint32_t to, int64_t *pred,
                       int32_t *frac);
/* lift_synthesizeStep for a predict-only step whose predictions of all detail slots [nv, nFine) are already
 * known (pred, in slot order, from lift_predictRange on the same values): the same result without predicting
 * again. LIFT_ERR_PARAM (nothing done) for other schemes. */
int  lift_synthesizeStepPredicted(const lift_Plan *plan, int k, int32_t *xyz, const int64_t *pred);

/* Refine positions of level k to level k+1 with zero details, in floating point (previews, LOD). */
void lift_refineZero(const lift_Plan *plan, int k, double *pos);

/* Normal shear frames (docs/FORMAT.md#normal-shear) of step k's detail slots [nv, nFine), from level k's faces
 * (faces: mesh_hierFaces of level k) and true-scale positions pos (3*nv doubles, e.g. lift_preview). Detail slot
 * nv+i gets lead[i], the axis where its normal is largest, and ratio[2i], ratio[2i+1] = round(256 n_c / n_lead)
 * for the two other axes c in increasing order. A detail d is coded in the frame as d_lead and, per other axis,
 * d_c - lift_shearTerm(r_c, d_lead). LIFT_OK or LIFT_ERR_MEMORY. */
int lift_shearFrames(const lift_Level *lv, const lift_Csr *faces, const double *pos, uint8_t *lead, int16_t *ratio);
/* The same in parts, for callers that consume the frames while they are computed: lift_shearBegin (the vertex
 * normals; LIFT_OK, or LIFT_ERR_MEMORY with nothing to free), then lift_shearRange for any ranges of detail
 * indices i = slot - nv (each writes lead[i] and ratio[2i..2i+1] of its range only, reading st and lv: ranges
 * may run on different threads), then lift_shearEnd. Bit-identical to lift_shearFrames. */
typedef struct {
  double *vn;      /* 3 nv: per coarse vertex, the sum of its faces' Newell vectors */
  uint32_t *owner; /* dual: per detail corner, its coarse vertex; NULL otherwise     */
  uint32_t nv, n;  /* their lengths' counts                                         */
  struct lift_Pool *pool; /* where they come from (set before lift_shearBegin), or NULL */
} lift_ShearState;
int  lift_shearBegin(lift_ShearState *st, const lift_Level *lv, const lift_Csr *faces, const double *pos);
void lift_shearRange(const lift_ShearState *st, const lift_Level *lv, uint32_t from, uint32_t to, uint8_t *lead,
                     int16_t *ratio);
void lift_shearEnd(lift_ShearState *st); /* accepts a state lift_shearBegin failed on */

/* floor((r x + 128) / 256), |r| <= 256, |x| < 2^40: the share of a lead-axis value that a ratio r predicts */
static inline int64_t lift_shearTerm(int r, int64_t x) {
  int64_t t = (int64_t)r * x + 128;
  return t >= 0 ? t / 256 : -((-t + 255) / 256);
}

int lift_checkRange(const int32_t *xyz, size_t slots); /* LIFT_OK or LIFT_ERR_RANGE */

/* ---- memory (lift_mem.c; also used by codec/) ---------------------------------------------------- */
/* n zeroed elements of size `size` for arrays that are read before they are written (counts, sums, flags):
 * written zero rather than calloc'd, because a calloc'd page that is read first maps the shared zero page and
 * its first write then faults a second time (and, while another thread of the process runs, interrupts that
 * CPU to flush its TLB). NULL on overflow or failure. */
void *lift_allocZero(size_t n, size_t size);

/* A cache of large freed blocks, for a context that decodes stream after stream (sl_DCtx): a block kept here
 * keeps its pages mapped, so the next stream's arrays of about the same sizes are not faulted in again (a
 * quarter of a small stream's decoding time otherwise; malloc returns large blocks to the kernel on free).
 * One owner, no locking. Blocks below LIFT_POOL_MIN bytes are plain malloc / free. Every block, pooled or not,
 * comes from malloc: one taken from the pool may be handed to a caller who frees it with free(). */
enum { LIFT_POOL_MIN = 4096 };
typedef struct lift_Pool {
  struct lift_PoolBlock { void *p; size_t bytes; unsigned gen, out; } *blk; /* out: taken, not given back */
  size_t count, cap;
  unsigned gen;  /* lift_poolTrim's generation                                        */
  int active;    /* a block was taken or given back since the last trim               */
} lift_Pool;
/* n elements of `size` bytes (uninitialised) from the smallest cached block that holds them and is at most
 * twice their size, else malloc. pool may be NULL (malloc). NULL on overflow or failure. */
void *lift_poolAlloc(lift_Pool *pool, size_t n, size_t size);
void *lift_poolAllocZero(lift_Pool *pool, size_t n, size_t size); /* the same, zeroed (written, see above) */
/* Gives back a block of lift_poolAlloc(pool, n, size) (the same n and size; p may be NULL): cached if it is
 * large, else freed. */
void lift_poolRelease(lift_Pool *pool, void *p, size_t n, size_t size);
/* After a stream: frees the cached blocks that were not given back since the previous trim (what the stream did
 * not use), so the pool holds at most the blocks one stream allocated; forgets those still taken (handed over).
 * A trim with no stream since the last one (no block taken or given back) keeps everything. */
void lift_poolTrim(lift_Pool *pool);
void lift_poolFree(lift_Pool *pool); /* frees every cached block; accepts NULL */

#ifdef __cplusplus
}
#endif
#endif
