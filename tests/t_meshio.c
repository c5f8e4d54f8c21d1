/* t_meshio.c -- OBJ/PLY/OFF readers and writers, float-integer detection, quantization, hostile and
 * truncated input. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <string.h>
#include "mesh.h"
#include <unistd.h>
#include "test.h"

static t_Counts tc;

/* ---- helpers ------------------------------------------------------------------------------------- */
typedef struct { unsigned char *p; size_t n, cap; } Buf;

static void bput(Buf *b, const void *src, size_t n) {
  if (b->n + n > b->cap) {
    b->cap = (b->n + n) * 2 + 256;
    b->p = realloc(b->p, b->cap);
    if (!b->p) abort();
  }
  memcpy(b->p + b->n, src, n);
  b->n += n;
}

static void bprintf(Buf *b, const char *fmt, ...) {
  char tmp[512];
  va_list ap;
  va_start(ap, fmt);
  int k = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  bput(b, tmp, (size_t)k);
}

/* A mesh from arrays; coordinates as doubles, stored as ints when isInt. */
static mesh_Mesh makeMesh(uint32_t nv, const double *xyz, uint32_t nf, const uint32_t *deg, const uint32_t *idx, int isInt) {
  mesh_Mesh m;
  memset(&m, 0, sizeof m);
  m.nv = nv;
  m.nf = nf;
  m.faceStart = malloc((nf + 1) * sizeof(uint32_t));
  m.faceStart[0] = 0;
  for (uint32_t f = 0; f < nf; f++) m.faceStart[f + 1] = m.faceStart[f] + deg[f];
  m.faceIdx = malloc((m.faceStart[nf] + 1) * sizeof(uint32_t));
  if (nf) memcpy(m.faceIdx, idx, m.faceStart[nf] * sizeof(uint32_t));
  if (isInt) {
    m.ipos = malloc((3 * nv + 1) * sizeof(int32_t));
    for (uint32_t i = 0; i < 3 * nv; i++) m.ipos[i] = (int32_t)xyz[i];
  } else {
    m.fpos = malloc((3 * nv + 1) * sizeof(double));
    memcpy(m.fpos, xyz, 3 * nv * sizeof(double));
  }
  return m;
}

/* Every coordinate and every face equal (and the same coordinate kind). */
static int sameMesh(const mesh_Mesh *a, const mesh_Mesh *b) {
  if (a->nv != b->nv || a->nf != b->nf || !a->ipos != !b->ipos) return 0;
  for (uint32_t f = 0; f <= a->nf; f++)
    if (a->faceStart[f] != b->faceStart[f]) return 0;
  for (uint32_t i = 0; i < a->faceStart[a->nf]; i++)
    if (a->faceIdx[i] != b->faceIdx[i]) return 0;
  for (size_t i = 0; i < 3 * (size_t)a->nv; i++) {
    if (a->ipos && a->ipos[i] != b->ipos[i]) return 0;
    if (!a->ipos && memcmp(&a->fpos[i], &b->fpos[i], sizeof(double))) return 0;
  }
  return 1;
}

/* Mixed-degree polygon mesh: a cube with one face split into a triangle and a pentagon... kept simple:
 * 10 vertices, a triangle, two quads, a pentagon and a hexagon (connectivity need not be manifold here). */
static const uint32_t k_deg[] = {3, 4, 4, 5, 6};
static const uint32_t k_idx[] = {0, 1, 2, 2, 3, 4, 5, 5, 6, 7, 0, 1, 3, 5, 7, 9, 8, 9, 0, 2, 4, 6, 8};
#define K_NF 5
#define K_NV 10

static void fillCoords(double *xyz, double lo, double hi, unsigned long long *seed, int integral) {
  for (int i = 0; i < 3 * K_NV; i++) {
    double u = (double)(t_rand(seed) >> 11) / 9007199254740992.0;
    double v = lo + u * (hi - lo);
    xyz[i] = integral ? floor(v) : v;
  }
  xyz[0] = lo; /* hit the ends of the range */
  xyz[1] = integral ? hi : hi;
}

/* ---- PLY generator for every type and encoding ---------------------------------------------------- */
static const char *const k_types[] = {"char", "uchar", "short", "ushort", "int", "uint", "float", "double",
                                      "int8", "uint8", "int16", "uint16", "int32", "uint32", "float32", "float64"};
static int typeIdx(const char *t) {
  for (int i = 0; i < 16; i++)
    if (!strcmp(t, k_types[i])) return i % 8;
  return -1;
}
static void putTyped(Buf *b, int fmt, const char *type, double v) {
  int t = typeIdx(type);
  if (fmt == 0) {
    if (t >= 6) bprintf(b, "%.17g ", v);
    else bprintf(b, "%lld ", (long long)v);
    return;
  }
  unsigned char tmp[8];
  unsigned n = 0;
  switch (t) {
    case 0: { int8_t x = (int8_t)v; memcpy(tmp, &x, n = 1); break; }
    case 1: { uint8_t x = (uint8_t)v; memcpy(tmp, &x, n = 1); break; }
    case 2: { int16_t x = (int16_t)v; memcpy(tmp, &x, n = 2); break; }
    case 3: { uint16_t x = (uint16_t)v; memcpy(tmp, &x, n = 2); break; }
    case 4: { int32_t x = (int32_t)v; memcpy(tmp, &x, n = 4); break; }
    case 5: { uint32_t x = (uint32_t)v; memcpy(tmp, &x, n = 4); break; }
    case 6: { float x = (float)v; memcpy(tmp, &x, n = 4); break; }
    case 7: { double x = v; memcpy(tmp, &x, n = 8); break; }
  }
  if (fmt == 2)
    for (unsigned i = 0; i < n / 2; i++) { unsigned char c = tmp[i]; tmp[i] = tmp[n - 1 - i]; tmp[n - 1 - i] = c; }
  bput(b, tmp, n);
}

/* PLY with an extra element before the vertices, extra vertex properties around x/y/z, and an extra
 * face property after the index list. fmt: 0 ascii, 1 LE, 2 BE. */
static void genPly(Buf *b, int fmt, const char *vt, const char *ct, const char *it, const char *listName,
                   const double *xyz, int crlf) {
  const char *nl = crlf ? "\r\n" : "\n";
  static const char *const k_fmt[] = {"ascii", "binary_little_endian", "binary_big_endian"};
  bprintf(b, "ply%sformat %s 1.0%scomment generated by t_meshio%s", nl, k_fmt[fmt], nl, nl);
  bprintf(b, "element material 2%sproperty uchar red%sproperty list uchar float weights%s", nl, nl, nl);
  bprintf(b, "element vertex %d%sproperty uchar flag%sproperty %s x%sproperty float nx%s", K_NV, nl, nl, vt, nl, nl);
  bprintf(b, "property %s y%sproperty %s z%sproperty list uchar short junk%s", vt, nl, vt, nl, nl);
  bprintf(b, "element face %d%sproperty list %s %s %s%sproperty int tag%s", K_NF, nl, ct, it, listName, nl, nl);
  bprintf(b, "element trailer 1%sproperty double w%send_header%s", nl, nl, nl);
  for (int i = 0; i < 2; i++) {
    putTyped(b, fmt, "uchar", 7 + i);
    putTyped(b, fmt, "uchar", (double)i + 1);
    for (int j = 0; j <= i; j++) putTyped(b, fmt, "float", 0.25 * j);
    if (!fmt) bprintf(b, "\n");
  }
  for (int i = 0; i < K_NV; i++) {
    putTyped(b, fmt, "uchar", i);
    putTyped(b, fmt, vt, xyz[3 * i]);
    putTyped(b, fmt, "float", 0.5);
    putTyped(b, fmt, vt, xyz[3 * i + 1]);
    putTyped(b, fmt, vt, xyz[3 * i + 2]);
    putTyped(b, fmt, "uchar", i % 3);
    for (int j = 0; j < i % 3; j++) putTyped(b, fmt, "short", -j);
    if (!fmt) bprintf(b, "\n");
  }
  for (int f = 0, s = 0; f < K_NF; s += (int)k_deg[f], f++) {
    putTyped(b, fmt, ct, k_deg[f]);
    for (uint32_t j = 0; j < k_deg[f]; j++) putTyped(b, fmt, it, k_idx[s + j]);
    putTyped(b, fmt, "int", -f);
    if (!fmt) bprintf(b, "\n");
  }
  putTyped(b, fmt, "double", 1.5);
  if (!fmt) bprintf(b, "\n");
}

static void testPlyTypes(void) {
  unsigned long long seed = 1;
  static const double lo[] = {-128, 0, -32768, 0, -2147483648.0, 0, -1e6, -1e9};
  static const double hi[] = {127, 255, 32767, 65535, 2147483647.0, 2147483647.0, 1e6, 1e9};
  static const char *const k_ct[] = {"uchar", "char", "ushort", "int", "uint32", "int16"};
  static const char *const k_it[] = {"int", "uint", "ushort", "uchar", "int32", "short"};
  int cases = 0;
  for (int fmt = 0; fmt < 3; fmt++)
    for (int t = 0; t < 16; t++)
      for (int fl = 0; fl < 2; fl++) { /* float types: integral values, then fractional ones */
        int ti = t % 8;
        if (ti < 6 && fl) continue;
        double xyz[3 * K_NV];
        fillCoords(xyz, lo[ti], hi[ti], &seed, !fl);
        if (ti == 6) /* float32: keep the values float-exact */
          for (int i = 0; i < 3 * K_NV; i++) xyz[i] = (double)(float)xyz[i];
        Buf b = {0};
        genPly(&b, fmt, k_types[t], k_ct[t % 6], k_it[(t + fmt) % 6], t & 1 ? "vertex_index" : "vertex_indices", xyz, t == 3);
        mesh_Mesh m;
        mesh_Err e = {{0}};
        int r = mesh_readMem(&m, b.p, b.n, MESH_FMT_AUTO, &e);
        CHECKF(&tc, r == 0, "fmt %d type %s: %s", fmt, k_types[t], e.msg);
        if (!r) {
          mesh_Mesh want = makeMesh(K_NV, xyz, K_NF, k_deg, k_idx, !fl);
          CHECKF(&tc, sameMesh(&m, &want), "fmt %d type %s frac %d: mesh differs", fmt, k_types[t], fl);
          CHECK(&tc, !m.hasQuant);
          mesh_free(&want);
          /* same bytes through the file-less reader with an explicit format */
          mesh_Mesh m2;
          CHECK(&tc, mesh_readMem(&m2, b.p, b.n, MESH_FMT_PLY, &e) == 0 && sameMesh(&m, &m2));
          mesh_free(&m2);
        }
        mesh_free(&m);
        free(b.p);
        cases++;
      }
  CHECK(&tc, cases == 3 * (12 + 8));
}

/* ---- writers: every format x coordinate kind ------------------------------------------------------- */
static void testWriters(void) {
  unsigned long long seed = 7;
  double xyz[3 * K_NV];
  for (int kind = 0; kind < 3; kind++) { /* 0 integer, 1 float, 2 quantized integer */
    fillCoords(xyz, kind == 1 ? -3.3 : -5000000, kind == 1 ? 7.7 : 5000000, &seed, kind != 1);
    if (kind == 1) xyz[5] = 1e-300, xyz[6] = -0.1, xyz[7] = 123456789.123456789;
    mesh_Mesh m = makeMesh(K_NV, xyz, K_NF, k_deg, k_idx, kind != 1);
    if (kind == 2) {
      m.hasQuant = 1;
      m.origin[0] = -0.1, m.origin[1] = 1.0 / 3, m.origin[2] = 1e10;
      m.step = 0.001;
    }
    for (int w = 0; w < 5; w++) {
      mesh_WriteOpts o = {w < 3 ? MESH_FMT_PLY : w == 3 ? MESH_FMT_OBJ : MESH_FMT_OFF, (mesh_PlyEncoding)(w < 3 ? w : 0), 0};
      void *buf;
      size_t n;
      mesh_Err e = {{0}};
      int r = mesh_writeMem(&m, &o, &buf, &n, &e);
      CHECKF(&tc, r == 0, "write %d: %s", w, e.msg);
      if (r) continue;
      CHECK(&tc, mesh_sniffFormat(buf, n) == o.fmt);
      mesh_Mesh back;
      r = mesh_readMem(&back, buf, n, MESH_FMT_AUTO, &e);
      CHECKF(&tc, r == 0, "read back %d kind %d: %s", w, kind, e.msg);
      if (!r) {
        CHECKF(&tc, sameMesh(&m, &back), "round trip differs: writer %d kind %d", w, kind);
        CHECK(&tc, back.hasQuant == m.hasQuant);
        if (kind == 2)
          CHECK(&tc, back.step == m.step && !memcmp(back.origin, m.origin, sizeof m.origin));
      }
      mesh_free(&back);
      free(buf);
      /* written as floats: origin + step * i, read back as a float mesh */
      if (kind == 2) {
        o.asFloat = 1;
        CHECK(&tc, mesh_writeMem(&m, &o, &buf, &n, &e) == 0);
        CHECK(&tc, mesh_readMem(&back, buf, n, MESH_FMT_AUTO, &e) == 0);
        int ok = back.fpos && !back.hasQuant;
        for (int i = 0; ok && i < 3 * K_NV; i++) ok = back.fpos[i] == m.origin[i % 3] + m.step * m.ipos[i];
        CHECKF(&tc, ok, "asFloat output differs (writer %d)", w);
        mesh_free(&back);
        free(buf);
      }
    }
    mesh_free(&m);
  }
  /* through real files, format by extension */
  double cube[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
  uint32_t deg[] = {4, 4, 4, 4, 4, 4};
  uint32_t idx[] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
  mesh_Mesh m = makeMesh(8, cube, 6, deg, idx, 1);
  static const char *const k_ext[] = {"ply", "OBJ", "off"};
  const char *tmp = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  char k_paths[3][512];
  for (int i = 0; i < 3; i++) snprintf(k_paths[i], sizeof k_paths[i], "%s/t_meshio_%ld.%s", tmp, (long)getpid(), k_ext[i]);
  for (int i = 0; i < 3; i++) {
    mesh_Err e = {{0}};
    CHECK(&tc, mesh_formatFromPath(k_paths[i]) == (mesh_Format)(i == 0 ? MESH_FMT_PLY : i == 1 ? MESH_FMT_OBJ : MESH_FMT_OFF));
    int r = mesh_write(&m, k_paths[i], NULL, &e);
    CHECKF(&tc, r == 0, "%s: %s", k_paths[i], e.msg);
    mesh_Mesh back;
    r = mesh_read(&back, k_paths[i], MESH_FMT_AUTO, &e);
    CHECKF(&tc, r == 0 && sameMesh(&m, &back), "%s: %s", k_paths[i], e.msg);
    mesh_free(&back);
    remove(k_paths[i]);
  }
  mesh_Err e = {{0}};
  mesh_Mesh back;
  CHECK(&tc, mesh_read(&back, "/nonexistent/dir/file.ply", MESH_FMT_AUTO, &e) == MESH_ERR_IO && strstr(e.msg, "cannot open"));
  CHECK(&tc, mesh_write(&m, "/nonexistent/dir/x.ply", NULL, &e) == MESH_ERR_IO);
  mesh_Mesh cp;
  CHECK(&tc, mesh_copy(&cp, &m, &e) == 0 && sameMesh(&cp, &m) && cp.faceIdx != m.faceIdx);
  mesh_free(&cp);
  mesh_free(&m);
}

/* ---- OBJ and OFF specifics ------------------------------------------------------------------------- */
static int readStr(mesh_Mesh *m, const char *s, mesh_Format fmt, mesh_Err *e) {
  /* exact-size copy, so ASan sees any read past the end */
  size_t n = strlen(s);
  char *p = malloc(n ? n : 1);
  memcpy(p, s, n);
  int r = mesh_readMem(m, p, n, fmt, e);
  free(p);
  return r;
}

static void testObjOff(void) {
  mesh_Mesh m;
  mesh_Err e = {{0}};
  const char *obj =
      "# a comment\r\nmtllib x.mtl\r\no thing\r\nv 0 0 0\r\nv 1.0 0 0 1.0\r\nvt 0.5 0.5\r\nvn 0 0 1\r\n"
      "v 1 1 0 0.1 0.2 0.3\r\ng grp\r\nusemtl m\r\ns off\r\nf 1/1/1 2/1/1 3/1/1\r\nv 0 1 0\r\n"
      "f -4//1 -2//1 -1//1 # trailing comment\r\nf 2/3 3/3 4/3\r\nl 1 2\r\nf 1 2 3 4";
  int r = readStr(&m, obj, MESH_FMT_OBJ, &e);
  CHECKF(&tc, r == 0, "%s", e.msg);
  if (!r) {
    static const uint32_t want[] = {0, 1, 2, 0, 2, 3, 1, 2, 3, 0, 1, 2, 3};
    CHECK(&tc, m.nv == 4 && m.nf == 4 && m.ipos && m.faceStart[4] == 13);
    CHECK(&tc, m.faceStart[m.nf] == 13 && !memcmp(m.faceIdx, want, sizeof want));
    CHECK(&tc, m.ipos[3] == 1 && m.ipos[7] == 1 && m.ipos[10] == 1);
  }
  mesh_free(&m);
  /* float detection: one fractional value keeps the whole mesh float */
  CHECK(&tc, readStr(&m, "v 0 0 0\nv 1 2 3.5\nf 1 2 1\n", MESH_FMT_AUTO, &e) == 0 && m.fpos && !m.ipos && m.fpos[5] == 3.5);
  mesh_free(&m);
  CHECK(&tc, readStr(&m, "v 0 0 -0.0\nv 1e3 2 -3\n", MESH_FMT_AUTO, &e) == 0 && m.ipos && m.ipos[3] == 1000 && m.ipos[5] == -3);
  mesh_free(&m);
  CHECK(&tc, readStr(&m, "v 0 0 3000000000\n", MESH_FMT_AUTO, &e) == 0 && m.fpos); /* integral but beyond int32 */
  mesh_free(&m);
  const char *bad[] = {"v 1 2\n", "v 1 2 x\n", "v 0 0 0\nf 1 0 1\n", "v 0 0 0\nf 1 -2 1\n", "v 0 0 0\nf 1 a 1\n",
                       "v 0 0 nan\n", "v 0 0 inf\n", "v 0 0 0\nf /1 1 1\n", "v 0 0 0\nf 99999999999 1 1\n",
                       "# sublift quant origin 1 2\nv 0 0 0\n", "# sublift quant origin 0 0 0 step 1\nv 0.5 0 0\n",
                       "hello world\nthis is no mesh\n"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    r = readStr(&m, bad[i], MESH_FMT_OBJ, &e);
    CHECKF(&tc, r < 0 && e.msg[0], "OBJ case %zu accepted", i);
    CHECK(&tc, m.faceStart == NULL && m.ipos == NULL && m.fpos == NULL);
  }
  CHECK(&tc, mesh_readMem(&m, "v 0 0 0\n\0\n", 10, MESH_FMT_OBJ, &e) == MESH_ERR_FORMAT && strstr(e.msg, "binary"));
  CHECK(&tc, readStr(&m, "# only a comment\n", MESH_FMT_OBJ, &e) == 0 && m.nv == 0 && m.nf == 0);
  mesh_free(&m);
  /* big polygon beyond the degree limit */
  Buf b = {0};
  bprintf(&b, "v 0 0 0\nf");
  for (unsigned i = 0; i <= MESH_MAX_FACE_DEGREE; i++) bprintf(&b, " 1");
  bprintf(&b, "\n");
  CHECK(&tc, mesh_readMem(&m, b.p, b.n, MESH_FMT_OBJ, &e) == MESH_ERR_LIMIT);
  free(b.p);

  const char *off = "# leading comment\nOFF\n# counts next\n4 2 5\n0 0 0\n1 0 0 255 0 0\n\n1 1 0 # c\n0 1 0\n"
                    "3 0 1 2 1.0 0.0 0.0\n3 0 2 3\n";
  r = readStr(&m, off, MESH_FMT_AUTO, &e);
  CHECKF(&tc, r == 0 && m.nv == 4 && m.nf == 2 && m.ipos && m.faceIdx[5] == 3, "%s", e.msg);
  mesh_free(&m);
  CHECK(&tc, readStr(&m, "COFF 3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n0 1 0 1 1 1 1\n3 0 1 2\n", MESH_FMT_AUTO, &e) == 0 &&
                 m.nv == 3 && m.nf == 1);
  mesh_free(&m);
  CHECK(&tc, readStr(&m, "NOFF\n1 0 0\n0.5 0 0 0 0 1\n", MESH_FMT_AUTO, &e) == 0 && m.fpos && m.fpos[0] == 0.5);
  mesh_free(&m);
  const char *badOff[] = {"OFF\n", "OFF\n2 0 0\n0 0 0\n", "OFF\n1 1 0\n0 0 0\n", "OFF\n1 1 0\n0 0 0\n3 0 0\n",
                          "OFF\n1 0 0\n0 0 0\n0 0 0\n", "OFF\n-1 0 0\n", "OFF\n1 1 0\n0 0 0\n-3 0 0 0\n",
                          "OFF BINARY\n", "4OFF\n1 0 0\n0 0 0 0\n", "OFF\n1 x 0\n", "OFX\n1 0 0\n0 0 0\n",
                          "OFF\n1 1 0\n0 0 0\n3 0 -1 0\n", "OFF\n1 0 0\n0 0\n"};
  for (size_t i = 0; i < sizeof badOff / sizeof badOff[0]; i++) {
    r = readStr(&m, badOff[i], MESH_FMT_OFF, &e);
    CHECKF(&tc, r < 0 && e.msg[0], "OFF case %zu accepted", i);
  }
  CHECK(&tc, readStr(&m, "OFF\n400000000 1 0\n0 0 0\n", MESH_FMT_OFF, &e) == MESH_ERR_LIMIT);
  CHECK(&tc, readStr(&m, "OFF\n100000000 100000000 0\n0 0 0\n", MESH_FMT_OFF, &e) == MESH_ERR_FORMAT);
  CHECK(&tc, readStr(&m, "OFF\n1 1 0\n0 0 0\n100 0\n", MESH_FMT_OFF, &e) == MESH_ERR_LIMIT);
  CHECK(&tc, mesh_sniffFormat("# x\n  STCNOFF\n", 14) == MESH_FMT_OFF);
  CHECK(&tc, mesh_sniffFormat("ply\r\n", 5) == MESH_FMT_PLY);
  CHECK(&tc, mesh_sniffFormat("v 1 2 3\n", 8) == MESH_FMT_OBJ);
  CHECK(&tc, mesh_formatFromPath("a.b/mesh") == MESH_FMT_AUTO && mesh_formatFromPath("x.Ply") == MESH_FMT_PLY);
}

/* ---- PLY errors and hostile headers ---------------------------------------------------------------- */
static void testPlyErrors(void) {
  mesh_Mesh m;
  mesh_Err e = {{0}};
  const char *hdr = "ply\nformat binary_little_endian 1.0\n";
  struct { const char *body; int code; } cases[] = {
    {"element vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n", MESH_ERR_LIMIT},
    {"element vertex 200000000\nproperty float x\nproperty float y\nproperty float z\nend_header\nabc", MESH_ERR_FORMAT},
    {"element face 200000000\nproperty list uchar int vertex_indices\nend_header\n", MESH_ERR_FORMAT},
    {"element face 400000000\nproperty list uchar int vertex_indices\nend_header\n", MESH_ERR_LIMIT},
    {"element junk 4000000000\nproperty uchar a\nend_header\n", MESH_ERR_FORMAT},
    {"element junk 99999999999\nproperty uchar a\nend_header\n", MESH_ERR_LIMIT},
    {"element vertex 1\nproperty float x\nproperty float y\nend_header\n123456789012", MESH_ERR_FORMAT},
    {"element vertex 1\nproperty float x\nproperty float y\nproperty float z\n", MESH_ERR_FORMAT},
    {"element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n123456789012X", MESH_ERR_FORMAT},
    {"element vertex 1\nproperty uint x\nproperty uint y\nproperty uint z\nend_header\n\xff\xff\xff\xff\0\0\0\0\0\0\0\0", MESH_ERR_LIMIT},
    {"element vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
     "property list uchar int vertex_indices\nend_header\n\xff", MESH_ERR_LIMIT},
    {"element face 1\nproperty list uchar int vertex_indices\nend_header\n\x03\0\0\0\0", MESH_ERR_FORMAT},
    {"element face 1\nproperty list char int vertex_indices\nend_header\n\xfd", MESH_ERR_FORMAT},
    {"element face 1\nproperty list uchar int vertex_indices\nend_header\n\x01\xff\xff\xff\xff", MESH_ERR_FORMAT},
    {"element face 1\nproperty list float int vertex_indices\nend_header\n", MESH_ERR_FORMAT},
    {"element face 1\nproperty int vertex_indices\nend_header\n\0\0\0\0", MESH_ERR_FORMAT},
    {"element vertex 1\nproperty foo x\nend_header\n", MESH_ERR_FORMAT},
    {"property float x\nend_header\n", MESH_ERR_FORMAT},
    {"element vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement vertex 0\nend_header\n", MESH_ERR_FORMAT},
    {"element vertex 0\nproperty float x\nproperty float x\nproperty float z\nend_header\n", MESH_ERR_FORMAT},
    {"bogus line\nend_header\n", MESH_ERR_FORMAT},
    {"comment sublift quant origin 0 0 0 step -1\nend_header\n", MESH_ERR_FORMAT},
    {"element vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n"
     "\0\0\0\0\0\0\xf0\x7f\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0", MESH_ERR_FORMAT}, /* +inf */
  };
  /* element bodies contain NULs: lengths are computed from the known tails */
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    Buf b = {0};
    bprintf(&b, "%s", hdr);
    const char *s = cases[i].body;
    const char *eh = strstr(s, "end_header\n");
    size_t n = strlen(s);
    if (eh) {
      /* binary tails with NULs: take the declared bytes from the literal */
      static const size_t k_tail[] = {0, 3, 0, 0, 0, 0, 12, 0, 13, 12, 1, 5, 1, 5, 0, 4, 0, 0, 0, 0, 0, 0, 24};
      n = (size_t)(eh - s) + 11 + k_tail[i];
    }
    bput(&b, s, n);
    int r = mesh_readMem(&m, b.p, b.n, MESH_FMT_AUTO, &e);
    CHECKF(&tc, r == cases[i].code, "PLY case %zu: got %d (%s), want %d", i, r, e.msg, cases[i].code);
    free(b.p);
  }
  const char *asc[] = {
    "ply\nformat ascii 1.0\nelement vertex 1\nproperty char x\nproperty char y\nproperty char z\nend_header\n1 2 300\n",
    "ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\nproperty int z\nend_header\n1 2 3.5\n",
    "ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\nproperty int z\nend_header\n1 2\n",
    "ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\nproperty int z\nend_header\n1 2 3 4\n",
    "ply\nformat ascii 2.0\nend_header\n",
    "ply\nformat utf8 1.0\nend_header\n",
    "ply\nend_header\n",
    "plyx\nformat ascii 1.0\nend_header\n",
    "ply\nformat ascii 1.0\ncomment sublift quant origin 0 0 0 step 1 junk\nend_header\n",
    "ply\nformat ascii 1.0\ncomment sublift quant origin 0 0 step 1\nend_header\n",
    "ply\nformat ascii 1.0\nelement vertex 1000000\nproperty int x\nproperty int y\nproperty int z\nend_header\n1 2 3\n",
  };
  for (size_t i = 0; i < sizeof asc / sizeof asc[0]; i++)
    CHECKF(&tc, readStr(&m, asc[i], MESH_FMT_PLY, &e) < 0, "ascii PLY case %zu accepted", i);
  /* an empty mesh is fine */
  CHECK(&tc, readStr(&m, "ply\nformat ascii 1.0\nend_header\n", MESH_FMT_PLY, &e) == 0 && m.nv == 0 && m.nf == 0);
  mesh_free(&m);
}

static int hasBytes(const void *buf, size_t n, const char *s) {
  size_t k = strlen(s);
  for (size_t i = 0; i + k <= n; i++)
    if (!memcmp((const char *)buf + i, s, k)) return 1;
  return 0;
}

/* ---- quantization ---------------------------------------------------------------------------------- */
static void testQuantize(void) {
  unsigned long long seed = 99;
  static const int k_bits[] = {1, 2, 8, 12, 16, 24};
  for (size_t bi = 0; bi < sizeof k_bits / sizeof k_bits[0] + 2; bi++) {
    int bits = bi < 6 ? k_bits[bi] : 0;
    double step = bi == 6 ? 0.001 : bi == 7 ? 0.37 : 0;
    double xyz[3 * K_NV];
    fillCoords(xyz, -12.5, 40.25, &seed, 0);
    mesh_Mesh m = makeMesh(K_NV, xyz, K_NF, k_deg, k_idx, 0);
    mesh_Err e = {{0}};
    int r = mesh_quantize(&m, bits, step, &e);
    CHECKF(&tc, r == 0, "bits %d step %g: %s", bits, step, e.msg);
    if (r) { mesh_free(&m); continue; }
    CHECK(&tc, m.ipos && !m.fpos && m.hasQuant && m.step > 0);
    double mn[3] = {1e300, 1e300, 1e300}, mx[3] = {-1e300, -1e300, -1e300}, ext = 0;
    for (int i = 0; i < 3 * K_NV; i++) {
      if (xyz[i] < mn[i % 3]) mn[i % 3] = xyz[i];
      if (xyz[i] > mx[i % 3]) mx[i % 3] = xyz[i];
    }
    for (int c = 0; c < 3; c++) ext = mx[c] - mn[c] > ext ? mx[c] - mn[c] : ext;
    if (bits) CHECK(&tc, !memcmp(m.origin, mn, sizeof mn) && m.step == ext / ((1 << bits) - 1));
    else CHECK(&tc, m.origin[0] == 0 && m.origin[1] == 0 && m.origin[2] == 0 && m.step == step);
    int ok = 1, lo = 1 << 30, hi = -(1 << 30);
    for (int i = 0; i < 3 * K_NV; i++) {
      double back = m.origin[i % 3] + m.step * m.ipos[i];
      if (!(fabs(back - xyz[i]) <= m.step * 0.5 * (1 + 1e-9))) ok = 0;
      if (m.ipos[i] < lo) lo = m.ipos[i];
      if (m.ipos[i] > hi) hi = m.ipos[i];
    }
    CHECKF(&tc, ok, "bits %d step %g: a value moved more than step/2", bits, step);
    if (bits) CHECKF(&tc, lo >= 0 && hi == (1 << bits) - 1, "bits %d: range %d..%d", bits, lo, hi);
    /* quant comment survives PLY binary, PLY ascii, OBJ and OFF */
    for (int w = 0; w < 4; w++) {
      mesh_WriteOpts o = {w < 2 ? MESH_FMT_PLY : w == 2 ? MESH_FMT_OBJ : MESH_FMT_OFF, (mesh_PlyEncoding)(w == 1), 0};
      void *buf;
      size_t n;
      mesh_Mesh back;
      CHECK(&tc, mesh_writeMem(&m, &o, &buf, &n, &e) == 0);
      if (w == 0) CHECK(&tc, hasBytes(buf, n, "\ncomment sublift quant origin "));
      r = mesh_readMem(&back, buf, n, MESH_FMT_AUTO, &e);
      CHECK(&tc, r == 0 && back.hasQuant && back.step == m.step && !memcmp(back.origin, m.origin, sizeof m.origin) &&
                     sameMesh(&m, &back));
      mesh_free(&back);
      free(buf);
    }
    mesh_free(&m);
  }
  /* the exact comment syntax other modules write */
  mesh_Mesh m;
  mesh_Err e = {{0}};
  const char *ply = "ply\nformat ascii 1.0\ncomment sublift quant origin -1.5 2 0.125 step 0.0625\nelement vertex 1\n"
                    "property int x\nproperty int y\nproperty int z\nend_header\n1 2 3\n";
  CHECK(&tc, readStr(&m, ply, MESH_FMT_AUTO, &e) == 0 && m.hasQuant && m.origin[0] == -1.5 && m.origin[1] == 2 &&
                 m.origin[2] == 0.125 && m.step == 0.0625 && m.ipos[2] == 3);
  CHECK(&tc, mesh_quantize(&m, 0, 0, &e) == 0 && m.ipos[2] == 3);  /* integer mesh: nothing to do */
  CHECK(&tc, mesh_quantize(&m, 8, 0, &e) == MESH_ERR_PARAM);
  mesh_free(&m);
  double xyz[] = {0, 0, 0, 1e9, 0, 0.5};
  m = makeMesh(2, xyz, 0, NULL, NULL, 0);
  CHECK(&tc, mesh_quantize(&m, 0, 0, &e) == MESH_ERR_PARAM);
  CHECK(&tc, mesh_quantize(&m, 25, 0, &e) == MESH_ERR_PARAM);
  CHECK(&tc, mesh_quantize(&m, 4, 0.1, &e) == MESH_ERR_PARAM);
  CHECK(&tc, mesh_quantize(&m, 0, -1, &e) == MESH_ERR_PARAM);
  CHECK(&tc, mesh_quantize(&m, 0, 1, &e) == MESH_ERR_LIMIT && m.fpos); /* 1e9 > LIFT_MAX_COORD, mesh untouched */
  CHECK(&tc, mesh_quantize(&m, 24, 0, &e) == 0 && m.ipos[3] == (1 << 24) - 1 && m.ipos[5] == 0);
  mesh_free(&m);
  double wide[] = {-1e308, 0, 0, 1e308, 0, 0};
  m = makeMesh(2, wide, 0, NULL, NULL, 0);
  CHECK(&tc, mesh_quantize(&m, 8, 0, &e) == MESH_ERR_LIMIT && m.fpos);
  mesh_free(&m);
  double flat[] = {2.5, 2.5, 2.5, 2.5, 2.5, 2.5};
  m = makeMesh(2, flat, 0, NULL, NULL, 0);
  CHECK(&tc, mesh_quantize(&m, 10, 0, &e) == 0 && m.step == 1 && m.ipos[0] == 0 && m.ipos[5] == 0);
  mesh_free(&m);
}

/* ---- truncation at every byte, and random corruption ----------------------------------------------- */
static void sane(const mesh_Mesh *m, const char *what, size_t cut) {
  int ok = m->faceStart && m->faceStart[0] == 0 && (m->ipos || m->fpos);
  for (uint32_t f = 0; ok && f < m->nf; f++) ok = m->faceStart[f + 1] >= m->faceStart[f];
  CHECKF(&tc, ok, "%s cut %zu: inconsistent mesh", what, cut);
  mesh_Stats s;
  mesh_Err e;
  if (mesh_stats(&s, m, &e) == 0) CHECK(&tc, s.nv == m->nv);
  mesh_validate(m, 0, &e);
}

static void testTruncation(void) {
  double xyz[3 * K_NV];
  unsigned long long seed = 5;
  fillCoords(xyz, -1000, 1000, &seed, 1);
  mesh_Mesh m = makeMesh(K_NV, xyz, K_NF, k_deg, k_idx, 1);
  int fullFail = 0, binOk = 0;
  for (int w = 0; w < 6; w++) {
    mesh_WriteOpts o = {w < 3 ? MESH_FMT_PLY : w == 3 ? MESH_FMT_OBJ : MESH_FMT_OFF, (mesh_PlyEncoding)(w < 3 ? w : 0), w == 5};
    void *buf;
    size_t n;
    mesh_Err e;
    if (mesh_writeMem(&m, &o, &buf, &n, &e)) { fullFail++; continue; }
    for (size_t cut = 0; cut <= n; cut++) {
      char *p = malloc(cut ? cut : 1);
      memcpy(p, buf, cut);
      mesh_Mesh t;
      int r = mesh_readMem(&t, p, cut, o.fmt, &e);
      if (r == 0) {
        sane(&t, "truncated", cut);
        if ((w == 0 || w == 2) && cut < n) binOk++;
      } else {
        CHECK(&tc, e.msg[0] != 0 && t.faceStart == NULL);
      }
      if (cut == n && r) fullFail++;
      mesh_free(&t);
      free(p);
    }
    /* flip random bytes: error or a sane mesh */
    for (int it = 0; it < 300; it++) {
      char *p = malloc(n);
      memcpy(p, buf, n);
      for (int k = 0; k < 3; k++) p[t_rand(&seed) % n] = (char)t_rand(&seed);
      mesh_Mesh t;
      if (mesh_readMem(&t, p, n, MESH_FMT_AUTO, &e) == 0) sane(&t, "corrupt", (size_t)it);
      mesh_free(&t);
      free(p);
    }
    free(buf);
  }
  CHECK(&tc, fullFail == 0);
  CHECKF(&tc, binOk == 0, "%d truncated binary PLY files were accepted", binOk);
  mesh_free(&m);
}

/* ---- fixtures in tests/data ---------------------------------------------------------------------- */
static void testFixtures(void) {
  mesh_Mesh m;
  mesh_Err e = {{0}};
  int r = mesh_read(&m, "tests/data/io_mixed.obj", MESH_FMT_AUTO, &e);
  CHECKF(&tc, r == 0 && m.nv == 9 && m.nf == 3 && m.ipos, "io_mixed.obj: %s", e.msg);
  mesh_free(&m);
  r = mesh_read(&m, "tests/data/io_cube_be.ply", MESH_FMT_AUTO, &e);
  CHECKF(&tc, r == 0 && m.nv == 8 && m.nf == 6 && m.ipos && m.hasQuant && m.step == 0.5, "io_cube_be.ply: %s", e.msg);
  mesh_free(&m);
  r = mesh_read(&m, "tests/data/io_tet.noext", MESH_FMT_AUTO, &e); /* no extension: sniffed as OFF */
  CHECKF(&tc, r == 0 && m.nv == 4 && m.nf == 4 && m.fpos, "io_tet.noext: %s", e.msg);
  mesh_free(&m);
  r = mesh_read(&m, "tests/data/io_tet.noext", MESH_FMT_OBJ, &e); /* an explicit format is obeyed */
  CHECK(&tc, r == MESH_ERR_FORMAT);
  /* a PLY file named .obj: the magic wins */
  const char *tmp = getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp";
  char path[512];
  snprintf(path, sizeof path, "%s/t_meshio_%ld_ply.obj", tmp, (long)getpid());
  FILE *f = fopen(path, "wb");
  CHECK(&tc, f != NULL);
  if (f) {
    fputs("ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty int y\nproperty int z\nend_header\n4 5 6\n", f);
    fclose(f);
    r = mesh_read(&m, path, MESH_FMT_AUTO, &e);
    CHECKF(&tc, r == 0 && m.nv == 1 && m.ipos[2] == 6, "%s", e.msg);
    mesh_free(&m);
    remove(path);
  }
}

int main(void) {
  testPlyTypes();
  testWriters();
  testObjOff();
  testPlyErrors();
  testQuantize();
  testTruncation();
  testFixtures();
  return t_report("t_meshio", &tc);
}
