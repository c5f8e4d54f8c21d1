/* mesh_hier.h -- refinement hierarchies (mesh_Hier) and subdivision-connectivity detection.
 * Numbering rules (what slot each new vertex gets, the order of refined faces) are normative: the
 * decoder rebuilds the hierarchy from the base mesh with mesh_buildHier, so they are specified in
 * docs/FORMAT.md ("Hierarchy numbering") and must not change without a format version bump. */
#ifndef MESH_HIER_H
#define MESH_HIER_H

#include "mesh.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MESH_MAX_LEVELS 12

typedef struct {
  lift_Topology topo;
  int levels;                              /* L >= 0                                          */
  uint32_t nVerts[MESH_MAX_LEVELS + 1];     /* vertex count of level k                         */
  uint32_t nFaces[MESH_MAX_LEVELS + 1];     /* face count of level k                           */
  lift_Level lev[MESH_MAX_LEVELS];          /* lev[k]: tables of the step k -> k+1             */
  lift_Csr baseFaces;                       /* faces of level 0                                */
  void *priv;                               /* owned storage                                   */
} mesh_Hier;

/* Faces of level k (k = 0: base faces, k > 0: lev[k-1].fineFaces). */
const lift_Csr *mesh_hierFaces(const mesh_Hier *h, int k);

/* Build L levels over a base polygon mesh (nv vertices, nf faces in CSR form). The base must be an
 * oriented 2-manifold, possibly with boundary; tri needs triangles; dual needs a closed mesh.
 * Fails with MESH_ERR_LIMIT if the finest level would exceed maxVertices (checked before allocating). */
int mesh_buildHier(mesh_Hier *h, lift_Topology topo, int levels, uint32_t nv, uint32_t nf,
                   const uint32_t *faceStart, const uint32_t *faceIdx, uint64_t maxVertices,
                   mesh_Err *err);
/* mesh_buildHier that also fails, with MESH_ERR_INVALID, unless level k (k = 0..levels) will have expectVerts[k]
 * vertices and expectFaces[k] faces, which it knows before building any refined level: a decoder checking a
 * stream header's counts allocates nothing for a base that disagrees with them. With a pool (else NULL)
 * the arrays come from it and mesh_freeHier gives them back to it: the pool must outlive the hierarchy. */
int mesh_buildHierExpect(mesh_Hier *h, lift_Topology topo, int levels, uint32_t nv, uint32_t nf,
                         const uint32_t *faceStart, const uint32_t *faceIdx, uint64_t maxVertices,
                         const uint32_t *expectVerts, const uint32_t *expectFaces, lift_Pool *pool, mesh_Err *err);
void mesh_freeHier(mesh_Hier *h); /* accepts a zeroed struct; pooled arrays go back to their pool */
/* Hands the finest level's face arrays (start, idx) over to the caller, who frees them with free(); the
 * hierarchy keeps pointing at them, so afterwards it may only be freed. 0, or -1 (nothing changed). */
int mesh_hierTakeFaces(mesh_Hier *h, uint32_t **start, uint32_t **idx);

/* Result of detection: the input mesh is the `levels`-fold refinement of the base mesh. The base faces come in
 * traversal order: each face after the first of its connected component shares an edge with an earlier face and
 * starts at that edge (its corners 0, 1 are the edge's endpoints), which the codec's base coding exploits. */
typedef struct {
  lift_Topology topo;
  int levels;
  uint32_t baseNv, baseNf;
  uint32_t *baseFaceStart, *baseFaceIdx; /* base faces, in base vertex numbering (= slots < baseNv) */
  uint32_t *vertSlot;   /* input nv: hierarchy slot (finest level) of input vertex i                */
  uint32_t *faceSlot;   /* input nf: index of input face j among the finest level's faces          */
  uint8_t *faceRot;     /* input nf: input face j's corner 0 is corner faceRot[j] of that face     */
} mesh_Detect;

/* Find the largest L (<= maxLevels) and base such that m is the L-fold refinement of the base, for
 * the topology `topo`, or for every topology when topo == 0 (most levels wins; ties: quad, tri, dual).
 * Quad splits and Doo-Sabin steps are symmetric under duality: a closed base and its dual refine to the
 * same mesh, so the base is ambiguous from connectivity alone; among equally deep answers detection takes
 * the base closest to all-quads (smallest sum of |degree - 4|), then the one with more vertices, then the
 * first found. Deterministic. Succeeds with levels >= 0 (levels == 0: the base is the input itself, and err->msg
 * says why no level was found; its topology is the one asked for where a hierarchy of the input can be built
 * under it, else quad: triangle topology takes triangles only, dual a closed mesh); fails with
 * MESH_ERR_INVALID if m is not a valid oriented manifold. */
int mesh_detect(mesh_Detect *d, const mesh_Mesh *m, int topo, int maxLevels, mesh_Err *err);
void mesh_freeDetect(mesh_Detect *d);

#ifdef __cplusplus
}
#endif
#endif
