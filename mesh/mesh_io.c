/* mesh_io.c -- OBJ / PLY / OFF readers and writers, quantization.
 * Readers parse from one memory buffer (files are read whole), collect coordinates as doubles (exact
 * for every int32 and float type) and decide integer vs float at the end. Every count that sizes an
 * allocation is first checked against the bytes that remain, so allocations stay O(input size). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "mesh.h"


void mesh_free(mesh_Mesh *m) {
  if (!m) return;
  free(m->ipos);
  free(m->fpos);
  free(m->faceStart);
  free(m->faceIdx);
  memset(m, 0, sizeof *m);
}

/* ---- mesh builder ---------------------------------------------------------------------------------- */
typedef struct {
  double *pos;
  uint32_t nv, capV;
  uint32_t *fs, *fi;
  uint32_t nf, capF;
  uint32_t nc, capC;
  int hasQuant;
  double origin[3], step;
  mesh_Err *err;
} Build;

static void b_free(Build *b) {
  free(b->pos);
  free(b->fs);
  free(b->fi);
}

static int b_growV(Build *b, uint32_t need) {
  if (need <= b->capV) return 0;
  if (need > MESH_MAX_VERTICES)
    return mesh_fail(b->err, MESH_ERR_LIMIT, "more than %u vertices", MESH_MAX_VERTICES);
  uint32_t cap = b->capV ? b->capV : 64;
  while (cap < need) cap = cap > MESH_MAX_VERTICES / 2 ? MESH_MAX_VERTICES : cap * 2;
  double *p = realloc(b->pos, (size_t)cap * 3 * sizeof *p);
  if (!p) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory (%u vertices)", cap);
  b->pos = p;
  b->capV = cap;
  return 0;
}

static int b_growF(Build *b, uint32_t need) {
  if (need <= b->capF) return 0;
  if (need > MESH_MAX_FACES) return mesh_fail(b->err, MESH_ERR_LIMIT, "more than %u faces", MESH_MAX_FACES);
  uint32_t cap = b->capF ? b->capF : 64;
  while (cap < need) cap = cap > MESH_MAX_FACES / 2 ? MESH_MAX_FACES : cap * 2;
  uint32_t *p = realloc(b->fs, ((size_t)cap + 1) * sizeof *p);
  if (!p) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory (%u faces)", cap);
  if (!b->fs) p[0] = 0;
  b->fs = p;
  b->capF = cap;
  return 0;
}

static int b_addVertex(Build *b, const double *xyz) {
  int r = b_growV(b, b->nv + 1);
  if (r) return r;
  memcpy(b->pos + 3 * (size_t)b->nv, xyz, 3 * sizeof *xyz);
  b->nv++;
  return 0;
}

static int b_beginFace(Build *b) {
  int r = b_growF(b, b->nf + 1);
  if (r) return r;
  if (b->nf == 0) b->fs[0] = 0;
  return 0;
}

static int b_addCorner(Build *b, uint32_t v) {
  if (b->nc - b->fs[b->nf] >= MESH_MAX_FACE_DEGREE)
    return mesh_fail(b->err, MESH_ERR_LIMIT, "face %u has more than %u corners", b->nf, MESH_MAX_FACE_DEGREE);
  if (b->nc >= b->capC) {
    if (b->nc >= MESH_MAX_CORNERS)
      return mesh_fail(b->err, MESH_ERR_LIMIT, "more than %u face corners", MESH_MAX_CORNERS);
    uint32_t cap = b->capC ? b->capC : 256;
    while (cap <= b->nc) cap = cap > MESH_MAX_CORNERS / 2 ? MESH_MAX_CORNERS : cap * 2;
    uint32_t *p = realloc(b->fi, (size_t)cap * sizeof *p);
    if (!p) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory (%u corners)", cap);
    b->fi = p;
    b->capC = cap;
  }
  b->fi[b->nc++] = v;
  return 0;
}

static void b_endFace(Build *b) { b->fs[++b->nf] = b->nc; }

/* Hand the arrays to m; coordinates become integers when all are integral int32 values. */
static int b_finish(Build *b, mesh_Mesh *m) {
  size_t n3 = 3 * (size_t)b->nv;
  int allInt = 1;
  for (size_t i = 0; i < n3 && allInt; i++) {
    double d = b->pos[i];
    if (!(d >= -2147483648.0 && d <= 2147483647.0) || d != floor(d)) allInt = 0;
  }
  memset(m, 0, sizeof *m);
  if (b->nf == 0 && !b->fs) {
    b->fs = malloc(sizeof *b->fs);
    if (!b->fs) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory");
    b->fs[0] = 0;
  }
  if (allInt) {
    int32_t *ip = malloc((n3 ? n3 : 1) * sizeof *ip);
    if (!ip) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory (%u vertices)", b->nv);
    for (size_t i = 0; i < n3; i++) ip[i] = (int32_t)b->pos[i];
    free(b->pos);
    m->ipos = ip;
  } else {
    if (b->hasQuant)
      return mesh_fail(b->err, MESH_ERR_FORMAT, "sublift quant comment on a mesh with non-integer coordinates");
    m->fpos = b->pos ? b->pos : malloc(sizeof(double));
    if (!m->fpos) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory");
  }
  b->pos = NULL;
  m->nv = b->nv;
  m->nf = b->nf;
  m->faceStart = b->fs;
  m->faceIdx = b->fi ? b->fi : malloc(sizeof(uint32_t));
  b->fs = b->fi = NULL;
  if (!m->faceIdx) {
    mesh_free(m);
    return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory");
  }
  m->hasQuant = b->hasQuant;
  memcpy(m->origin, b->origin, sizeof m->origin);
  m->step = b->step;
  return 0;
}

/* ---- text scanning --------------------------------------------------------------------------------- */
typedef struct { const char *p, *end; } Span;

static int isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

/* Next token of s (whitespace separated); returns 0 at the end. */
static int nextTok(Span *s, Span *tok) {
  while (s->p < s->end && isSpace(*s->p)) s->p++;
  if (s->p == s->end) return 0;
  tok->p = s->p;
  while (s->p < s->end && !isSpace(*s->p)) s->p++;
  tok->end = s->p;
  return 1;
}

/* Next line of buf (without its '\n' and a trailing '\r'); returns 0 at the end. */
static int nextLine(Span *buf, Span *line) {
  if (buf->p >= buf->end) return 0;
  line->p = buf->p;
  const char *nl = memchr(buf->p, '\n', (size_t)(buf->end - buf->p));
  line->end = nl ? nl : buf->end;
  buf->p = nl ? nl + 1 : buf->end;
  if (line->end > line->p && line->end[-1] == '\r') line->end--;
  return 1;
}

static int tokEq(Span t, const char *s) {
  size_t n = strlen(s);
  return (size_t)(t.end - t.p) == n && !memcmp(t.p, s, n);
}

static int parseDouble(Span t, double *out) {
  char buf[80];
  size_t n = (size_t)(t.end - t.p);
  if (n == 0 || n >= sizeof buf) return -1;
  memcpy(buf, t.p, n);
  buf[n] = 0;
  char *e;
  double d = strtod(buf, &e);
  if (*e || !isfinite(d)) return -1;
  *out = d;
  return 0;
}

static int parseInt(Span t, long long *out) {
  char buf[32];
  size_t n = (size_t)(t.end - t.p);
  if (n == 0 || n >= sizeof buf) return -1;
  memcpy(buf, t.p, n);
  buf[n] = 0;
  char *e;
  errno = 0;
  long long v = strtoll(buf, &e, 10);
  if (*e || errno) return -1;
  *out = v;
  return 0;
}

/* "sublift quant origin X Y Z step S" (after the comment marker). Returns 1 if it matched. */
static int parseQuant(Span s, Build *b) {
  Span t;
  double v[4];
  if (!nextTok(&s, &t) || !tokEq(t, "sublift")) return 0;
  if (!nextTok(&s, &t) || !tokEq(t, "quant")) return 0;
  if (!nextTok(&s, &t) || !tokEq(t, "origin")) return -1;
  for (int i = 0; i < 3; i++)
    if (!nextTok(&s, &t) || parseDouble(t, &v[i])) return -1;
  if (!nextTok(&s, &t) || !tokEq(t, "step")) return -1;
  if (!nextTok(&s, &t) || parseDouble(t, &v[3]) || !(v[3] > 0)) return -1;
  if (nextTok(&s, &t)) return -1;
  b->hasQuant = 1;
  memcpy(b->origin, v, sizeof b->origin);
  b->step = v[3];
  return 1;
}

/* ---- OBJ ------------------------------------------------------------------------------------------- */
static int readObj(Build *b, Span buf) {
  Span line, t;
  uint64_t ln = 0, records = 0;
  if (memchr(buf.p, 0, (size_t)(buf.end - buf.p)))
    return mesh_fail(b->err, MESH_ERR_FORMAT, "OBJ: binary data in a text file");
  while (nextLine(&buf, &line)) {
    ln++;
    if (!nextTok(&line, &t)) continue;
    if (*t.p != '#') records++;
    if (*t.p == '#') {
      Span rest = {t.p + 1, line.end};
      if (parseQuant(rest, b) < 0) return mesh_fail(b->err, MESH_ERR_FORMAT, "line %llu: bad sublift quant comment", (unsigned long long)ln);
      continue;
    }
    if (tokEq(t, "v")) {
      double xyz[3];
      for (int i = 0; i < 3; i++)
        if (!nextTok(&line, &t) || parseDouble(t, &xyz[i]))
          return mesh_fail(b->err, MESH_ERR_FORMAT, "line %llu: vertex needs 3 numbers", (unsigned long long)ln);
      int r = b_addVertex(b, xyz);
      if (r) return r;
    } else if (tokEq(t, "f")) {
      int r = b_beginFace(b);
      if (r) return r;
      while (nextTok(&line, &t)) {
        if (*t.p == '#') break;
        Span num = t;
        const char *slash = memchr(t.p, '/', (size_t)(t.end - t.p));
        if (slash) num.end = slash;
        long long v;
        if (parseInt(num, &v) || v == 0)
          return mesh_fail(b->err, MESH_ERR_FORMAT, "line %llu: bad face index '%.*s'", (unsigned long long)ln,
                      (int)(t.end - t.p > 40 ? 40 : t.end - t.p), t.p);
        if (v < 0) {
          if (-v > (long long)b->nv)
            return mesh_fail(b->err, MESH_ERR_FORMAT, "line %llu: relative index %lld before the first vertex",
                        (unsigned long long)ln, v);
          v += b->nv;
        } else {
          if (v > (long long)MESH_MAX_VERTICES)
            return mesh_fail(b->err, MESH_ERR_LIMIT, "line %llu: face index %lld beyond the vertex limit", (unsigned long long)ln, v);
          v -= 1;
        }
        if ((r = b_addCorner(b, (uint32_t)v))) return r;
      }
      b_endFace(b);
    }
    /* other records (vt, vn, g, o, s, usemtl, l, ...) carry nothing we keep */
  }
  if (records && !b->nv && !b->nf) return mesh_fail(b->err, MESH_ERR_FORMAT, "OBJ: no vertex or face records (not a mesh file?)");
  return 0;
}

/* ---- OFF ------------------------------------------------------------------------------------------- */
/* Next line with content, '#' comments removed (quant comments are honoured). */
static int offLine(Build *b, Span *buf, Span *line, uint64_t *ln, int *bad) {
  Span t;
  *bad = 0;
  while (nextLine(buf, line)) {
    (*ln)++;
    const char *h = memchr(line->p, '#', (size_t)(line->end - line->p));
    if (h) {
      Span rest = {h + 1, line->end};
      if (parseQuant(rest, b) < 0) { *bad = 1; return 0; }
      line->end = h;
    }
    Span probe = *line;
    if (nextTok(&probe, &t)) return 1;
  }
  return 0;
}

static int isOffKeyword(Span t) {
  /* [ST][C][N][4][n]OFF */
  size_t n = (size_t)(t.end - t.p);
  if (n < 3 || memcmp(t.end - 3, "OFF", 3)) return 0;
  const char *p = t.p, *e = t.end - 3;
  if (e - p >= 2 && p[0] == 'S' && p[1] == 'T') p += 2;
  if (p < e && *p == 'C') p++;
  if (p < e && *p == 'N') p++;
  if (p < e && *p == '4') p++;
  if (p < e && *p == 'n') p++;
  return p == e;
}

static int readOff(Build *b, Span buf) {
  Span line, t;
  uint64_t ln = 0;
  int bad;
  if (!offLine(b, &buf, &line, &ln, &bad) || !nextTok(&line, &t) || !isOffKeyword(t))
    return mesh_fail(b->err, MESH_ERR_FORMAT, bad ? "bad sublift quant comment" : "OFF: missing OFF keyword");
  if (memchr(t.p, '4', (size_t)(t.end - t.p)) || memchr(t.p, 'n', (size_t)(t.end - t.p)))
    return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF: only 3-dimensional OFF is supported");
  Span rest = line, probe = line;
  if (nextTok(&probe, &t)) { /* counts on the keyword line */
    if (tokEq(t, "BINARY")) return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF: binary OFF is not supported");
  } else if (!offLine(b, &buf, &rest, &ln, &bad)) {
    return mesh_fail(b->err, MESH_ERR_FORMAT, bad ? "bad sublift quant comment" : "OFF: missing counts line");
  }
  long long nv, nf, ne = 0;
  if (!nextTok(&rest, &t) || parseInt(t, &nv) || !nextTok(&rest, &t) || parseInt(t, &nf) ||
      (nextTok(&rest, &t) && parseInt(t, &ne)) || nv < 0 || nf < 0)
    return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF line %llu: bad counts", (unsigned long long)ln);
  if (nv > (long long)MESH_MAX_VERTICES) return mesh_fail(b->err, MESH_ERR_LIMIT, "OFF: %lld vertices exceed the limit", nv);
  if (nf > (long long)MESH_MAX_FACES) return mesh_fail(b->err, MESH_ERR_LIMIT, "OFF: %lld faces exceed the limit", nf);
  /* a vertex line takes >= 6 bytes ("0 0 0\n"), a face line >= 2 */
  long long left = (long long)(buf.end - buf.p);
  if (nv * 6 + nf * 2 > left + 2)
    return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF: truncated (%lld vertices and %lld faces do not fit in %lld bytes)", nv, nf, left);
  int r;
  if ((r = b_growV(b, (uint32_t)nv))) return r;
  if (nf && (r = b_growF(b, (uint32_t)nf))) return r;
  for (long long i = 0; i < nv; i++) {
    if (!offLine(b, &buf, &line, &ln, &bad))
      return mesh_fail(b->err, MESH_ERR_FORMAT, bad ? "bad sublift quant comment" : "OFF: truncated after %lld of %lld vertices", i, nv);
    double xyz[3];
    for (int c = 0; c < 3; c++)
      if (!nextTok(&line, &t) || parseDouble(t, &xyz[c]))
        return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF line %llu: vertex needs 3 numbers", (unsigned long long)ln);
    if ((r = b_addVertex(b, xyz))) return r;
  }
  for (long long i = 0; i < nf; i++) {
    if (!offLine(b, &buf, &line, &ln, &bad))
      return mesh_fail(b->err, MESH_ERR_FORMAT, bad ? "bad sublift quant comment" : "OFF: truncated after %lld of %lld faces", i, nf);
    long long k, v;
    if (!nextTok(&line, &t) || parseInt(t, &k) || k < 0)
      return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF line %llu: bad face corner count", (unsigned long long)ln);
    if (k > (long long)MESH_MAX_FACE_DEGREE)
      return mesh_fail(b->err, MESH_ERR_LIMIT, "OFF line %llu: face has %lld corners (limit %u)", (unsigned long long)ln, k, MESH_MAX_FACE_DEGREE);
    if ((r = b_beginFace(b))) return r;
    for (long long j = 0; j < k; j++) {
      if (!nextTok(&line, &t) || parseInt(t, &v) || v < 0 || v > (long long)UINT32_MAX - 1)
        return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF line %llu: face needs %lld vertex indices", (unsigned long long)ln, k);
      if ((r = b_addCorner(b, (uint32_t)v))) return r;
    }
    b_endFace(b); /* anything after the indices is a colour */
  }
  if (offLine(b, &buf, &line, &ln, &bad) || bad)
    return mesh_fail(b->err, MESH_ERR_FORMAT, "OFF line %llu: data after %lld vertices and %lld faces", (unsigned long long)ln, nv, nf);
  return 0;
}

/* ---- PLY ------------------------------------------------------------------------------------------- */
typedef enum { P_I8, P_U8, P_I16, P_U16, P_I32, P_U32, P_F32, P_F64 } PType;
static const unsigned k_psize[] = {1, 1, 2, 2, 4, 4, 4, 8};
static const struct { const char *name; PType t; } k_ptypes[] = {
  {"char", P_I8}, {"int8", P_I8}, {"uchar", P_U8}, {"uint8", P_U8}, {"short", P_I16}, {"int16", P_I16},
  {"ushort", P_U16}, {"uint16", P_U16}, {"int", P_I32}, {"int32", P_I32}, {"uint", P_U32}, {"uint32", P_U32},
  {"float", P_F32}, {"float32", P_F32}, {"double", P_F64}, {"float64", P_F64},
};

enum { ROLE_SKIP, ROLE_X, ROLE_Y, ROLE_Z, ROLE_FACE };
#define PLY_MAX_ELEMS 32
#define PLY_MAX_PROPS 64

typedef struct { PType type, countType; int isList, role; } PProp;
typedef struct { uint64_t count; int nprops, isVertex, isFace; PProp props[PLY_MAX_PROPS]; } PElem;
typedef struct {
  int format; /* 0 ascii, 1 LE, 2 BE */
  int nelems;
  PElem elems[PLY_MAX_ELEMS];
} PHeader;

static int plyType(Span t, PType *out) {
  for (size_t i = 0; i < sizeof k_ptypes / sizeof k_ptypes[0]; i++)
    if (tokEq(t, k_ptypes[i].name)) { *out = k_ptypes[i].t; return 0; }
  return -1;
}

static double plyBin(PType t, const unsigned char *p, int be) {
  unsigned char b[8];
  unsigned n = k_psize[t];
  for (unsigned i = 0; i < n; i++) b[i] = be ? p[n - 1 - i] : p[i];
  switch (t) {
    case P_I8: return (int8_t)b[0];
    case P_U8: return b[0];
    case P_I16: { int16_t v; memcpy(&v, b, 2); return v; }
    case P_U16: { uint16_t v; memcpy(&v, b, 2); return v; }
    case P_I32: { int32_t v; memcpy(&v, b, 4); return v; }
    case P_U32: { uint32_t v; memcpy(&v, b, 4); return v; }
    case P_F32: { float v; memcpy(&v, b, 4); return v; }
    case P_F64: { double v; memcpy(&v, b, 8); return v; }
  }
  return 0;
}

static int plyText(PType t, Span tok, double *out) {
  if (t == P_F32 || t == P_F64) return parseDouble(tok, out);
  long long v;
  if (parseInt(tok, &v)) return -1;
  static const long long lo[] = {-128, 0, -32768, 0, -2147483648LL, 0};
  static const long long hi[] = {127, 255, 32767, 65535, 2147483647LL, 4294967295LL};
  if (v < lo[t] || v > hi[t]) return -1;
  *out = (double)v;
  return 0;
}

static int plyHeader(Build *b, Span *buf, PHeader *h) {
  Span line, t;
  memset(h, 0, sizeof *h);
  h->format = -1;
  if (!nextLine(buf, &line) || !tokEq(line, "ply")) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: missing 'ply' magic");
  int haveEnd = 0;
  while (nextLine(buf, &line)) {
    if (!nextTok(&line, &t)) continue;
    if (tokEq(t, "end_header")) { haveEnd = 1; break; }
    if (tokEq(t, "comment")) {
      if (parseQuant(line, b) < 0) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad sublift quant comment");
    } else if (tokEq(t, "obj_info")) {
    } else if (tokEq(t, "format")) {
      if (!nextTok(&line, &t)) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad format line");
      if (tokEq(t, "ascii")) h->format = 0;
      else if (tokEq(t, "binary_little_endian")) h->format = 1;
      else if (tokEq(t, "binary_big_endian")) h->format = 2;
      else return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: unknown format '%.*s'", (int)(t.end - t.p > 40 ? 40 : t.end - t.p), t.p);
      if (!nextTok(&line, &t) || !tokEq(t, "1.0")) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: unsupported version");
    } else if (tokEq(t, "element")) {
      if (h->nelems == PLY_MAX_ELEMS) return mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: more than %d elements", PLY_MAX_ELEMS);
      PElem *e = &h->elems[h->nelems++];
      long long c;
      Span name;
      if (!nextTok(&line, &name) || !nextTok(&line, &t) || parseInt(t, &c) || c < 0 || nextTok(&line, &t))
        return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad element line");
      e->isVertex = tokEq(name, "vertex");
      e->isFace = tokEq(name, "face");
      for (int i = 0; i + 1 < h->nelems; i++)
        if ((e->isVertex && h->elems[i].isVertex) || (e->isFace && h->elems[i].isFace))
          return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: duplicate element '%.*s'", (int)(name.end - name.p), name.p);
      if (e->isVertex && c > (long long)MESH_MAX_VERTICES)
        return mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: %lld vertices exceed the limit %u", c, MESH_MAX_VERTICES);
      if (e->isFace && c > (long long)MESH_MAX_FACES)
        return mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: %lld faces exceed the limit %u", c, MESH_MAX_FACES);
      if (c > (long long)UINT32_MAX) return mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: element count %lld too large", c);
      e->count = (uint64_t)c;
    } else if (tokEq(t, "property")) {
      if (!h->nelems) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: property before any element");
      PElem *e = &h->elems[h->nelems - 1];
      if (e->nprops == PLY_MAX_PROPS) return mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: more than %d properties", PLY_MAX_PROPS);
      PProp *p = &e->props[e->nprops++];
      Span name;
      if (!nextTok(&line, &t)) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad property line");
      if (tokEq(t, "list")) {
        p->isList = 1;
        if (!nextTok(&line, &t) || plyType(t, &p->countType) || p->countType >= P_F32)
          return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad list count type");
        if (!nextTok(&line, &t) || plyType(t, &p->type)) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad list item type");
      } else if (plyType(t, &p->type)) {
        return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: unknown property type '%.*s'", (int)(t.end - t.p > 40 ? 40 : t.end - t.p), t.p);
      }
      if (!nextTok(&line, &name) || nextTok(&line, &t)) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: bad property line");
      p->role = ROLE_SKIP;
      if (e->isVertex && !p->isList) {
        if (tokEq(name, "x")) p->role = ROLE_X;
        else if (tokEq(name, "y")) p->role = ROLE_Y;
        else if (tokEq(name, "z")) p->role = ROLE_Z;
      }
      if (e->isFace && p->isList && (tokEq(name, "vertex_indices") || tokEq(name, "vertex_index"))) {
        for (int i = 0; i + 1 < e->nprops; i++)
          if (e->props[i].role == ROLE_FACE) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: two face index lists");
        p->role = ROLE_FACE;
      }
      for (int i = 0; i + 1 < e->nprops; i++)
        if (p->role != ROLE_SKIP && e->props[i].role == p->role)
          return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: duplicate vertex coordinate property");
    } else {
      return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: unknown header line '%.*s'", (int)(t.end - t.p > 40 ? 40 : t.end - t.p), t.p);
    }
  }
  if (!haveEnd) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: truncated header (no end_header)");
  if (h->format < 0) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: missing format line");
  for (int i = 0; i < h->nelems; i++) {
    const PElem *e = &h->elems[i];
    if (e->isVertex) {
      int got = 0;
      for (int j = 0; j < e->nprops; j++) got |= e->props[j].role >= ROLE_X && e->props[j].role <= ROLE_Z ? 1 << e->props[j].role : 0;
      if (got != 14) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: vertex element lacks x, y or z");
    }
    if (e->isFace) {
      int got = 0;
      for (int j = 0; j < e->nprops; j++) got |= e->props[j].role == ROLE_FACE;
      if (!got && e->count) return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: face element lacks vertex_indices");
    }
  }
  return 0;
}

static int readPly(Build *b, Span buf) {
  PHeader *h = malloc(sizeof *h);
  if (!h) return mesh_fail(b->err, MESH_ERR_MEMORY, "out of memory");
  int r = plyHeader(b, &buf, h);
  if (r) { free(h); return r; }
  const unsigned char *p = (const unsigned char *)buf.p, *end = (const unsigned char *)buf.end;
  uint64_t left = (uint64_t)(end - p), need = 0;
  for (int i = 0; i < h->nelems; i++) {
    const PElem *e = &h->elems[i];
    uint64_t min = 0;
    for (int j = 0; j < e->nprops; j++)
      min += h->format ? k_psize[e->props[j].isList ? e->props[j].countType : e->props[j].type] : 1;
    need += e->count * min; /* count < 2^32, min <= 64*8: no overflow */
  }
  if (need > left + (h->format ? 0 : 1)) {
    free(h);
    return mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: truncated (header counts need at least %llu data bytes, file has %llu)",
                (unsigned long long)need, (unsigned long long)left);
  }
  int be = h->format == 2;
  Span text = buf, tok;
  for (int i = 0; i < h->nelems && !r; i++) {
    const PElem *e = &h->elems[i];
    if (!e->nprops) continue;
    if (e->isVertex && (r = b_growV(b, (uint32_t)e->count))) break;
    if (e->isFace && e->count && (r = b_growF(b, (uint32_t)e->count))) break;
    for (uint64_t k = 0; k < e->count && !r; k++) {
      double xyz[3] = {0, 0, 0};
      if (e->isFace && (r = b_beginFace(b))) break;
      for (int j = 0; j < e->nprops && !r; j++) {
        const PProp *pp = &e->props[j];
        double v;
        uint64_t n = 1;
        if (pp->isList) {
          if (h->format) {
            if ((uint64_t)(end - p) < k_psize[pp->countType]) { r = -1; break; }
            v = plyBin(pp->countType, p, be);
            p += k_psize[pp->countType];
          } else if (!nextTok(&text, &tok) || plyText(pp->countType, tok, &v)) { r = -1; break; }
          if (v < 0) { r = mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: negative list count in element %llu", (unsigned long long)k); break; }
          n = (uint64_t)v;
          if (pp->role == ROLE_FACE && n > MESH_MAX_FACE_DEGREE) {
            r = mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: face %llu has %llu corners (limit %u)", (unsigned long long)k,
                     (unsigned long long)n, MESH_MAX_FACE_DEGREE);
            break;
          }
        }
        if (h->format && (uint64_t)(end - p) / k_psize[pp->type] < n) { r = -1; break; }
        for (uint64_t q = 0; q < n; q++) {
          if (h->format) {
            v = plyBin(pp->type, p, be);
            p += k_psize[pp->type];
          } else if (!nextTok(&text, &tok) || plyText(pp->type, tok, &v)) { r = -1; break; }
          if (pp->role >= ROLE_X && pp->role <= ROLE_Z) {
            if (!isfinite(v)) { r = mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: vertex %llu has a non-finite coordinate", (unsigned long long)k); break; }
            if (pp->type == P_U32 && v > 2147483647.0) {
              r = mesh_fail(b->err, MESH_ERR_LIMIT, "PLY: vertex %llu: coordinate %.0f outside int32", (unsigned long long)k, v);
              break;
            }
            xyz[pp->role - ROLE_X] = v;
          } else if (pp->role == ROLE_FACE) {
            if (!(v >= 0 && v <= 4294967294.0) || v != floor(v)) {
              r = mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: face %llu has a bad vertex index", (unsigned long long)k);
              break;
            }
            if ((r = b_addCorner(b, (uint32_t)v))) break;
          }
        }
      }
      if (r) break;
      if (e->isVertex) r = b_addVertex(b, xyz);
      if (e->isFace) b_endFace(b);
    }
  }
  if (r == -1) r = mesh_fail(b->err, MESH_ERR_FORMAT, h->format ? "PLY: truncated binary data" : "PLY: truncated or malformed ascii data");
  if (!r) {
    if (h->format ? p != end : nextTok(&text, &tok))
      r = mesh_fail(b->err, MESH_ERR_FORMAT, "PLY: data after the last element (counts do not match the file)");
  }
  free(h);
  return r;
}

/* ---- entry points ---------------------------------------------------------------------------------- */
mesh_Format mesh_formatFromPath(const char *path) {
  const char *dot = path ? strrchr(path, '.') : NULL;
  if (!dot) return MESH_FMT_AUTO;
  char ext[8] = {0};
  for (size_t i = 0; i < 7 && dot[1 + i]; i++) ext[i] = (char)tolower((unsigned char)dot[1 + i]);
  if (!strcmp(ext, "obj")) return MESH_FMT_OBJ;
  if (!strcmp(ext, "ply")) return MESH_FMT_PLY;
  if (!strcmp(ext, "off")) return MESH_FMT_OFF;
  return MESH_FMT_AUTO;
}

mesh_Format mesh_sniffFormat(const void *data, size_t n) {
  const char *s = data;
  if (n >= 4 && !memcmp(s, "ply", 3) && (s[3] == '\n' || s[3] == '\r')) return MESH_FMT_PLY;
  Span buf = {s, s + n}, line, t;
  while (nextLine(&buf, &line)) {
    if (!nextTok(&line, &t)) continue;
    if (*t.p == '#') continue;
    return isOffKeyword(t) ? MESH_FMT_OFF : MESH_FMT_OBJ;
  }
  return MESH_FMT_OBJ;
}

int mesh_readMem(mesh_Mesh *m, const void *data, size_t n, mesh_Format fmt, mesh_Err *err) {
  if (!m || (!data && n)) return mesh_fail(err, MESH_ERR_PARAM, "mesh_readMem: NULL argument");
  memset(m, 0, sizeof *m);
  Build b;
  memset(&b, 0, sizeof b);
  b.err = err;
  if (fmt == MESH_FMT_AUTO) fmt = mesh_sniffFormat(data, n);
  Span buf = {data, (const char *)data + n};
  int r;
  switch (fmt) {
    case MESH_FMT_OBJ: r = readObj(&b, buf); break;
    case MESH_FMT_PLY: r = readPly(&b, buf); break;
    case MESH_FMT_OFF: r = readOff(&b, buf); break;
    default: r = mesh_fail(err, MESH_ERR_PARAM, "unknown mesh format %d", (int)fmt);
  }
  if (!r) r = b_finish(&b, m);
  b_free(&b);
  if (r) mesh_free(m);
  return r;
}

int mesh_read(mesh_Mesh *m, const char *path, mesh_Format fmt, mesh_Err *err) {
  if (!m || !path) return mesh_fail(err, MESH_ERR_PARAM, "mesh_read: NULL argument");
  memset(m, 0, sizeof *m);
  FILE *f = fopen(path, "rb");
  if (!f) return mesh_fail(err, MESH_ERR_IO, "cannot open %s: %s", path, strerror(errno));
  char *data = NULL;
  size_t n = 0, cap = 0;
  int r = 0;
  for (;;) {
    if (n == cap) {
      size_t nc = cap ? cap * 2 : 1 << 16;
      char *p = nc > cap ? realloc(data, nc) : NULL;
      if (!p) { r = mesh_fail(err, MESH_ERR_MEMORY, "out of memory reading %s", path); break; }
      data = p;
      cap = nc;
    }
    size_t got = fread(data + n, 1, cap - n, f);
    n += got;
    if (got == 0) {
      if (ferror(f)) r = mesh_fail(err, MESH_ERR_IO, "cannot read %s", path);
      break;
    }
  }
  fclose(f);
  if (!r) {
    if (fmt == MESH_FMT_AUTO) {
      /* PLY and OFF magic is definitive; the extension decides otherwise */
      mesh_Format sniff = mesh_sniffFormat(data, n), ext = mesh_formatFromPath(path);
      fmt = sniff != MESH_FMT_OBJ || ext == MESH_FMT_AUTO ? sniff : ext;
    }
    r = mesh_readMem(m, data, n, fmt, err);
  }
  free(data);
  return r;
}

/* ---- writers --------------------------------------------------------------------------------------- */
typedef struct { char *p; size_t n, cap; int oom; } Out;

static void o_reserve(Out *o, size_t extra) {
  if (o->oom || o->n + extra <= o->cap) return;
  size_t cap = o->cap ? o->cap : 4096;
  while (cap < o->n + extra) cap *= 2;
  char *p = realloc(o->p, cap);
  if (!p) { o->oom = 1; return; }
  o->p = p;
  o->cap = cap;
}

static void o_put(Out *o, const void *src, size_t n) {
  o_reserve(o, n);
  if (o->oom) return;
  memcpy(o->p + o->n, src, n);
  o->n += n;
}

static void o_printf(Out *o, const char *fmt, ...) {
  char tmp[256];
  va_list ap;
  va_start(ap, fmt);
  int k = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (k > 0) o_put(o, tmp, (size_t)k < sizeof tmp ? (size_t)k : sizeof tmp - 1);
}

static void o_bin(Out *o, const void *v, unsigned size, int be) {
  unsigned char b[8];
  memcpy(b, v, size);
  if (be)
    for (unsigned i = 0; i < size / 2; i++) { unsigned char c = b[i]; b[i] = b[size - 1 - i]; b[size - 1 - i] = c; }
  o_put(o, b, size);
}

/* Coordinate c of vertex i as written (double) for float output. */
static double outCoord(const mesh_Mesh *m, size_t i, int c) {
  if (m->fpos) return m->fpos[3 * i + c];
  double v = m->ipos[3 * i + c];
  return m->hasQuant ? m->origin[c] + m->step * v : v;
}

/* Text of one coordinate: %d for integers, %.17g for doubles (exact round trip). */
static void o_coord(Out *o, const mesh_Mesh *m, size_t i, int c, int asFloat) {
  if (m->ipos && !asFloat) o_printf(o, "%d", m->ipos[3 * i + c]);
  else o_printf(o, "%.17g", outCoord(m, i, c));
}

static void o_quantComment(Out *o, const mesh_Mesh *m, const char *lead) {
  o_printf(o, "%ssublift quant origin %.17g %.17g %.17g step %.17g\n", lead, m->origin[0], m->origin[1], m->origin[2], m->step);
}

int mesh_writeMem(const mesh_Mesh *m, const mesh_WriteOpts *opt, void **bufOut, size_t *nOut, mesh_Err *err) {
  mesh_WriteOpts def = {MESH_FMT_PLY, MESH_PLY_BINARY_LE, 0};
  if (!opt) opt = &def;
  if (!m || !bufOut || !nOut || (!m->ipos && !m->fpos && m->nv) || !m->faceStart)
    return mesh_fail(err, MESH_ERR_PARAM, "mesh_writeMem: bad arguments");
  *bufOut = NULL;
  *nOut = 0;
  mesh_Format fmt = opt->fmt == MESH_FMT_AUTO ? MESH_FMT_PLY : opt->fmt;
  int asFloat = m->fpos || opt->asFloat;
  int quantNote = m->ipos && m->hasQuant && !asFloat;
  uint32_t maxDeg = 0;
  for (uint32_t f = 0; f < m->nf; f++) {
    if (m->faceStart[f + 1] < m->faceStart[f]) return mesh_fail(err, MESH_ERR_PARAM, "face %u: bad faceStart", f);
    uint32_t d = m->faceStart[f + 1] - m->faceStart[f];
    if (d > maxDeg) maxDeg = d;
  }
  for (uint32_t i = 0; i < m->faceStart[m->nf]; i++)
    if (m->faceIdx[i] > INT32_MAX) return mesh_fail(err, MESH_ERR_PARAM, "corner %u: index does not fit a PLY int", i);
  Out o = {0};
  if (fmt == MESH_FMT_PLY) {
    int be = opt->ply == MESH_PLY_BINARY_BE, ascii = opt->ply == MESH_PLY_ASCII;
    o_printf(&o, "ply\nformat %s 1.0\ncomment written by sublift\n",
             ascii ? "ascii" : be ? "binary_big_endian" : "binary_little_endian");
    if (quantNote) o_quantComment(&o, m, "comment ");
    const char *ct = asFloat ? "double" : "int";
    o_printf(&o, "element vertex %u\nproperty %s x\nproperty %s y\nproperty %s z\n", m->nv, ct, ct, ct);
    o_printf(&o, "element face %u\nproperty list %s int vertex_indices\nend_header\n", m->nf, maxDeg > 255 ? "uint" : "uchar");
    for (size_t i = 0; i < m->nv && !o.oom; i++) {
      for (int c = 0; c < 3; c++) {
        if (ascii) {
          if (c) o_put(&o, " ", 1);
          o_coord(&o, m, i, c, asFloat);
        } else if (asFloat) {
          double d = outCoord(m, i, c);
          o_bin(&o, &d, 8, be);
        } else {
          o_bin(&o, &m->ipos[3 * i + c], 4, be);
        }
      }
      if (ascii) o_put(&o, "\n", 1);
    }
    for (uint32_t f = 0; f < m->nf && !o.oom; f++) {
      uint32_t s = m->faceStart[f], d = m->faceStart[f + 1] - s;
      if (ascii) o_printf(&o, "%u", d);
      else if (maxDeg > 255) o_bin(&o, &d, 4, be);
      else { unsigned char c = (unsigned char)d; o_put(&o, &c, 1); }
      for (uint32_t j = 0; j < d; j++) {
        int32_t v = (int32_t)m->faceIdx[s + j];
        if (ascii) o_printf(&o, " %d", v);
        else o_bin(&o, &v, 4, be);
      }
      if (ascii) o_put(&o, "\n", 1);
    }
  } else if (fmt == MESH_FMT_OBJ || fmt == MESH_FMT_OFF) {
    int off = fmt == MESH_FMT_OFF;
    if (off) o_printf(&o, "OFF\n");
    o_printf(&o, "# written by sublift\n");
    if (quantNote) o_quantComment(&o, m, "# ");
    if (off) o_printf(&o, "%u %u 0\n", m->nv, m->nf);
    for (size_t i = 0; i < m->nv && !o.oom; i++) {
      if (!off) o_put(&o, "v ", 2);
      for (int c = 0; c < 3; c++) {
        if (c) o_put(&o, " ", 1);
        o_coord(&o, m, i, c, asFloat);
      }
      o_put(&o, "\n", 1);
    }
    for (uint32_t f = 0; f < m->nf && !o.oom; f++) {
      uint32_t s = m->faceStart[f], d = m->faceStart[f + 1] - s;
      if (off) o_printf(&o, "%u", d);
      else o_put(&o, "f", 1);
      for (uint32_t j = 0; j < d; j++) o_printf(&o, " %u", m->faceIdx[s + j] + (off ? 0 : 1));
      o_put(&o, "\n", 1);
    }
  } else {
    return mesh_fail(err, MESH_ERR_PARAM, "unknown mesh format %d", (int)fmt);
  }
  if (o.oom) {
    free(o.p);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory writing mesh");
  }
  *bufOut = o.p;
  *nOut = o.n;
  return 0;
}

int mesh_write(const mesh_Mesh *m, const char *path, const mesh_WriteOpts *opt, mesh_Err *err) {
  if (!path) return mesh_fail(err, MESH_ERR_PARAM, "mesh_write: NULL path");
  mesh_WriteOpts o = {MESH_FMT_AUTO, MESH_PLY_BINARY_LE, 0};
  if (opt) o = *opt;
  if (o.fmt == MESH_FMT_AUTO) o.fmt = mesh_formatFromPath(path);
  void *buf;
  size_t n;
  int r = mesh_writeMem(m, &o, &buf, &n, err);
  if (r) return r;
  FILE *f = fopen(path, "wb");
  if (!f) {
    free(buf);
    return mesh_fail(err, MESH_ERR_IO, "cannot create %s: %s", path, strerror(errno));
  }
  size_t put = fwrite(buf, 1, n, f);
  free(buf);
  if (fclose(f) != 0 || put != n) return mesh_fail(err, MESH_ERR_IO, "cannot write %s", path);
  return 0;
}

/* ---- quantization, copy ---------------------------------------------------------------------------- */
int mesh_quantize(mesh_Mesh *m, int bits, double step, mesh_Err *err) {
  if (!m) return mesh_fail(err, MESH_ERR_PARAM, "mesh_quantize: NULL mesh");
  if (bits && step != 0) return mesh_fail(err, MESH_ERR_PARAM, "give either a bit count or a step, not both");
  if (m->ipos) {
    if (!bits && step == 0) return 0;
    return mesh_fail(err, MESH_ERR_PARAM, "coordinates are already integers; quantization applies to float input only");
  }
  if (!bits && step == 0) return mesh_fail(err, MESH_ERR_PARAM, "float coordinates need quantization (--bits or --step)");
  if (bits < 0 || bits > 24) return mesh_fail(err, MESH_ERR_PARAM, "bits must be in 1..24 (got %d)", bits);
  if (!bits && !(step > 0 && isfinite(step))) return mesh_fail(err, MESH_ERR_PARAM, "step must be positive");
  size_t n3 = 3 * (size_t)m->nv;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  for (size_t i = 0; i < n3; i++) {
    double v = m->fpos[i];
    if (!isfinite(v)) return mesh_fail(err, MESH_ERR_PARAM, "vertex %zu has a non-finite coordinate", i / 3);
    int c = (int)(i % 3);
    if (i < 3 || v < lo[c]) lo[c] = v;
    if (i < 3 || v > hi[c]) hi[c] = v;
  }
  double origin[3] = {0, 0, 0};
  double maxI = LIFT_MAX_COORD;
  if (bits) {
    double ext = 0;
    for (int c = 0; c < 3; c++) {
      origin[c] = lo[c];
      if (hi[c] - lo[c] > ext) ext = hi[c] - lo[c];
    }
    if (!isfinite(ext)) return mesh_fail(err, MESH_ERR_LIMIT, "bounding box extent overflows a double");
    maxI = (double)((1u << bits) - 1);
    step = ext > 0 ? ext / maxI : 1.0;
  }
  int32_t *ip = malloc((n3 ? n3 : 1) * sizeof *ip);
  if (!ip) return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  for (size_t i = 0; i < n3; i++) {
    double q = floor((m->fpos[i] - origin[i % 3]) / step + 0.5);
    if (bits) q = q < 0 ? 0 : q > maxI ? maxI : q; /* only double rounding can push past the ends */
    else if (!(fabs(q) <= maxI)) {
      free(ip);
      return mesh_fail(err, MESH_ERR_LIMIT, "vertex %zu: coordinate %.17g / step %.17g exceeds %d", i / 3, m->fpos[i], step, LIFT_MAX_COORD);
    }
    ip[i] = (int32_t)q;
  }
  free(m->fpos);
  m->fpos = NULL;
  m->ipos = ip;
  m->hasQuant = 1;
  memcpy(m->origin, origin, sizeof origin);
  m->step = step;
  return 0;
}

int mesh_copy(mesh_Mesh *dst, const mesh_Mesh *src, mesh_Err *err) {
  if (!dst || !src || !src->faceStart) return mesh_fail(err, MESH_ERR_PARAM, "mesh_copy: bad arguments");
  memset(dst, 0, sizeof *dst);
  size_t n3 = 3 * (size_t)src->nv, nc = src->faceStart[src->nf];
  *dst = *src;
  dst->ipos = NULL;
  dst->fpos = NULL;
  dst->faceStart = malloc(((size_t)src->nf + 1) * sizeof(uint32_t));
  dst->faceIdx = malloc((nc ? nc : 1) * sizeof(uint32_t));
  if (src->ipos) dst->ipos = malloc((n3 ? n3 : 1) * sizeof(int32_t));
  else dst->fpos = malloc((n3 ? n3 : 1) * sizeof(double));
  if (!dst->faceStart || !dst->faceIdx || (!dst->ipos && !dst->fpos)) {
    mesh_free(dst);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  }
  memcpy(dst->faceStart, src->faceStart, ((size_t)src->nf + 1) * sizeof(uint32_t));
  if (nc) memcpy(dst->faceIdx, src->faceIdx, nc * sizeof(uint32_t));
  if (n3) {
    if (src->ipos) memcpy(dst->ipos, src->ipos, n3 * sizeof(int32_t));
    else memcpy(dst->fpos, src->fpos, n3 * sizeof(double));
  }
  return 0;
}
