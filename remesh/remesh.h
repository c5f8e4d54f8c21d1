/* remesh.h -- isosurface remeshing: scalar fields -> semi-regular integer meshes (issue 3).
 *
 * Pipeline (rm_remesh): a coarse base mesh around the surface F = iso, projected onto it; then L times one
 * smooth subdivision step of the topology (Catmull-Clark, Loop, Doo-Sabin) on the hierarchy tables of
 * mesh_buildHier, followed by a safeguarded Newton projection of every vertex; then quantization. Normal
 * remeshing (rm_Options.normal) replaces the finest levels: new vertices on the integer lattice, along the
 * normal frames the codec codes them in. The output
 * vertex order is the finest level's slot order and its faces are the finest level's faces, so the output has
 * exactly the hierarchy the codec detects.
 *
 * Conventions:
 *  - Inside is where F > iso. Base meshes are oriented with outward normals (counter-clockwise seen from the
 *    side where F < iso), i.e. face normals point against the gradient; a face whose normal has a positive dot
 *    product with grad F at its centroid counts as "flipped" in the report.
 *  - Lengths are world units; rm_Field.unit is the length used to express residuals (1 voxel for volumes,
 *    1.0 for analytic fields).
 *  - Errors: 0 or a negative MESH_ERR_* code, with a one-line reason in mesh_Err. No global state; a field
 *    is read-only during eval, so one field may be evaluated from several threads.
 *
 * Depends on mesh/ (mesh.h, mesh_hier.h) and lift/lift.h. */
#ifndef REMESH_H
#define REMESH_H

#include <stdint.h>
#include <stdio.h>
#include "mesh.h"
#include "mesh_hier.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- scalar fields --------------------------------------------------------------------------------- */
typedef struct rm_Field {
  /* Value and gradient at p. Returns 0, or non-zero when p lies outside the domain where the field is
   * defined (val/grad are then unspecified; the projector treats that as a failed step). */
  int (*eval)(const struct rm_Field *f, const double p[3], double *val, double grad[3]);
  void *ctx;                            /* owned by the field's creator, freed by release              */
  void (*release)(struct rm_Field *f);  /* frees ctx; may be NULL. Called by rm_freeField.            */
  double bbox[6];  /* xmin ymin zmin xmax ymax zmax: the domain (the isosurface lies inside it)          */
  double unit;     /* residual unit: voxel size for volumes (min spacing), 1 for analytic fields        */
} rm_Field;

void rm_freeField(rm_Field *f); /* calls release, zeroes *f; accepts a zeroed field */

/* Sums of Gaussians: F(p) = sum_i weight_i * exp(-|p - c_i|^2 / sigma_i^2). */
typedef struct { double c[3], sigma, weight; } rm_Gaussian;
#define RM_MAX_GAUSSIANS 100000
/* Copies g; bbox = union of centre +- 4 sigma boxes. sigma must be > 0, weights finite. */
int rm_gaussField(rm_Field *f, const rm_Gaussian *g, int n, mesh_Err *err);
/* Text file: one Gaussian per line "cx cy cz sigma weight"; '#' starts a comment, blank lines ignored.
 * *g is malloc'ed (free()). */
int rm_readGaussians(const char *path, rm_Gaussian **g, int *n, mesh_Err *err);

/* ---- presets (CORPUS.md section 1) ------------------------------------------------------------------ */
/* name: "two-blobs" or "five-blobs". Fills the field, iso value tau, default quantum step (origin 0) and
 * the fixed base mesh (float positions, NOT yet projected; quads and triangles as given). */
typedef struct {
  rm_Field field;
  double iso, step;
  mesh_Mesh base;
} rm_Preset;
int  rm_preset(rm_Preset *p, const char *name, mesh_Err *err);
void rm_freePreset(rm_Preset *p);
const char *rm_presetNames(void); /* "two-blobs, five-blobs" (for usage text) */

/* ---- volumes (implemented in rm_volume.c by the volume helper) -------------------------------------- */
typedef struct rm_Volume rm_Volume;
typedef enum { RM_VOX_UINT8 = 1, RM_VOX_UINT16 = 2, RM_VOX_FLOAT32 = 3 } rm_VoxelType;
enum { RM_INTERP_TRICUBIC = 0, RM_INTERP_TRILINEAR = 1 };
/* INRIMAGE .inr or .inr.gz (gzip needs SL_HAVE_ZLIB). */
int rm_openInr(const char *path, rm_Volume **vol, mesh_Err *err);
/* Raw grid, x fastest, little-endian; spacing NULL means 1,1,1. */
int rm_openRaw(const char *path, const uint32_t dims[3], rm_VoxelType type, const double spacing[3],
               rm_Volume **vol, mesh_Err *err);
/* A field sampling vol (which must outlive f): interp RM_INTERP_*; smooth = Gaussian pre-smoothing
 * width in voxels (0 = none). World coordinates: voxel (i,j,k) centre at (i*vx, j*vy, k*vz). */
int  rm_volumeField(const rm_Volume *vol, int interp, double smooth, rm_Field *f, mesh_Err *err);
/* Label volumes (segmentations, e.g. the CGAL liver): F = iso + signed distance (world units, > 0 inside)
 * between the centres of voxels > iso and the others, then smoothed and interpolated as above. |grad F| ~ 1
 * everywhere, so projection converges from far away, where raw labels are flat; the surface runs midway
 * between inside and outside voxels. (Added by the volume helper.) */
int  rm_labelField(const rm_Volume *vol, double iso, int interp, double smooth, rm_Field *f, mesh_Err *err);
void rm_freeVolume(rm_Volume *vol); /* accepts NULL */

/* ---- automatic base mesh (implemented in rm_basemesh.c by the volume helper) ----------------------- */
/* A closed, oriented (outward, see conventions) 2-manifold around every connected component of F = iso
 * inside f->bbox, about targetFaces faces (0: a default), quads for LIFT_TOPO_QUAD / LIFT_TOPO_DUAL,
 * triangles for LIFT_TOPO_TRI; float positions (base->fpos), vertices projected onto the surface.
 * MESH_ERR_INVALID with a message when there is no surface or it cannot be made manifold. */
int rm_autoBase(const rm_Field *f, double iso, int topo, int targetFaces, mesh_Mesh *base, mesh_Err *err);

/* ---- projection --------------------------------------------------------------------------------------- */
typedef struct {
  int maxIter;     /* Newton iterations before the bracketing fallback (default 20)                    */
  double tol;      /* converged when |F - iso| / |grad F| <= tol * unit (default 1e-9)                   */
  double maxStep;  /* longest single Newton step, world units (default: bbox diagonal / 8)              */
} rm_ProjectOpts;
void rm_defaultProjectOpts(rm_ProjectOpts *o, const rm_Field *f);
/* Moves p onto F = iso. Returns 1 if converged, 0 if not (p is then the best point found). *res gets the
 * final |F - iso| / |grad F| (world units; HUGE_VAL if the gradient vanished). */
int rm_project(const rm_Field *f, double iso, const rm_ProjectOpts *o, double p[3], double *res);
/* The same with a local bound: Newton steps are capped at reach (> 0), and when Newton fails the nearest
 * iso crossing within +-reach is searched on the gradient line, then on the line along dir (e.g. the mesh
 * normal; may be NULL). Used by the pipeline, where reach comes from the local edge length. */
int rm_projectNear(const rm_Field *f, double iso, const rm_ProjectOpts *o, double p[3], const double dir[3],
                   double reach, double *res);

/* A crossing of F = iso on the line p0 + t dir within |t| <= reach (units of dir): Newton from t = 0 (the nearest
 * crossing where the surface is locally flat), else the first sign change among 16 samples each way, refined.
 * Only o->tol is used (o may be NULL). 1 if found (*t, *res as above), else 0. */
int rm_projectLine(const rm_Field *f, double iso, const rm_ProjectOpts *o, const double p0[3], const double dir[3],
                   double reach, double *t, double *res);

/* ---- smooth subdivision on hierarchy tables (float) ----------------------------------------------- */
/* One step of lev's topology rule: Catmull-Clark (quad, with boundary rules), Loop (tri, with boundary
 * rules), Doo-Sabin (dual). coarse: 3*lev->nv doubles, fine: 3*lev->nFine doubles (distinct arrays). */
void rm_subdivide(const lift_Level *lev, const double *coarse, double *fine);
/* Deterministic triangulation of a polygon mesh (fan from corner 0; quads split along 0-2). */
int rm_triangulate(const mesh_Mesh *in, mesh_Mesh *out, mesh_Err *err);

/* ---- the pipeline ---------------------------------------------------------------------------------- */
typedef struct {
  lift_Topology topo;   /* LIFT_TOPO_QUAD / TRI / DUAL                                               */
  int levels;           /* 0..MESH_MAX_LEVELS                                                         */
  double iso;
  int bits;             /* > 0: quantize to `bits` (1..24) over the bounding box's largest extent       */
  double step;          /* > 0 (and bits == 0): fixed step, origin 0. Both 0: output stays float (fpos) */
  uint64_t maxVertices; /* refuse larger outputs (0 = MESH_MAX_VERTICES)                              */
  rm_ProjectOpts proj;  /* zeroed fields take defaults                                                */
  int foldRepair;       /* > 0: project each level along the mesh normal (details stay normal offsets),
                           then up to foldRepair rounds of local tangential smoothing around faces flipped
                           against the gradient. 0 (default, the presets' path): gradient projection only */
  int normal;           /* normal remeshing of the finest `normal` levels (needs bits or a step): each new
                           vertex on the normal line through its interpolating prediction, on the integer
                           lattice, so that sublift codes its detail as one number (rm_normal.c); the levels
                           below are the smooth remesh, quantized. Quad and tri vertices stayed within half a
                           grid diagonal of the surface on every mesh tested; dual ones stay near it only on
                           fine levels of smooth surfaces (check rm_Report.maxResQ and nonConverged). With bits,
                           the origin moves from the box corner by half the longest side on every axis: normal
                           vertices may lie just outside the smooth remesh's box. 0 (default): the smooth
                           remesh only; >= levels: every level */
  void (*progress)(void *ud, int level, int levels, uint32_t verts); /* after each level; may be NULL */
  void *progressUd;
} rm_Options;
void rm_defaultOptions(rm_Options *o); /* quad, 5 levels, iso 0.5, no quantization, smooth (normal 0) */
/* The CLI's default rm_Options.normal: the finest two levels (dual: one), at most `levels`. Measured on the
 * presets and the liver (bench/README.md, "Normal remeshes"): most of the size gain of normal remeshing (-30%
 * to -50% against the smooth remesh), faces about as regular as the smooth remesh's (smallest angle 23-75
 * degrees against 24-78), where normal coarse levels too would cost regularity (13-64 degrees) for a few
 * percent more; dual remeshes with two normal levels leave vertices far from the surface. */
int rm_defaultNormal(lift_Topology topo, int levels);

typedef struct {
  int levels;
  uint32_t nVerts[MESH_MAX_LEVELS + 1], nFaces[MESH_MAX_LEVELS + 1];
  uint32_t nv, nf, ne;     /* output mesh                                                     */
  int components;          /* connected components of the output                               */
  long genus;              /* total genus (sum over closed components), from Euler's formula */
  uint32_t nonConverged;   /* finest-level vertices whose projection did not converge (normal
                              remeshing: those farther than two grid steps from the surface)    */
  double maxRes, rmsRes;   /* |F - iso| / |grad F| at the finest level, in units of field.unit,
                              float positions (before quantization; normal remeshing: the
                              lattice positions, as maxResQ)                                   */
  double maxResQ;          /* the same at the quantized positions (0 if not quantized)        */
  double minAngle;         /* smallest polygon corner angle, degrees                          */
  uint32_t flipped;        /* faces whose normal points along grad F                          */
  int normalLevels;        /* normal remeshing: how many of the finest levels are normal (0: none)   */
  uint32_t offLine;        /* normal remeshing: their new vertices not on their normal line (fallback projection;
                              dual: also the corners kept from the smooth remesh)                   */
  double seconds;          /* wall time of rm_remesh (not written to any output)              */
} rm_Report;

/* Remesh: base (float fpos, or integer ipos with its quantization) -> out (ipos + hasQuant/origin/step
 * when quantized, else fpos). Base polygons are triangulated for LIFT_TOPO_TRI. rep may be NULL. */
int rm_remesh(const rm_Field *f, const mesh_Mesh *base, const rm_Options *o, mesh_Mesh *out,
              rm_Report *rep, mesh_Err *err);
/* Convenience for tests and benchmarks: the preset's integer mesh (its default quantum) at `levels`
 * levels of topology topo. */
int rm_presetMesh(const char *name, lift_Topology topo, int levels, mesh_Mesh *out, rm_Report *rep,
                  mesh_Err *err);
/* The same with its finest `normal` levels normal (rm_Options.normal). */
int rm_presetMeshNormal(const char *name, lift_Topology topo, int levels, int normal, mesh_Mesh *out, rm_Report *rep,
                        mesh_Err *err);

/* Normal remeshing of steps first..L-1 of h: xyz (3 nVerts[L] int32) holds level `first` quantized (dual: level
 * first+1, whose corners' means start it) and gets every finer slot, level by level; world = origin + step * xyz.
 * *offLine counts new vertices placed by the fallback projection (left at their prediction if that failed too) and,
 * dual, the detail corners kept from the smooth remesh. */
int rm_normalLevels(const rm_Field *f, double iso, const rm_ProjectOpts *po, const mesh_Hier *h, int first,
                    const double origin[3], double step, int32_t *xyz, uint32_t *offLine, mesh_Err *err);

/* Print the report (human readable, several lines) to f. */
void rm_printReport(const rm_Report *rep, FILE *out);
/* Binary little-endian PLY with int32 x/y/z and the quantization comment
 * "comment sublift quant origin X Y Z step S" (%.17g), written to path.tmp and renamed: nothing
 * half-written is left at path on error. Float meshes are written as float64. */
int rm_writePly(const char *path, const mesh_Mesh *m, mesh_Err *err);

#ifdef __cplusplus
}
#endif
#endif
