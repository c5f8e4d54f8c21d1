#define _POSIX_C_SOURCE 200809L
/* cmd_codec.c -- `sublift encode`, `decode`, `verify`, `demo`, and `info` for .slift streams.
 * Uses only the codec's public header (sublift.h), mesh/ for file I/O and the remesher for the demo. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "cli.h"
#include "mesh.h"
#include "remesh.h"
#include "sublift.h"

/* ---- small helpers ---------------------------------------------------------------------------------- */
static int readFile(const char *path, uint8_t **buf, size_t *n, char *why, size_t whyCap) {
  FILE *f = fopen(path, "rb");
  if (!f) {
    snprintf(why, whyCap, "cannot open %s: %s", path, strerror(errno));
    return -1;
  }
  size_t cap = 1 << 16, len = 0;
  uint8_t *b = malloc(cap);
  for (;;) {
    if (!b) break;
    len += fread(b + len, 1, cap - len, f);
    if (len < cap) break;
    uint8_t *nb = cap < ((size_t)1 << 31) ? realloc(b, 2 * cap) : NULL;
    if (!nb) {
      free(b);
      b = NULL;
      break;
    }
    b = nb;
    cap *= 2;
  }
  int bad = ferror(f);
  fclose(f);
  if (!b || bad) {
    free(b);
    snprintf(why, whyCap, "cannot read %s", path);
    return -1;
  }
  *buf = b;
  *n = len;
  return 0;
}

/* Read a whole stream file and parse its frame header; on failure prints cmd's error and returns its exit
 * status (the buffer is freed), else 0 with *buf owned by the caller. */
static int readStream(const char *cmd, const char *path, uint8_t **buf, size_t *n, sl_frameInfo *fi) {
  char why[512];
  if (readFile(path, buf, n, why, sizeof why)) return cli_fail(cmd, "%s", why);
  int rc = sl_getFrameInfo(fi, *buf, *n);
  if (rc != SL_OK) {
    free(*buf);
    return cli_fail(cmd, "%s: %s", path, rc == SL_AGAIN ? sl_errorName(SL_ERR_TRUNCATED) : sl_errorName(rc));
  }
  return 0;
}

/* Write via path.tmp + rename, so no half-written output is left behind. */
static int writeFile(const char *path, const void *buf, size_t n, char *why, size_t whyCap) {
  char tmp[4096];
  if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp) {
    snprintf(why, whyCap, "output path too long");
    return -1;
  }
  FILE *f = fopen(tmp, "wb");
  if (!f) {
    snprintf(why, whyCap, "cannot create %.400s: %s", tmp, strerror(errno));
    return -1;
  }
  int ok = fwrite(buf, 1, n, f) == n;
  ok &= fclose(f) == 0;
  if (!ok || rename(tmp, path) != 0) {
    remove(tmp);
    snprintf(why, whyCap, "cannot write %s", path);
    return -1;
  }
  return 0;
}


static double seconds(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static const char *topoName(int t) {
  return t == SL_TOPO_QUAD ? "quad" : t == SL_TOPO_TRI ? "tri" : t == SL_TOPO_DUAL ? "dual" : "?";
}

/* Read a mesh file as integers: float input needs --bits or --step. */
static int loadMesh(const char *cmd, const char *path, int bits, double step, mesh_Mesh *m) {
  mesh_Err err = {{0}};
  memset(m, 0, sizeof *m);
  if (cli_readMesh(m, path, &err) < 0) return cli_fail(cmd, "%s", err.msg);
  if (!m->ipos && !bits && !(step > 0)) {
    mesh_free(m);
    return cli_fail(cmd, "%s has non-integer float coordinates: give --bits Q or --step S", path);
  }
  if (m->ipos && (bits || step > 0)) {
    mesh_free(m);
    return cli_fail(cmd, "%s already has integer coordinates: --bits/--step apply to float input only", path);
  }
  if (!m->ipos && mesh_quantize(m, bits, step, &err) < 0) {
    mesh_free(m);
    return cli_fail(cmd, "%s", err.msg);
  }
  return 0;
}

/* Canonical comparison of two meshes up to vertex and face permutation: each face becomes the tuple
 * of its corner positions rotated to start at its smallest position, the faces are sorted, and the
 * vertex multisets are compared. Returns 0 if equal, else writes the first difference into why. */
typedef struct {
  const int32_t *pos;
  const uint32_t *fs, *fi;
} cmp_Mesh;
typedef struct {
  const cmp_Mesh *m;
  uint32_t face, rot;
} cmp_Face;

static int cmpPos(const int32_t *a, const int32_t *b) {
  for (int c = 0; c < 3; c++)
    if (a[c] != b[c]) return a[c] < b[c] ? -1 : 1;
  return 0;
}
static int cmpFace(const void *pa, const void *pb) {
  const cmp_Face *a = pa, *b = pb;
  uint32_t da = a->m->fs[a->face + 1] - a->m->fs[a->face], db = b->m->fs[b->face + 1] - b->m->fs[b->face];
  if (da != db) return da < db ? -1 : 1;
  for (uint32_t t = 0; t < da; t++) {
    const int32_t *x = a->m->pos + 3 * (size_t)a->m->fi[a->m->fs[a->face] + (a->rot + t) % da];
    const int32_t *y = b->m->pos + 3 * (size_t)b->m->fi[b->m->fs[b->face] + (b->rot + t) % db];
    int c = cmpPos(x, y);
    if (c) return c;
  }
  return 0;
}
static int cmpPos3(const void *a, const void *b) { return cmpPos(a, b); }

static cmp_Face *canonFaces(const cmp_Mesh *m, uint32_t nf) {
  cmp_Face *f = malloc((size_t)nf * sizeof *f + 1);
  if (!f) return NULL;
  for (uint32_t j = 0; j < nf; j++) {
    uint32_t a = m->fs[j], deg = m->fs[j + 1] - a, best = 0;
    for (uint32_t t = 1; t < deg; t++)
      if (cmpPos(m->pos + 3 * (size_t)m->fi[a + t], m->pos + 3 * (size_t)m->fi[a + best]) < 0) best = t;
    f[j].m = m;
    f[j].face = j;
    f[j].rot = best;
  }
  qsort(f, nf, sizeof *f, cmpFace);
  return f;
}

static int sameMesh(const sl_Mesh *a, const sl_Mesh *b, int exactOrder, char *why, size_t whyCap) {
  if (a->vertexCount != b->vertexCount || a->faceCount != b->faceCount) {
    snprintf(why, whyCap, "counts differ: %u/%u vertices, %u/%u faces", a->vertexCount, b->vertexCount,
             a->faceCount, b->faceCount);
    return 1;
  }
  if (exactOrder) {
    if (memcmp(a->pos, b->pos, 12 * (size_t)a->vertexCount) ||
        memcmp(a->faceStart, b->faceStart, 4 * ((size_t)a->faceCount + 1)) ||
        memcmp(a->faceIndex, b->faceIndex, 4 * (size_t)a->faceStart[a->faceCount])) {
      snprintf(why, whyCap, "arrays differ (with --keep-order the decoded arrays must equal the input)");
      return 1;
    }
    return 0;
  }
  int rc = 0;
  size_t n3 = 3 * (size_t)a->vertexCount;
  int32_t *pa = malloc(n3 * 4), *pb = malloc(n3 * 4);
  cmp_Mesh ma = {a->pos, a->faceStart, a->faceIndex}, mb = {b->pos, b->faceStart, b->faceIndex};
  cmp_Face *fa = canonFaces(&ma, a->faceCount), *fb = canonFaces(&mb, b->faceCount);
  if (!pa || !pb || !fa || !fb) {
    snprintf(why, whyCap, "out of memory");
    rc = 1;
    goto done;
  }
  memcpy(pa, a->pos, n3 * 4);
  memcpy(pb, b->pos, n3 * 4);
  qsort(pa, a->vertexCount, 12, cmpPos3);
  qsort(pb, b->vertexCount, 12, cmpPos3);
  if (memcmp(pa, pb, n3 * 4)) {
    snprintf(why, whyCap, "vertex coordinates differ");
    rc = 1;
    goto done;
  }
  for (uint32_t j = 0; j < a->faceCount; j++)
    if (cmpFace(&fa[j], &fb[j])) {
      snprintf(why, whyCap, "faces differ (as oriented cycles of positions)");
      rc = 1;
      goto done;
    }
done:
  free(pa);
  free(pb);
  free(fa);
  free(fb);
  return rc;
}

static void printEncodeInfo(FILE *f, const sl_encodeInfo *in, uint32_t nv) {
  fprintf(f, "topology %s, %d levels, %u -> %u vertices\n", topoName(in->topology), in->levels,
          in->vertexCount[0], in->vertexCount[in->levels]);
  fprintf(f, "  header %zu B, base %zu B", in->headerBytes, in->baseBytes);
  if (in->orderBytes) fprintf(f, ", vertex/face order %zu B", in->orderBytes);
  fprintf(f, "\n");
  for (int k = 0; k < in->levels; k++)
    fprintf(f, "  level %2d  %-12s %8u vertices %9zu B%s\n", k + 1, sl_schemeName(in->scheme[k]),
            in->vertexCount[k + 1], in->levelBytes[k],
            in->levelShear[k] == SL_FORM_DETAIL ? "  (normal shear of details)"
            : in->levelShear[k] ? "  (normal shear of residuals)" : "");
  size_t coefBytes = in->baseBytes;
  for (int k = 0; k < in->levels; k++) coefBytes += in->levelBytes[k];
  fprintf(f, "  base + levels %zu B; order-0 entropy of the same coefficients %.0f B (coded: %.1f%% smaller)\n",
          coefBytes, in->order0Bytes, 100.0 * (1.0 - (double)coefBytes / in->order0Bytes));
  size_t detailBytes = coefBytes - in->baseBytes;
  if (in->levels)
    fprintf(f, "  levels %zu B; order-0 entropy of the details %.0f B (coded: %.1f%% smaller)\n", detailBytes,
            in->order0DetailBytes, 100.0 * (1.0 - (double)detailBytes / in->order0DetailBytes));
  fprintf(f, "  total %zu B = %.3f bits/vertex\n", in->totalBytes, 8.0 * (double)in->totalBytes / nv);
}

static int parseScheme(const char *cmd, const char *s, int *out) {
  int v = sl_schemeFromName(s);
  if (v < 0) return cli_fail(cmd, "unknown scheme '%s' (auto, linear, cubic, quintic, loop, cc, ds, interp-quad, interp-tri, interp-dual)", s);
  *out = v;
  return 0;
}
static int parseTopo(const char *cmd, const char *s, int *out) {
  if (!strcmp(s, "quad")) *out = SL_TOPO_QUAD;
  else if (!strcmp(s, "tri")) *out = SL_TOPO_TRI;
  else if (!strcmp(s, "dual")) *out = SL_TOPO_DUAL;
  else if (!strcmp(s, "any")) *out = SL_TOPO_ANY;
  else return cli_fail(cmd, "unknown topology '%s' (quad, tri, dual, any)", s);
  return 0;
}

/* ---- encode ------------------------------------------------------------------------------------------ */
static void encodeUsage(FILE *f) {
  fprintf(f, "usage: sublift encode IN." CLI_MESH_EXT " -o OUT.slift [options]\n\n"
             "Detect the subdivision hierarchy of IN and compress it losslessly.\n"
             "  --scheme S     auto (default: per level, whatever codes smallest), linear, cubic, quintic,\n"
             "                 cc (Catmull-Clark), interp-quad (quad); loop, interp-tri (triangles);\n"
             "                 ds (Doo-Sabin), interp-dual (dual)\n"
             "  --topology T   quad, tri, dual or any (default: the topology with most levels)\n"
             "  --levels N     use at most N levels (default %d)\n"
             "  --bits Q       quantize float input to Q bits over its bounding box\n"
             "  --step S       quantize float input with step S\n"
             "  --keep-order   also store the vertex and face order (decode reproduces the input arrays)\n"
             "  --best         with --scheme auto: slower, exhaustive search\n"
             "  --shear M      auto (default: per level, where smaller), on, off: code details in frames\n"
             "                 sheared along the coarse surface normal (docs/FORMAT.md, Normal shear), by\n"
             "                 the lead axis's residual or detail, whichever is smaller; residual, detail:\n"
             "                 on, in that form\n"
             "  -q             quiet\n", SL_MAX_LEVELS);
}

int cmd_encode(int argc, char **argv) {
  const char *in = NULL, *out = NULL;
  int bits = 0, quiet = 0;
  double step = 0;
  sl_cParams p;
  sl_defaultCParams(&p);
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) { encodeUsage(stdout); return 0; }
    else if (!strcmp(a, "-o") && more) out = argv[++i];
    else if (!strcmp(a, "--scheme") && more) { if (parseScheme("encode", argv[++i], &p.scheme)) return 2; }
    else if (!strcmp(a, "--topology") && more) { if (parseTopo("encode", argv[++i], &p.topology)) return 2; }
    else if (!strcmp(a, "--levels") && more) { if (cli_parseInt("encode", a, argv[++i], 1, SL_MAX_LEVELS, &p.maxLevels)) return 2; }
    else if (!strcmp(a, "--bits") && more) { if (cli_parseInt("encode", a, argv[++i], 1, 24, &bits)) return 2; }
    else if (!strcmp(a, "--step") && more) {
      char *end;
      step = strtod(argv[++i], &end);
      if (*end || !(step > 0)) return cli_fail("encode", "--step needs a positive number"), 2;
    }
    else if (!strcmp(a, "--keep-order")) p.keepOrder = 1;
    else if (!strcmp(a, "--best")) p.best = 1;
    else if (!strcmp(a, "--shear") && more) {
      const char *m = argv[++i];
      if (!strcmp(m, "auto")) p.shear = SL_SHEAR_AUTO;
      else if (!strcmp(m, "on")) p.shear = SL_SHEAR_ON;
      else if (!strcmp(m, "off")) p.shear = SL_SHEAR_OFF;
      else if (!strcmp(m, "residual")) p.shear = SL_SHEAR_RESIDUAL;
      else if (!strcmp(m, "detail")) p.shear = SL_SHEAR_DETAIL;
      else return cli_fail("encode", "unknown --shear mode '%s' (auto, on, off, residual, detail)", m), 2;
    }
    else if (!strcmp(a, "-q")) quiet = 1;
    else if (a[0] == '-' && a[1]) return cli_fail("encode", "unknown or incomplete option '%s' (see sublift encode --help)", a), 2;
    else if (!in) in = a;
    else return cli_fail("encode", "more than one input file"), 2;
  }
  if (!in || !out) return cli_fail("encode", "need an input mesh and -o OUT.slift (see sublift encode --help)"), 2;
  if (bits && step > 0) return cli_fail("encode", "give --bits or --step, not both"), 2;
  mesh_Mesh m;
  if (loadMesh("encode", in, bits, step, &m)) return 1;
  sl_Mesh s;
  cli_viewMesh(&s, &m);
  void *buf = NULL;
  size_t n = 0;
  sl_encodeInfo info;
  char why[512] = "";
  double t0 = seconds();
  int rc = sl_compressAlloc(&buf, &n, &s, &p, &info, why, sizeof why);
  double t1 = seconds();
  if (rc < 0) {
    mesh_free(&m);
    return cli_fail("encode", "%s: %s", in, why);
  }
  char werr[512];
  int wr = writeFile(out, buf, n, werr, sizeof werr);
  free(buf);
  if (wr) {
    mesh_free(&m);
    return cli_fail("encode", "%s", werr);
  }
  if (!quiet) {
    fprintf(stderr, "%s -> %s: %u vertices, %u faces, %.1f ms\n", in, out, m.nv, m.nf, 1e3 * (t1 - t0));
    printEncodeInfo(stderr, &info, m.nv);
  }
  mesh_free(&m);
  return 0;
}

/* ---- decode ------------------------------------------------------------------------------------------ */
static void decodeUsage(FILE *f) {
  fprintf(f, "usage: sublift decode IN.slift -o OUT." CLI_MESH_EXT " [--level K] [--int] [--threads N]\n\n"
             "Decode a stream. The output format follows the extension (PLY: binary). Coordinates are\n"
             "integers, written as floats (origin + step * i) when the stream carries a quantization,\n"
             "unless --int is given (PLY keeps the quantization in a comment).\n"
#ifdef SL_HAVE_GLTF
             "glTF (.glb binary, .gltf text) holds triangles: polygons are split into fans. The integers are\n"
             "stored as float32 (exact) and the quantization as the node's translation and scale.\n"
#endif
             "  --level K   decode only levels 0..K and write level K's true-scale preview (floats)\n"
             "  --threads N 1: decode on one thread; 2: a second thread builds the Loop levels' weights\n"
             "              (default: 2 when two CPUs are usable and the Loop levels are not tiny).\n"
             "              The output is the same.\n");
}

/* Progressive decode up to `level`; fills m (float preview for level < L, integers at L). */
static int decodeLevel(const uint8_t *buf, size_t n, int level, const sl_dParams *dp, mesh_Mesh *m, int *levels,
                       char *why, size_t whyCap) {
  sl_DCtx *d = sl_createDCtx(dp);
  if (!d) return snprintf(why, whyCap, "out of memory"), -1;
  int rc = sl_feed(d, buf, n);
  sl_Level lv;
  int got = 0;
  while (rc >= 0 && (rc = sl_nextLevel(d, &lv)) == SL_OK) {
    *levels = lv.levels;
    if (lv.level == level || (lv.level == lv.levels && level > lv.levels)) { got = 1; break; }
  }
  if (!got) {
    snprintf(why, whyCap, "%s", rc == SL_AGAIN ? "stream truncated before that level" : sl_errorName(rc));
    sl_freeDCtx(d);
    return -1;
  }
  memset(m, 0, sizeof *m);
  m->nv = lv.vertexCount;
  m->nf = lv.faceCount;
  m->fpos = malloc(3 * (size_t)m->nv * sizeof *m->fpos);
  m->faceStart = malloc(((size_t)m->nf + 1) * sizeof *m->faceStart);
  m->faceIdx = malloc((size_t)lv.faceStart[m->nf] * sizeof *m->faceIdx);
  if (!m->fpos || !m->faceStart || !m->faceIdx) {
    mesh_free(m);
    sl_freeDCtx(d);
    return snprintf(why, whyCap, "out of memory"), -1;
  }
  sl_frameInfo fi;
  sl_getFrameInfo(&fi, buf, n);
  for (size_t i = 0; i < 3 * (size_t)m->nv; i++)
    m->fpos[i] = fi.hasQuant ? fi.origin[i % 3] + fi.step * lv.preview[i] : lv.preview[i];
  memcpy(m->faceStart, lv.faceStart, ((size_t)m->nf + 1) * sizeof *m->faceStart);
  memcpy(m->faceIdx, lv.faceIndex, (size_t)lv.faceStart[m->nf] * sizeof *m->faceIdx);
  sl_freeDCtx(d);
  return 0;
}

int cmd_decode(int argc, char **argv) {
  const char *in = NULL, *out = NULL;
  int level = -1, asInt = 0;
  sl_dParams dp;
  sl_defaultDParams(&dp);
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) { decodeUsage(stdout); return 0; }
    else if (!strcmp(a, "-o") && i + 1 < argc) out = argv[++i];
    else if (!strcmp(a, "--threads") && i + 1 < argc) { if (cli_parseInt("decode", a, argv[++i], 1, 2, &dp.threads)) return 2; }
    else if (!strcmp(a, "--level") && i + 1 < argc) { if (cli_parseInt("decode", a, argv[++i], 0, SL_MAX_LEVELS, &level)) return 2; }
    else if (!strcmp(a, "--int")) asInt = 1;
    else if (a[0] == '-' && a[1]) return cli_fail("decode", "unknown or incomplete option '%s' (see sublift decode --help)", a), 2;
    else if (!in) in = a;
    else return cli_fail("decode", "more than one input file"), 2;
  }
  if (!in || !out) return cli_fail("decode", "need an input stream and -o OUT.{ply,obj,off} (see sublift decode --help)"), 2;
  uint8_t *buf;
  size_t n;
  sl_frameInfo fi;
  int rc = readStream("decode", in, &buf, &n, &fi);
  if (rc) return rc;
  mesh_Mesh m;
  memset(&m, 0, sizeof m);
  if (level >= 0 && level < (int)fi.levels) {
    int L;
    char why[512];
    if (decodeLevel(buf, n, level, &dp, &m, &L, why, sizeof why)) {
      free(buf);
      return cli_fail("decode", "%s: %s", in, why);
    }
  } else {
    sl_Mesh s;
    rc = sl_decompress(&s, buf, n, &dp);
    if (rc < 0) {
      free(buf);
      return cli_fail("decode", "%s: %s", in, sl_errorName(rc));
    }
    cli_takeMesh(&m, &s);
  }
  free(buf);
  mesh_WriteOpts wo;
  memset(&wo, 0, sizeof wo);
  wo.asFloat = m.ipos && m.hasQuant && !asInt;
  mesh_Err err = {{0}};
  rc = cli_writeMesh(&m, out, &wo, &err);
  mesh_free(&m);
  if (rc < 0) return cli_fail("decode", "%s", err.msg);
  return 0;
}

/* ---- verify ------------------------------------------------------------------------------------------ */
int cmd_verify(int argc, char **argv) {
  if (argc == 2 && (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))) {
    printf("usage: sublift verify MESH STREAM.slift\n\n"
           "Decode STREAM and check that it equals MESH: every coordinate and every face (as an oriented\n"
           "cycle), up to vertex and face order, or array for array if the stream kept the order.\n"
           "Float MESH files are quantized with the stream's origin and step first.\n");
    return 0;
  }
  if (argc != 3) return cli_fail("verify", "usage: sublift verify MESH STREAM.slift"), 2;
  uint8_t *buf;
  size_t n;
  char why[512];
  if (readFile(argv[2], &buf, &n, why, sizeof why)) return cli_fail("verify", "%s", why);
  sl_Mesh dec;
  int rc = sl_decompress(&dec, buf, n, NULL);
  sl_frameInfo fi;
  sl_getFrameInfo(&fi, buf, n);
  free(buf);
  if (rc < 0) return cli_fail("verify", "%s: %s", argv[2], sl_errorName(rc));
  mesh_Mesh m;
  mesh_Err err = {{0}};
  memset(&m, 0, sizeof m);
  if (cli_readMesh(&m, argv[1], &err) < 0) {
    sl_freeMesh(&dec);
    return cli_fail("verify", "%s", err.msg);
  }
  if (!m.ipos) { /* re-quantize with the stream's grid */
    if (!dec.hasQuant) {
      mesh_free(&m);
      sl_freeMesh(&dec);
      return cli_fail("verify", "%s has float coordinates but the stream has no quantization", argv[1]);
    }
    m.ipos = malloc(3 * (size_t)m.nv * sizeof *m.ipos);
    if (!m.ipos) return cli_fail("verify", "out of memory");
    for (size_t i = 0; i < 3 * (size_t)m.nv; i++) {
      double q = (m.fpos[i] - dec.origin[i % 3]) / dec.step;
      m.ipos[i] = (int32_t)(q < 0 ? q - 0.5 : q + 0.5);
    }
  }
  sl_Mesh s;
  cli_viewMesh(&s, &m);
  rc = sameMesh(&s, &dec, fi.keepOrder, why, sizeof why);
  if (!rc) printf("OK: %u vertices and %u faces match exactly%s\n", m.nv, m.nf, fi.keepOrder ? " (same order)" : "");
  mesh_free(&m);
  sl_freeMesh(&dec);
  return rc ? cli_fail("verify", "MISMATCH: %s", why) : 0;
}

/* ---- info for streams -------------------------------------------------------------------------------- */
int cmd_infoStream(const char *path) {
  uint8_t *buf;
  size_t n;
  sl_frameInfo fi;
  int rc = readStream("info", path, &buf, &n, &fi);
  if (rc) return rc;
  printf("file:         %s (%zu bytes)\n", path, n);
  printf("format:       sublift stream, version %u\n", fi.formatVersion);
  printf("topology:     %s, %u levels%s\n", topoName((int)fi.topology), fi.levels,
         fi.keepOrder ? ", vertex/face order stored" : "");
  if (fi.hasQuant)
    printf("quantization: origin (%.17g, %.17g, %.17g), step %.17g\n", fi.origin[0], fi.origin[1], fi.origin[2], fi.step);
  printf("header:       %zu bytes\n", fi.headerSize);
  for (uint32_t k = 0; k <= fi.levels; k++)
    printf("level %2u:     %9u vertices %9u faces  %s\n", k, fi.vertexCount[k], fi.faceCount[k],
           k ? sl_schemeName(fi.scheme[k - 1]) : "(base)");
  sl_Mesh m;
  double t0 = seconds();
  rc = sl_decompress(&m, buf, n, NULL);
  double t1 = seconds();
  free(buf);
  if (rc < 0) return cli_fail("info", "%s: %s", path, sl_errorName(rc));
  printf("decodes:      OK in %.2f ms, %.3f bits/vertex\n", 1e3 * (t1 - t0), 8.0 * (double)n / m.vertexCount);
  sl_freeMesh(&m);
  return 0;
}

/* ---- demo: the main job ------------------------------------------------------------------------------ */
int cmd_demo(int argc, char **argv) {
  const char *preset = "two-blobs", *keep = NULL;
  int levels = 5, scheme = SL_SCHEME_AUTO, normal = -1; /* -1: sublift remesh's default */
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      printf("usage: sublift demo [--preset two-blobs|five-blobs] [--levels L] [--scheme S] [--normal N|all] [-o DIR]\n\n"
             "The main job on a built-in isosurface: remesh the preset (quad topology, or the topology of\n"
             "--scheme), encode, decode, verify every coordinate and face, and print the sizes. --normal: a\n"
             "normal remesh of the finest N levels (sublift remesh --normal, without its distance check);\n"
             "default: sublift remesh's (the finest two levels, dual one); 0: the smooth remesh.\n"
             "-o DIR keeps mesh and stream there.\n");
      return 0;
    } else if (!strcmp(a, "--preset") && i + 1 < argc) preset = argv[++i];
    else if (!strcmp(a, "--normal") && i + 1 < argc) {
      if (!strcmp(argv[++i], "all")) normal = 8;
      else if (cli_parseInt("demo", a, argv[i], 0, 8, &normal)) return 2;
    }
    else if (!strcmp(a, "--levels") && i + 1 < argc) { if (cli_parseInt("demo", a, argv[++i], 1, 8, &levels)) return 2; }
    else if (!strcmp(a, "--scheme") && i + 1 < argc) { if (parseScheme("demo", argv[++i], &scheme)) return 2; }
    else if (!strcmp(a, "-o") && i + 1 < argc) keep = argv[++i];
    else return cli_fail("demo", "unknown or incomplete option '%s'", a), 2;
  }
  int topo = scheme == SL_SCHEME_AUTO ? SL_TOPO_QUAD : 0;
  if (!topo) {
    topo = sl_topologyOfScheme(scheme);
  }
  if (normal < 0) normal = rm_defaultNormal((lift_Topology)topo, levels);
  mesh_Mesh m;
  mesh_Err err = {{0}};
  memset(&m, 0, sizeof m);
  double t0 = seconds();
  if (rm_presetMeshNormal(preset, (lift_Topology)topo, levels, normal, &m, NULL, &err) < 0)
    return cli_fail("demo", "%s", err.msg);
  double t1 = seconds();
  char how[64] = " (the smooth remesh)";
  if (normal) snprintf(how, sizeof how, " (the finest %d normal)", normal < levels ? normal : levels);
  printf("sublift demo: %s isosurface, %s topology, %d levels%s: %u vertices, %u faces (remeshed in %.0f ms)\n",
         preset, topoName(topo), levels, how, m.nv, m.nf, 1e3 * (t1 - t0));
  sl_Mesh s;
  cli_viewMesh(&s, &m);
  sl_cParams p;
  sl_defaultCParams(&p);
  p.scheme = scheme;
  p.topology = topo;
  void *buf = NULL;
  size_t n = 0;
  sl_encodeInfo info;
  char why[512] = "";
  t0 = seconds();
  int rc = sl_compressAlloc(&buf, &n, &s, &p, &info, why, sizeof why);
  t1 = seconds();
  if (rc < 0) {
    mesh_free(&m);
    return cli_fail("demo", "encode: %s", why);
  }
  sl_Mesh dec;
  double t2 = seconds();
  rc = sl_decompress(&dec, buf, n, NULL);
  double t3 = seconds();
  if (rc < 0) {
    free(buf);
    mesh_free(&m);
    return cli_fail("demo", "decode: %s", sl_errorName(rc));
  }
  int bad = sameMesh(&s, &dec, 0, why, sizeof why);
  void *ply = NULL;
  size_t plyN = 0;
  mesh_writeMem(&m, NULL, &ply, &plyN, &err);
  printf("encode %.1f ms, decode %.1f ms\n", 1e3 * (t1 - t0), 1e3 * (t3 - t2));
  printEncodeInfo(stdout, &info, m.nv);
  printf("sizes:\n");
  printf("  raw coordinates (3 x int32)   %9zu B\n", 12 * (size_t)m.nv);
  if (ply) printf("  binary PLY with faces         %9zu B\n", plyN);
  printf("  sublift (everything counted)  %9zu B  %.3f bits/vertex  (%.1fx smaller than the PLY)\n", n,
         8.0 * (double)n / m.nv, ply ? (double)plyN / (double)n : 0.0);
  if (!strcmp(preset, "two-blobs") && levels == 5 && topo == SL_TOPO_QUAD)
    printf("  for reference, the smooth remesh (--normal 0): Bertram et al. cubic, coefficients only: 11.8 KB;\n"
           "  draco -cl 10: 20983 B\n");
  printf("verify: %s\n", bad ? why : "OK, every coordinate and every face decoded exactly");
  if (keep) { /* files asked for and not written: a failure, not a note */
    char path[4096], werr[512];
    snprintf(path, sizeof path, "%s/%s.ply", keep, preset);
    if (mesh_write(&m, path, NULL, &err) < 0) fprintf(stderr, "sublift demo: %s\n", err.msg), bad = 1;
    snprintf(path, sizeof path, "%s/%s.slift", keep, preset);
    if (writeFile(path, buf, n, werr, sizeof werr)) fprintf(stderr, "sublift demo: %s\n", werr), bad = 1;
  }
  free(ply);
  free(buf);
  sl_freeMesh(&dec);
  mesh_free(&m);
  return bad ? 1 : 0;
}
