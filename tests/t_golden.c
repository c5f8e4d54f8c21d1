/* t_golden.c -- golden streams (tests/golden), streams that must be rejected (tests/golden-errors) and the
 * committed fuzz corpus seeds.
 *  - Each golden stream decodes to the mesh whose hash tests/golden/hashes.txt records, and re-encoding
 *    that mesh -- and the two-blobs preset it came from -- with the recorded options gives the identical
 *    bytes, so any change of the format or of the encoder's choices is noticed.
 *  - Every proper prefix, in an exact-size heap buffer, is SL_ERR_TRUNCATED for the one-shot decoder, and
 *    the progressive decoder yields exactly the levels whose blocks the prefix holds.
 *  - Tiny decoder limits are SL_ERR_LIMIT, never an allocation beyond them (checked under ASan).
 *  - tests/golden-errors/CODE-what.slft must fail with SL_ERR_CODE, one-shot and progressive.
 * `t_golden --update` (make golden-update) rewrites all of these; run it only for a deliberate format change. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <string.h>
#include "fuzz/fuzz_util.h"
#include "mesh_hier.h"
#include "remesh.h"
#include "sublift.h"
#include "test.h"
#include "t_slview.h"

#define GOLDEN_DIR "tests/golden"
#define ERRORS_DIR "tests/golden-errors"
#define SEEDS_DIR "tests/fuzz/corpus"

typedef struct {
  const char *name;
  lift_Topology topo;
  int scheme, keepOrder;
} g_Case;
static const g_Case k_cases[] = {
  {"two-blobs-quad-auto", LIFT_TOPO_QUAD, SL_SCHEME_AUTO, 0},
  {"two-blobs-quad-cubic", LIFT_TOPO_QUAD, SL_SCHEME_CUBIC, 0},
  {"two-blobs-quad-cc-keep", LIFT_TOPO_QUAD, SL_SCHEME_CATMULL_CLARK, 1},
  {"two-blobs-quad-interp", LIFT_TOPO_QUAD, SL_SCHEME_INTERP_QUAD, 0}, /* rounding offsets, edge and face points */
  {"two-blobs-tri-auto", LIFT_TOPO_TRI, SL_SCHEME_AUTO, 0},
  {"two-blobs-tri-loop", LIFT_TOPO_TRI, SL_SCHEME_LOOP, 0},
  {"two-blobs-tri-interp", LIFT_TOPO_TRI, SL_SCHEME_INTERP_TRI, 0},
  {"two-blobs-dual-auto", LIFT_TOPO_DUAL, SL_SCHEME_AUTO, 0},
  {"two-blobs-dual-ds", LIFT_TOPO_DUAL, SL_SCHEME_DOO_SABIN, 0},
  {"two-blobs-dual-interp", LIFT_TOPO_DUAL, SL_SCHEME_INTERP_DUAL, 0},
};
#define N_CASES (sizeof k_cases / sizeof k_cases[0])
#define G_LEVELS 3

/* ---- files ---------------------------------------------------------------------------------------------- */
static uint8_t *g_read(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long len = ftell(f);
  fseek(f, 0, SEEK_SET);
  uint8_t *b = len >= 0 ? malloc(len ? (size_t)len : 1) : NULL; /* exact size */
  if (b && fread(b, 1, (size_t)len, f) != (size_t)len) {
    free(b);
    b = NULL;
  }
  fclose(f);
  *n = (size_t)len;
  return b;
}
static int g_write(const char *path, const void *p, size_t n) {
  FILE *f = fopen(path, "wb");
  if (!f) return -1;
  int ok = fwrite(p, 1, n, f) == n;
  return fclose(f) == 0 && ok ? 0 : -1;
}

/* FNV-1a 64 over the decoded mesh, integers little-endian, doubles as their IEEE bits. */
static uint64_t g_fnv(uint64_t h, const void *p, size_t n) {
  const uint8_t *b = p;
  for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * 0x100000001b3ULL;
  return h;
}
static uint64_t g_fnv32(uint64_t h, uint32_t v) {
  uint8_t b[4] = {(uint8_t)v, (uint8_t)(v >> 8), (uint8_t)(v >> 16), (uint8_t)(v >> 24)};
  return g_fnv(h, b, 4);
}
static uint64_t g_hash(const sl_Mesh *m) {
  uint64_t h = 0xcbf29ce484222325ULL;
  h = g_fnv32(h, m->vertexCount);
  h = g_fnv32(h, m->faceCount);
  for (size_t i = 0; i < 3 * (size_t)m->vertexCount; i++) h = g_fnv32(h, (uint32_t)m->pos[i]);
  for (size_t i = 0; i <= m->faceCount; i++) h = g_fnv32(h, m->faceStart[i]);
  for (size_t i = 0; i < m->faceStart[m->faceCount]; i++) h = g_fnv32(h, m->faceIndex[i]);
  h = g_fnv32(h, (uint32_t)m->hasQuant);
  if (m->hasQuant)
    for (int c = 0; c < 4; c++) {
      double d = c < 3 ? m->origin[c] : m->step;
      uint64_t u;
      memcpy(&u, &d, 8);
      h = g_fnv32(g_fnv32(h, (uint32_t)u), (uint32_t)(u >> 32));
    }
  return h;
}

static int g_encode(const sl_Mesh *m, const g_Case *c, uint8_t **buf, size_t *n, sl_encodeInfo *info) {
  sl_cParams p;
  sl_defaultCParams(&p);
  p.scheme = c->scheme;
  p.topology = c->topo;
  p.keepOrder = c->keepOrder;
  char why[256] = "";
  void *b = NULL;
  int rc = sl_compressAlloc(&b, n, m, &p, info, why, sizeof why);
  if (rc < 0) fprintf(stderr, "%s: encode: %s\n", c->name, why);
  *buf = b;
  return rc;
}

/* ---- header rewriting for the error streams (FORMAT.md#header) --------------------------------------------- */
static uint32_t g_crc(const uint8_t *p, size_t n) { /* bitwise, independent of the codec's table */
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; i++) {
    c ^= p[i];
    for (int b = 0; b < 8; b++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1)));
  }
  return c ^ 0xffffffffu;
}
static void g_put32(uint8_t *p, uint32_t v) {
  for (int b = 0; b < 4; b++) p[b] = (uint8_t)(v >> (8 * b));
}
/* Header from fi (with fi->levels schemes and counts), CRC recomputed. Returns its size. */
static size_t g_header(uint8_t *p, const sl_frameInfo *fi, int version) {
  size_t n = 0;
  memcpy(p, "SLFT", 4);
  n = 4;
  p[n++] = (uint8_t)version;
  p[n++] = (uint8_t)fi->flags;
  p[n++] = (uint8_t)fi->topology;
  p[n++] = (uint8_t)fi->levels;
  for (uint32_t k = 0; k < fi->levels && k < SL_MAX_LEVELS; k++) p[n++] = (uint8_t)fi->scheme[k];
  for (uint32_t k = 0; k <= fi->levels && k <= SL_MAX_LEVELS; k++) {
    uint32_t v[3] = {fi->vertexCount[k], fi->faceCount[k], fi->cornerCount[k]};
    for (int i = 0; i < 3; i++) {
      while (v[i] >= 0x80) { p[n++] = (uint8_t)(v[i] | 0x80); v[i] >>= 7; }
      p[n++] = (uint8_t)v[i];
    }
  }
  if (fi->flags & 1)
    for (int c = 0; c < 4; c++) {
      double d = c < 3 ? fi->origin[c] : fi->step;
      uint64_t u;
      memcpy(&u, &d, 8);
      g_put32(p + n, (uint32_t)u);
      g_put32(p + n + 4, (uint32_t)(u >> 32));
      n += 8;
    }
  g_put32(p + n, g_crc(p, n));
  return n + 4;
}
/* stream with its header replaced by a rewritten one */
static uint8_t *g_reheader(const uint8_t *s, size_t n, const sl_frameInfo *fi, int version, size_t *outN) {
  uint8_t h[1200];
  size_t hn = g_header(h, fi, version);
  uint8_t *o = malloc(hn + n);
  memcpy(o, h, hn);
  memcpy(o + hn, s + fi->headerSize, n - fi->headerSize);
  *outN = hn + n - fi->headerSize;
  return o;
}

typedef struct {
  const char *name;
  int code;
} g_ErrName;
static const g_ErrName k_errNames[] = {{"TRUNCATED", SL_ERR_TRUNCATED}, {"CORRUPT", SL_ERR_CORRUPT},
                                       {"VERSION", SL_ERR_VERSION},     {"LIMIT", SL_ERR_LIMIT},
                                       {"TRAILING", SL_ERR_TRAILING}};

static int g_writeError(t_Counts *tc, const char *code, const char *what, const uint8_t *p, size_t n) {
  char path[512];
  snprintf(path, sizeof path, "%s/%s-%s.slft", ERRORS_DIR, code, what);
  int rc = g_write(path, p, n);
  CHECKF(tc, rc == 0, "cannot write %s", path);
  return rc;
}

/* Hostile variants of one golden stream (quad, auto). */
static void g_makeErrors(t_Counts *tc, const uint8_t *s, size_t n, const sl_encodeInfo *info) {
  sl_frameInfo fi;
  CHECK(tc, sl_getFrameInfo(&fi, s, n) == SL_OK);
  size_t hs = fi.headerSize, baseEnd = info->headerBytes + info->baseBytes;
  uint8_t *t = malloc(2 * n + 64);
  size_t m;
  g_writeError(tc, "TRUNCATED", "empty", s, 0);
  g_writeError(tc, "TRUNCATED", "magic-only", s, 4);
  g_writeError(tc, "TRUNCATED", "header-cut", s, hs - 3);
  g_writeError(tc, "TRUNCATED", "header-only", s, hs);
  g_writeError(tc, "TRUNCATED", "base-half", s, hs + (baseEnd - hs) / 2);
  g_writeError(tc, "TRUNCATED", "after-base", s, baseEnd);
  g_writeError(tc, "TRUNCATED", "last-byte", s, n - 1);
  memcpy(t, s, n);
  t[n] = 0;
  g_writeError(tc, "TRAILING", "zero-byte", t, n + 1);
  memcpy(t + n, s, n);
  g_writeError(tc, "TRAILING", "two-frames", t, 2 * n);
  memcpy(t, s, n);
  t[3] = 'X';
  g_writeError(tc, "VERSION", "magic", t, n);
  g_writeError(tc, "VERSION", "text", (const uint8_t *)"ply\nformat ascii 1.0\n", 21);
  uint8_t *r = g_reheader(s, n, &fi, SL_FORMAT_VERSION + 1, &m);
  g_writeError(tc, "VERSION", "version-next", r, m);
  free(r);
  r = g_reheader(s, n, &fi, SL_FORMAT_VERSION - 1, &m); /* the previous version, 3: no frames of the details */
  g_writeError(tc, "VERSION", "version-previous", r, m);
  free(r);
  r = g_reheader(s, n, &fi, 0, &m);
  g_writeError(tc, "VERSION", "version-0", r, m);
  free(r);
  memcpy(t, s, n);
  t[hs - 1] ^= 0x10;
  g_writeError(tc, "CORRUPT", "header-crc", t, n);
  memcpy(t, s, n);
  t[hs + 8] ^= 0x01;
  g_writeError(tc, "CORRUPT", "base-payload-bit", t, n);
  memcpy(t, s, n);
  t[baseEnd + 6] ^= 0x80;
  g_writeError(tc, "CORRUPT", "level1-payload-bit", t, n);
  memcpy(t, s, n);
  t[n - 1] ^= 0x01;
  g_writeError(tc, "CORRUPT", "last-crc-bit", t, n);
  sl_frameInfo g = fi;
  g.flags |= 4;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "reserved-flag", r, m);
  free(r);
  g = fi;
  g.scheme[0] = SL_SCHEME_LOOP;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "scheme-on-wrong-topology", r, m);
  free(r);
  g = fi;
  g.scheme[0] = 99;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "unknown-scheme", r, m);
  free(r);
  g = fi;
  g.topology = 4;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "topology-4", r, m);
  free(r);
  g = fi;
  g.vertexCount[1]++;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "vertex-count-mismatch", r, m);
  free(r);
  g = fi;
  g.faceCount[0]++;
  g.cornerCount[0] += 4;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "base-face-count-mismatch", r, m);
  free(r);
  g = fi;
  g.vertexCount[0] = 0;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "zero-vertices", r, m);
  free(r);
  g = fi;
  g.cornerCount[0] = 2 * g.faceCount[0];
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "two-corner-faces", r, m);
  free(r);
  g = fi;
  g.vertexCount[2] = g.vertexCount[1];
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "vertices-not-increasing", r, m);
  free(r);
  g = fi;
  g.faceCount[3] = 3 * g.vertexCount[3] + 1; /* within the limit, but no refined level has that many faces */
  g.cornerCount[3] = 4 * g.faceCount[3];
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "CORRUPT", "faces-beyond-vertices", r, m);
  free(r);
  g = fi;
  g.levels = 2; /* drops level 3: its block then trails a complete two-level frame */
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "TRAILING", "fewer-levels", r, m);
  free(r);
  g = fi;
  g.vertexCount[3] = 1u << 27;
  g.faceCount[3] = 1u << 27;
  g.cornerCount[3] = 1u << 29;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "LIMIT", "2^27-vertices", r, m);
  free(r);
  g = fi;
  g.vertexCount[3] = 0xffffffffu;
  r = g_reheader(s, n, &g, SL_FORMAT_VERSION, &m);
  g_writeError(tc, "LIMIT", "2^32-vertices", r, m);
  free(r);
  /* huge base counts (within the default limit) and an 8-byte coded base block: rejected without
   * allocating for the counts (g_errors checks the allocations) */
  memset(&g, 0, sizeof g);
  g.topology = SL_TOPO_QUAD;
  g.vertexCount[0] = 1u << 26;
  g.faceCount[0] = (1u << 29) / 3;
  g.cornerCount[0] = 3 * g.faceCount[0];
  m = g_header(t, &g, SL_FORMAT_VERSION);
  t[m++] = 8;
  t[m++] = 0; /* mode: coded */
  memset(t + m, 0, 8);
  g_put32(t + m + 8, g_crc(t + m - 1, 9));
  g_writeError(tc, "CORRUPT", "base-counts-beyond-payload", t, m + 12);
  /* block mode 2 with a valid block CRC: the base block's mode byte follows its size varint */
  memcpy(t, s, n);
  uint32_t len = 0;
  size_t at = hs, vb = 0;
  do { len |= (uint32_t)(t[at] & 0x7f) << (7 * vb++); } while (t[at++] & 0x80);
  t[at] = 2;
  g_put32(t + at + 1 + len, g_crc(t + at, (size_t)len + 1));
  g_writeError(tc, "CORRUPT", "block-mode-2", t, n);
  free(t);
}

/* ---- update ------------------------------------------------------------------------------------------ */
static int g_update(void) {
  t_Counts tc = {0, 0};
  FILE *man = fopen(GOLDEN_DIR "/hashes.txt", "w");
  CHECKF(&tc, man != NULL, "cannot write %s/hashes.txt", GOLDEN_DIR);
  if (!man) return t_report("t_golden --update", &tc);
  fprintf(man, "# name bytes decoded-mesh-hash (FNV-1a 64, see tests/t_golden.c); regenerate: make golden-update\n");
  /* drop old error streams so renamed cases do not linger */
  DIR *dir = opendir(ERRORS_DIR);
  if (dir) {
    struct dirent *e;
    while ((e = readdir(dir)) != NULL) {
      size_t l = strlen(e->d_name);
      if (l > 5 && !strcmp(e->d_name + l - 5, ".slft")) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", ERRORS_DIR, e->d_name);
        remove(path);
      }
    }
    closedir(dir);
  }
  for (size_t i = 0; i < N_CASES; i++) {
    const g_Case *c = &k_cases[i];
    mesh_Mesh pm;
    mesh_Err err;
    memset(&pm, 0, sizeof pm);
    CHECKF(&tc, rm_presetMesh("two-blobs", c->topo, G_LEVELS, &pm, NULL, &err) == 0, "preset: %s", err.msg);
    sl_Mesh v = t_slView(&pm);
    uint8_t *buf;
    size_t n;
    sl_encodeInfo info;
    int rc = g_encode(&v, c, &buf, &n, &info);
    CHECK(&tc, rc == SL_OK);
    if (rc == SL_OK) {
      sl_Mesh d;
      CHECK(&tc, sl_decompress(&d, buf, n, NULL) == SL_OK);
      char path[512];
      snprintf(path, sizeof path, "%s/%s.slft", GOLDEN_DIR, c->name);
      CHECKF(&tc, g_write(path, buf, n) == 0, "cannot write %s", path);
      fprintf(man, "%s %zu %016llx\n", c->name, n, (unsigned long long)g_hash(&d));
      printf("%s: %zu bytes, %u vertices\n", c->name, n, d.vertexCount);
      if (i == 0) g_makeErrors(&tc, buf, n, &info);
      sl_freeMesh(&d);
      free(buf);
    }
    mesh_free(&pm);
  }
  CHECK(&tc, fclose(man) == 0);
  return t_report("t_golden --update", &tc);
}

/* ---- checks ------------------------------------------------------------------------------------------- */
/* Every proper prefix: one-shot SL_ERR_TRUNCATED, progressive yields exactly the complete levels. */
/* End of block k (k = 0: base) of a valid stream, parsed from the block sizes. */
static int g_blockEnds(const uint8_t *s, size_t n, size_t *ends, int *levels) {
  sl_frameInfo fi;
  if (sl_getFrameInfo(&fi, s, n) != SL_OK) return -1;
  size_t at = fi.headerSize;
  for (uint32_t k = 0; k <= fi.levels; k++) {
    uint32_t len = 0;
    int shift = 0;
    do {
      if (at >= n) return -1;
      len |= (uint32_t)(s[at] & 0x7f) << shift;
      shift += 7;
    } while (s[at++] & 0x80);
    at += 1 + (size_t)len + 4;
    ends[k] = at;
  }
  *levels = (int)fi.levels;
  return at <= n ? 0 : -1;
}

static void g_prefixes(t_Counts *tc, const char *name, const uint8_t *s, size_t n) {
  size_t ends[SL_MAX_LEVELS + 1];
  int levels = 0;
  CHECKF(tc, g_blockEnds(s, n, ends, &levels) == 0, "%s: cannot parse the block sizes", name);
  size_t badOne = 0, badProg = 0, firstBad = n;
  for (size_t len = 0; len < n; len++) {
    uint8_t *p = malloc(len ? len : 1);
    memcpy(p, s, len);
    sl_Mesh d;
    int rc = sl_decompress(&d, p, len, NULL);
    if (rc != SL_ERR_TRUNCATED) badOne++, firstBad = len < firstBad ? len : firstBad;
    if (rc >= 0) sl_freeMesh(&d);
    /* the progressive decoder fed the prefix in two pieces: its levels are those complete in the prefix;
     * checked at every prefix within 16 bytes of a block end, and at every 7th elsewhere (time) */
    int expect = 0, got = 0, ok = 1, near = len % 7 == 0;
    for (int k = 0; k <= levels; k++) {
      expect += ends[k] <= len;
      near |= len + 16 >= ends[k] && len <= ends[k] + 16;
    }
    if (!near) {
      free(p);
      continue;
    }
    sl_DCtx *dc = sl_createDCtx(NULL);
    sl_Level lv;
    rc = sl_feed(dc, p, len / 3);
    while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) ok &= lv.level == got++;
    if (rc >= 0) rc = sl_feed(dc, p + len / 3, len - len / 3);
    while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) ok &= lv.level == got++;
    ok &= rc == SL_AGAIN && got == expect && sl_endOfInput(dc) == SL_ERR_TRUNCATED;
    if (!ok) badProg++, firstBad = len < firstBad ? len : firstBad;
    sl_freeDCtx(dc);
    free(p);
  }
  CHECKF(tc, badOne == 0, "%s: %zu prefixes not SL_ERR_TRUNCATED one-shot (first at %zu)", name, badOne, firstBad);
  CHECKF(tc, badProg == 0, "%s: %zu prefixes decoded wrongly progressively (first at %zu)", name, badProg, firstBad);
}

static void g_limits(t_Counts *tc, const char *name, const uint8_t *s, size_t n) {
  sl_frameInfo fi;
  if (sl_getFrameInfo(&fi, s, n) != SL_OK) return;
  uint32_t vl = fi.vertexCount[fi.levels], v0 = fi.vertexCount[0];
  uint64_t limits[] = {1, 2, v0 - 1, v0, (uint64_t)vl - 1};
  for (size_t i = 0; i < sizeof limits / sizeof limits[0]; i++) {
    sl_dParams dp;
    sl_defaultDParams(&dp);
    dp.maxVertices = limits[i] ? limits[i] : 1;
    sl_Mesh d;
    int watch = fz_allocBegin();
    int rc = sl_decompress(&d, s, n, &dp);
    size_t peak = fz_allocEnd();
    CHECKF(tc, rc == SL_ERR_LIMIT, "%s: maxVertices %llu gave %s", name, (unsigned long long)dp.maxVertices,
           sl_errorName(rc));
    if (watch) CHECKF(tc, peak <= 2 * n + 65536, "%s: limit %llu, allocated %zu", name,
                      (unsigned long long)dp.maxVertices, peak);
    if (rc >= 0) sl_freeMesh(&d);
  }
  sl_dParams dp;
  sl_defaultDParams(&dp);
  dp.maxVertices = vl;
  sl_Mesh d;
  int watch = fz_allocBegin();
  int rc = sl_decompress(&d, s, n, &dp);
  size_t peak = fz_allocEnd();
  CHECKF(tc, rc == SL_OK, "%s: maxVertices = finest count gave %s", name, sl_errorName(rc));
  if (watch) CHECKF(tc, peak <= 64 * (size_t)vl + 2 * n + 65536 + FZ_DECODER_TABLES, "%s: largest allocation %zu for %u vertices", name,
                    peak, vl);
  if (rc >= 0) sl_freeMesh(&d);
}

static int g_errorCode(const char *file) {
  for (size_t i = 0; i < sizeof k_errNames / sizeof k_errNames[0]; i++) {
    size_t l = strlen(k_errNames[i].name);
    if (!strncmp(file, k_errNames[i].name, l) && file[l] == '-') return k_errNames[i].code;
  }
  return 0;
}

static void g_errors(t_Counts *tc) {
  DIR *dir = opendir(ERRORS_DIR);
  CHECKF(tc, dir != NULL, "cannot open %s", ERRORS_DIR);
  if (!dir) return;
  struct dirent *e;
  int files = 0;
  while ((e = readdir(dir)) != NULL) {
    size_t l = strlen(e->d_name);
    if (l < 6 || strcmp(e->d_name + l - 5, ".slft")) continue;
    int want = g_errorCode(e->d_name);
    CHECKF(tc, want != 0, "%s: no expected error code in the name", e->d_name);
    char path[512];
    snprintf(path, sizeof path, "%s/%s", ERRORS_DIR, e->d_name);
    size_t n;
    uint8_t *s = g_read(path, &n);
    CHECKF(tc, s != NULL, "cannot read %s", path);
    if (!s) continue;
    files++;
    sl_Mesh d;
    int watch = fz_allocBegin();
    int rc = sl_decompress(&d, s, n, NULL);
    size_t peak = fz_allocEnd();
    CHECKF(tc, rc == want, "%s: one-shot %s, expected %s", e->d_name, sl_errorName(rc), sl_errorName(want));
    /* the golden meshes are small: no rejected stream may make the decoder allocate much */
    if (watch) CHECKF(tc, peak <= 64 * n + (1u << 20), "%s: %zu-byte stream, %zu-byte allocation", e->d_name, n, peak);
    if (rc >= 0) sl_freeMesh(&d);
    /* progressive, whole input in one feed: the same code (truncation shows as SL_AGAIN + end of input) */
    sl_DCtx *dc = sl_createDCtx(NULL);
    sl_Level lv;
    rc = sl_feed(dc, s, n);
    while (rc >= 0 && (rc = sl_nextLevel(dc, &lv)) == SL_OK) {}
    if (rc == SL_AGAIN || rc == SL_DONE) rc = sl_endOfInput(dc);
    CHECKF(tc, rc == want, "%s: progressive %s, expected %s", e->d_name, sl_errorName(rc), sl_errorName(want));
    sl_freeDCtx(dc);
    free(s);
  }
  closedir(dir);
  CHECKF(tc, files >= 20, "only %d error streams in %s", files, ERRORS_DIR);
}

static void g_goldens(t_Counts *tc) {
  FILE *man = fopen(GOLDEN_DIR "/hashes.txt", "r");
  CHECKF(tc, man != NULL, "cannot read %s/hashes.txt (run from the repository root)", GOLDEN_DIR);
  if (!man) return;
  char line[512];
  int seen = 0;
  while (fgets(line, sizeof line, man)) {
    if (line[0] == '#') continue;
    char name[128];
    size_t bytes;
    unsigned long long want;
    if (sscanf(line, "%127s %zu %llx", name, &bytes, &want) != 3) continue;
    const g_Case *c = NULL;
    for (size_t i = 0; i < N_CASES; i++)
      if (!strcmp(k_cases[i].name, name)) c = &k_cases[i];
    CHECKF(tc, c != NULL, "%s: unknown golden case", name);
    if (!c) continue;
    seen++;
    char path[512];
    snprintf(path, sizeof path, "%s/%s.slft", GOLDEN_DIR, name);
    size_t n;
    uint8_t *s = g_read(path, &n);
    CHECKF(tc, s != NULL && n == bytes, "%s: missing or %zu bytes, expected %zu", path, s ? n : 0, bytes);
    if (!s) continue;
    sl_Mesh d;
    int rc = sl_decompress(&d, s, n, NULL);
    CHECKF(tc, rc == SL_OK, "%s: decode %s", name, sl_errorName(rc));
    if (rc == SL_OK) {
      uint64_t h = g_hash(&d);
      CHECKF(tc, h == want, "%s: decoded mesh hash %016llx, expected %016llx", name, (unsigned long long)h, want);
      g_prefixes(tc, name, s, n);
      g_limits(tc, name, s, n);
      sl_freeMesh(&d);
    }
    /* and the preset itself still encodes to the golden stream (remesher, detection and encoder unchanged) */
    mesh_Mesh pm;
    mesh_Err err;
    memset(&pm, 0, sizeof pm);
    rc = rm_presetMesh("two-blobs", c->topo, G_LEVELS, &pm, NULL, &err);
    CHECKF(tc, rc == 0, "preset: %s", err.msg);
    if (rc == 0) {
      sl_Mesh v = t_slView(&pm);
      uint8_t *e;
      size_t en;
      sl_encodeInfo info;
      rc = g_encode(&v, c, &e, &en, &info);
      CHECKF(tc, rc == SL_OK && en == n && !memcmp(e, s, n),
             "%s: the two-blobs preset encodes to %zu different bytes (remesher or encoder changed?)", name, en);
      if (rc == SL_OK) free(e);
      mesh_free(&pm);
    }
    free(s);
  }
  fclose(man);
  CHECKF(tc, seen == (int)N_CASES, "%d golden streams listed, expected %d", seen, (int)N_CASES);
}

int main(int argc, char **argv) {
  if (argc > 1 && !strcmp(argv[1], "--update")) return g_update();
  t_Counts tc = {0, 0};
  g_goldens(&tc);
  g_errors(&tc);
  return t_report("t_golden", &tc);
}
