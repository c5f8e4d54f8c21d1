/* cmd_remesh.c -- `sublift remesh`: scalar fields and volumes -> semi-regular integer PLY meshes. */
#define _POSIX_C_SOURCE 200809L /* clock_gettime */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "cli.h"
#include "remesh.h"
#include "sublift.h"

static const char *k_name = "remesh";
enum { NORMAL_AUTO = -1, NORMAL_DEFAULT = -2 }; /* --normal auto; no --normal given */
#define RM_CLI_MAX_VERTICES (1u << 25) /* ~5 GB of working memory; refused before allocating */

static void usage(FILE *f) {
  fprintf(f,
          "usage: sublift remesh SOURCE [options] -o out.ply\n"
          "SOURCE is one of:\n"
          "  --preset NAME          built-in field and base mesh (%s)\n"
          "  --gaussians FILE       sum of Gaussians, one 'cx cy cz sigma weight' per line\n"
          "  VOLUME.inr[.gz]        INRIMAGE volume (uint8, uint16, float32)\n"
          "  --raw FILE --dims X,Y,Z --type uint8|uint16|float32 [--spacing A,B,C]\n"
          "options:\n"
          "  --iso T                iso value (default: the preset's, else 0.5)\n"
          "  --topology quad|tri|dual  Catmull-Clark, Loop or Doo-Sabin refinement (default quad)\n"
          "  --levels L             refinement levels, 0..%d (default 5 for presets and Gaussians, 3 for volumes)\n"
          "  --base-faces N         approximate size of the automatic base mesh (not for presets)\n"
          "  --bits Q | --step S    quantization: Q bits over the bounding box, or a fixed step with origin 0\n"
          "                         (default: the preset's quantum, else --bits 16)\n"
          "  --trilinear            trilinear instead of tricubic volume sampling\n"
          "  --labels               the volume is a segmentation: remesh the signed distance to the\n"
          "                         boundary between voxels above and below --iso (smooth, converges)\n"
          "  --smooth S             Gaussian pre-smoothing of volumes, in voxels (default 0; 2 with --labels)\n"
          "  --normal N|all|auto    normal remeshing of the finest N levels: each new vertex on the\n"
          "                         normal line through its interpolating prediction, so that sublift codes it\n"
          "                         as one number; the levels below are the smooth remesh. auto: try N = 0..L\n"
          "                         and keep the mesh that sublift encodes smallest (L+1 remeshes, up to L+1\n"
          "                         encodes) among those within two grid steps of the surface (dual: each\n"
          "                         vertex's designated corner is what the corner mean leaves, near the surface\n"
          "                         only on fine levels). 0: the smooth remesh. Default 2 (dual: 1): most of\n"
          "                         the size gain, faces about as regular as the smooth ones; if that leaves\n"
          "                         vertices far from the surface, the smooth remesh is written instead\n"
          "  -o FILE                output: binary PLY, int32 coordinates, quantization in a comment\n"
#ifdef SL_HAVE_GLTF
          "                         (.glb/.gltf: glTF triangles, true scale through the node transform)\n"
#endif
          "The quality report goes to stdout, progress (runs over a second) to stderr. Outputs over %u vertices\n"
          "are refused. Nothing is written when more than 1%% of the vertices fail to project (with --normal: lie\n"
          "farther than two grid steps from the surface).\n",
          rm_presetNames(), MESH_MAX_LEVELS, RM_CLI_MAX_VERTICES);
}

typedef struct {
  double t0;
  int shown;
} Progress;

static double nowSec(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void onLevel(void *ud, int level, int levels, uint32_t verts) {
  Progress *p = ud;
  double t = nowSec() - p->t0;
  if (t < 1.0 && !p->shown) return;
  p->shown = 1;
  fprintf(stderr, "sublift remesh: level %d/%d done, %u vertices, %.1f s\n", level, levels, verts, t);
}

static int parseInt(const char *s, long lo, long hi, long *out) {
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || *end || errno || v < lo || v > hi) return 0;
  *out = v;
  return 1;
}

static int parseDouble(const char *s, double *out) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || *end || errno || !isfinite(v)) return 0;
  *out = v;
  return 1;
}

/* "a,b,c" */
static int parseTriple(const char *s, double v[3]) {
  char buf[256];
  if (strlen(s) >= sizeof buf) return 0;
  strcpy(buf, s);
  char *p = buf;
  for (int k = 0; k < 3; k++) {
    char *comma = strchr(p, ',');
    if ((k < 2) != (comma != NULL)) return 0;
    if (comma) *comma = 0;
    if (!parseDouble(p, &v[k])) return 0;
    p = comma ? comma + 1 : p;
  }
  return 1;
}

static int usageError(const char *msg, const char *arg) {
  fprintf(stderr, "sublift remesh: %s%s%s (try 'sublift remesh --help')\n", msg, arg ? " " : "", arg ? arg : "");
  return 2;
}

/* Bytes of m's stream with the default encoder settings, or 0 if it does not encode. */
static size_t encodedSize(const mesh_Mesh *m) {
  sl_Mesh s;
  cli_viewMesh(&s, m);
  void *buf = NULL;
  size_t n = 0;
  if (sl_compressAlloc(&buf, &n, &s, NULL, NULL, NULL, 0) != SL_OK) n = 0;
  free(buf);
  return n;
}

/* --normal auto: the remesh with N = 0..L normal levels whose stream is smallest (fewer normal levels on ties),
 * among those within two grid steps of the surface; the smooth remesh (N = 0) if none encodes. */
static int remeshSmallest(const rm_Field *f, const mesh_Mesh *b, rm_Options *o, mesh_Mesh *out, rm_Report *rep,
                          int *chosen, Progress *prog, mesh_Err *err) {
  size_t best = 0;
  memset(out, 0, sizeof *out);
  o->progress = NULL; /* one line per trial instead */
  for (int n = 0; n <= o->levels; n++) {
    mesh_Mesh m;
    rm_Report r;
    o->normal = n;
    int rc = rm_remesh(f, b, o, &m, &r, err);
    if (rc && n == 0) { /* the smooth remesh itself failed */
      mesh_free(out);
      return rc;
    }
    if (rc) { /* e.g. a coordinate out of range: this N is not a candidate */
      fprintf(stderr, "sublift remesh: --normal %d: %s, skipped\n", n, err->msg);
      continue;
    }
    /* a normal dual remesh's designated corners are what their corner means leave: keep only remeshes whose
     * vertices all lie within two grid steps of the surface (the smooth remesh's: within 0.87) */
    const double unit = f->unit > 0 ? f->unit : 1.0;
    const int near = n == 0 || r.maxResQ * unit <= 2 * m.step;
    const size_t size = near ? encodedSize(&m) : 0;
    if (!near)
      fprintf(stderr, "sublift remesh: --normal %d: vertices up to %.2f grid steps off the surface, skipped\n", n,
              r.maxResQ * unit / m.step);
    else if (prog->shown || nowSec() - prog->t0 > 1.0) {
      prog->shown = 1;
      fprintf(stderr, "sublift remesh: --normal %d: %zu bytes encoded, %.1f s\n", n, size, nowSec() - prog->t0);
    }
    if (n == 0 || (size && (!best || size < best))) { /* N = 0 stays the answer if nothing encodes */
      mesh_free(out);
      *out = m;
      *rep = r;
      *chosen = n;
      best = size;
    } else {
      mesh_free(&m);
    }
  }
  return 0;
}

int cmd_remesh(int argc, char **argv) {
  const char *preset = NULL, *gauss = NULL, *volume = NULL, *raw = NULL, *out = NULL, *dimsArg = NULL,
             *typeArg = NULL, *spacingArg = NULL;
  double iso = 0, step = 0, smooth = 0;
  int haveIso = 0, haveSmooth = 0, trilinear = 0, labels = 0, normal = NORMAL_DEFAULT, bits = 0, levels = -1,
      baseFaces = -1;
  lift_Topology topo = LIFT_TOPO_QUAD;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int hasVal = i + 1 < argc;
    const char *v = hasVal ? argv[i + 1] : NULL;
    long n;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      usage(stdout);
      return 0;
    } else if (!strcmp(a, "--trilinear")) {
      trilinear = 1;
      continue;
    } else if (!strcmp(a, "--labels")) {
      labels = 1;
      continue;
    } else if (a[0] != '-') {
      if (volume) return usageError("more than one volume given:", a);
      volume = a;
      continue;
    }
    if (!hasVal) return usageError("missing value after", a);
    i++;
    if (!strcmp(a, "--preset")) preset = v;
    else if (!strcmp(a, "--gaussians")) gauss = v;
    else if (!strcmp(a, "--raw")) raw = v;
    else if (!strcmp(a, "--dims")) dimsArg = v;
    else if (!strcmp(a, "--type")) typeArg = v;
    else if (!strcmp(a, "--spacing")) spacingArg = v;
    else if (!strcmp(a, "-o") || !strcmp(a, "--output")) out = v;
    else if (!strcmp(a, "--iso")) {
      if (!parseDouble(v, &iso)) return usageError("bad --iso value", v);
      haveIso = 1;
    } else if (!strcmp(a, "--topology")) {
      if (!strcmp(v, "quad")) topo = LIFT_TOPO_QUAD;
      else if (!strcmp(v, "tri")) topo = LIFT_TOPO_TRI;
      else if (!strcmp(v, "dual")) topo = LIFT_TOPO_DUAL;
      else return usageError("--topology must be quad, tri or dual, not", v);
    } else if (!strcmp(a, "--levels")) {
      if (!parseInt(v, 0, MESH_MAX_LEVELS, &n)) return usageError("--levels must be 0..12, not", v);
      levels = (int)n;
    } else if (!strcmp(a, "--base-faces")) {
      if (!parseInt(v, 1, 10000000, &n)) return usageError("bad --base-faces", v);
      baseFaces = (int)n;
    } else if (!strcmp(a, "--bits")) {
      if (!parseInt(v, 1, 24, &n)) return usageError("--bits must be 1..24, not", v);
      bits = (int)n;
    } else if (!strcmp(a, "--step")) {
      if (!parseDouble(v, &step) || !(step > 0)) return usageError("--step must be positive, not", v);
    } else if (!strcmp(a, "--normal")) {
      if (!strcmp(v, "auto")) normal = NORMAL_AUTO;
      else if (!strcmp(v, "all")) normal = MESH_MAX_LEVELS;
      else if (parseInt(v, 0, MESH_MAX_LEVELS, &n)) normal = (int)n;
      else return usageError("--normal must be auto, all or a level count 0..12, not", v);
    } else if (!strcmp(a, "--smooth")) {
      if (!parseDouble(v, &smooth) || smooth < 0 || smooth > 100) return usageError("bad --smooth", v);
      haveSmooth = 1;
    } else return usageError("unknown option", a);
  }
  int sources = !!preset + !!gauss + !!volume + !!raw;
  if (sources != 1) return usageError("give exactly one of --preset, --gaussians, VOLUME, --raw", NULL);
  if (!out) return usageError("missing -o out.ply", NULL);
  if (bits && step > 0) return usageError("give --bits or --step, not both", NULL);
  if (preset && baseFaces > 0) return usageError("--base-faces applies to automatic base meshes, not presets", NULL);
  if (!raw && (dimsArg || typeArg || spacingArg)) return usageError("--dims/--type/--spacing need --raw", NULL);
  if (raw && (!dimsArg || !typeArg)) return usageError("--raw needs --dims X,Y,Z and --type", NULL);
  if ((trilinear || labels || smooth > 0) && !volume && !raw)
    return usageError("--trilinear/--labels/--smooth apply to volumes", NULL);

  Progress prog = {nowSec(), 0};
  mesh_Err err = {{0}};
  rm_Preset pr;
  memset(&pr, 0, sizeof pr);
  rm_Field field;
  memset(&field, 0, sizeof field);
  rm_Volume *vol = NULL;
  mesh_Mesh base, result;
  memset(&base, 0, sizeof base);
  memset(&result, 0, sizeof result);
  rm_Gaussian *g = NULL;
  int rc = 0, status = 1;
  const rm_Field *f = &field;
  const mesh_Mesh *b = &base;
  rm_Options o;
  rm_defaultOptions(&o);
  o.topo = topo;
  o.maxVertices = RM_CLI_MAX_VERTICES;
  o.progress = onLevel;
  o.progressUd = &prog;

  if (preset) {
    if ((rc = rm_preset(&pr, preset, &err))) goto done;
    f = &pr.field;
    b = &pr.base;
    o.iso = haveIso ? iso : pr.iso;
    o.levels = levels >= 0 ? levels : 5;
    if (!bits && !(step > 0)) step = pr.step;
  } else {
    o.iso = haveIso ? iso : 0.5;
    if (gauss) {
      int n = 0;
      if ((rc = rm_readGaussians(gauss, &g, &n, &err))) goto done;
      if ((rc = rm_gaussField(&field, g, n, &err))) goto done;
      o.levels = levels >= 0 ? levels : 5;
    } else {
      if (volume) {
        rc = rm_openInr(volume, &vol, &err);
      } else {
        double dd[3], sp[3] = {1, 1, 1};
        uint32_t dims[3];
        rm_VoxelType ty;
        if (!parseTriple(dimsArg, dd)) {
          status = usageError("--dims must be X,Y,Z, not", dimsArg);
          goto done;
        }
        for (int k = 0; k < 3; k++) {
          if (!(dd[k] >= 1 && dd[k] <= 1e6 && dd[k] == floor(dd[k]))) {
            status = usageError("--dims must be positive integers, not", dimsArg);
            goto done;
          }
          dims[k] = (uint32_t)dd[k];
        }
        if (spacingArg && (!parseTriple(spacingArg, sp) || !(sp[0] > 0 && sp[1] > 0 && sp[2] > 0))) {
          status = usageError("--spacing must be three positive numbers, not", spacingArg);
          goto done;
        }
        if (!strcmp(typeArg, "uint8")) ty = RM_VOX_UINT8;
        else if (!strcmp(typeArg, "uint16")) ty = RM_VOX_UINT16;
        else if (!strcmp(typeArg, "float32")) ty = RM_VOX_FLOAT32;
        else {
          status = usageError("--type must be uint8, uint16 or float32, not", typeArg);
          goto done;
        }
        rc = rm_openRaw(raw, dims, ty, sp, &vol, &err);
      }
      if (rc) goto done;
      int interp = trilinear ? RM_INTERP_TRILINEAR : RM_INTERP_TRICUBIC;
      if (labels && !haveSmooth) smooth = 2.0; /* smooths the label staircase: much smaller wavelet details */
      rc = labels ? rm_labelField(vol, iso, interp, smooth, &field, &err)
                  : rm_volumeField(vol, interp, smooth, &field, &err);
      if (rc) goto done;
      o.levels = levels >= 0 ? levels : 3;
    }
    if (!bits && !(step > 0)) bits = 16;
    o.foldRepair = 10; /* automatic bases: normal projection + fold repair (presets keep their exact output) */
    if ((rc = rm_autoBase(&field, o.iso, topo, baseFaces > 0 ? baseFaces : 0, &base, &err))) goto done;
    if (nowSec() - prog.t0 > 1.0) {
      fprintf(stderr, "sublift remesh: base mesh %u vertices, %u faces, %.1f s\n", base.nv, base.nf,
              nowSec() - prog.t0);
      prog.shown = 1;
    }
  }
  o.bits = bits;
  o.step = bits ? 0 : step;
  rm_Report rep;
  int chosen = -1;
  if (normal == NORMAL_AUTO) {
    if ((rc = remeshSmallest(f, b, &o, &result, &rep, &chosen, &prog, &err))) goto done;
  } else {
    o.normal = normal == NORMAL_DEFAULT ? rm_defaultNormal(topo, o.levels) : normal;
    rc = rm_remesh(f, b, &o, &result, &rep, &err);
    if (normal == NORMAL_DEFAULT && o.normal > 0 && (rc || rep.nonConverged > rep.nv / 100)) {
      /* the smooth remesh instead; if that fails too, its error is the one to report */
      char why[sizeof err.msg + 64];
      if (rc) snprintf(why, sizeof why, "failed (%s)", err.msg);
      else snprintf(why, sizeof why, "left %u of %u vertices far from the surface", rep.nonConverged, rep.nv);
      const int tried = o.normal;
      mesh_free(&result);
      o.normal = 0;
      if ((rc = rm_remesh(f, b, &o, &result, &rep, &err))) goto done;
      fprintf(stderr, "sublift remesh: the default normal remesh (--normal %d) %s: writing the smooth remesh "
                      "(--normal 0)\n", tried, why);
    }
    if (rc) goto done;
  }
  if (rep.nonConverged > rep.nv / 100) {
    if (rep.normalLevels > 0)
      snprintf(err.msg, sizeof err.msg,
               "normal remeshing left %u of %u vertices far from the surface (try fewer --normal levels); nothing written",
               rep.nonConverged, rep.nv);
    else
      snprintf(err.msg, sizeof err.msg,
               "projection failed for %u of %u vertices (try other --levels or --base-faces); nothing written",
               rep.nonConverged, rep.nv);
    rc = MESH_ERR_INVALID;
    goto done;
  }
  if (cli_isGltf(out)) {
    mesh_WriteOpts wo = {MESH_FMT_AUTO, MESH_PLY_BINARY_LE, 1}; /* floats: the grid as the node's transform */
    if ((rc = cli_writeMesh(&result, out, &wo, &err))) goto done;
  } else if ((rc = rm_writePly(out, &result, &err))) {
    goto done;
  }
  rm_printReport(&rep, stdout);
  if (chosen >= 0) printf("normal      --normal auto chose %d of %d levels: the smallest stream\n", chosen, o.levels);
  printf("quantization step %.17g, origin %.17g %.17g %.17g\n", result.step, result.origin[0], result.origin[1],
         result.origin[2]);
  if (rep.nonConverged)
    fprintf(stderr, "sublift remesh: warning: %u vertices did not converge\n", rep.nonConverged);
  if (prog.shown) fprintf(stderr, "sublift remesh: %.1f s\n", nowSec() - prog.t0);
  status = 0;
done:
  if (rc) status = cli_fail(k_name, "%s", err.msg);
  mesh_free(&result);
  mesh_free(&base);
  rm_freePreset(&pr);
  rm_freeField(&field);
  rm_freeVolume(vol);
  free(g);
  return status;
}
