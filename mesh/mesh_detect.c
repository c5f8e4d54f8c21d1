/* mesh_detect.c -- subdivision-connectivity detection (Taubin-style): label the fine vertices (quad,
 * tri) or faces (dual) from a seed, propagate, build the coarse mesh, verify the step exactly against
 * mesh_buildHier, recurse. Each connected component is detected on its own; the result is the largest
 * level count valid for all of them, mapped onto the normative hierarchy numbering by rebuilding the
 * hierarchy from the found base and matching level by level. Linear time and memory per level. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_hier.h"

#define NONE UINT32_MAX
#define MSG 256

enum { TY_V = 1, TY_E = 2, TY_F = 3, TY_C = 4 }; /* origin of a fine vertex; C = dual corner */

/* A polygon mesh with half-edge connectivity. Half-edge h = corner h of the face list, from fi[h]
 * to the next corner of its face. */
typedef struct {
  uint32_t nv, nf;
  uint32_t *fs, *fi; /* faces (CSR)                                                    */
  uint32_t *hf;      /* half-edge -> face                                              */
  uint32_t *tw;      /* half-edge -> opposite half-edge or NONE (boundary)             */
  uint32_t *vh;      /* vertex -> first outgoing half-edge of its counter-clockwise fan */
  uint32_t *inId;    /* vertex -> input vertex id (NONE if it has none), for messages   */
} dm_Mesh;

/* One coarsening step: origins of the fine vertices and the coarse mesh. */
typedef struct dm_Step {
  uint8_t *ty;      /* TY_* per fine vertex                                                */
  uint32_t *oa, *ob; /* V: coarse vertex; E: coarse endpoints; F: coarse face; C: face, corner */
  dm_Mesh c;
  struct dm_Step *next;
} dm_Step;

/* Flat view of one level for the numbering match. */
typedef struct {
  uint32_t nv, nf;
  const uint32_t *fs, *fi;
  const uint8_t *ty;
  const uint32_t *oa, *ob;
} dm_View;

static void fmt(char *msg, const char *f, ...) {
  va_list ap;
  va_start(ap, f);
  vsnprintf(msg, MSG, f, ap);
  va_end(ap);
}

static void fmtAppend(char *msg, const char *f, ...) {
  size_t n = strlen(msg);
  va_list ap;
  va_start(ap, f);
  vsnprintf(msg + n, MSG - n, f, ap);
  va_end(ap);
}

static void vname(const dm_Mesh *m, uint32_t v, char *buf, size_t n) {
  if (m->inId && m->inId[v] != NONE) snprintf(buf, n, "vertex %u", m->inId[v]);
  else snprintf(buf, n, "coarse vertex %u", v);
}

static void meshFree(dm_Mesh *m) {
  free(m->fs); free(m->fi); free(m->hf); free(m->tw); free(m->vh); free(m->inId);
  memset(m, 0, sizeof *m);
}

static void stepFree(dm_Step *s) {
  while (s) {
    dm_Step *n = s->next;
    free(s->ty); free(s->oa); free(s->ob);
    meshFree(&s->c);
    free(s);
    s = n;
  }
}

static inline uint32_t heNext(const dm_Mesh *m, uint32_t h) {
  uint32_t f = m->hf[h];
  return h + 1 == m->fs[f + 1] ? m->fs[f] : h + 1;
}
static inline uint32_t hePrev(const dm_Mesh *m, uint32_t h) {
  uint32_t f = m->hf[h];
  return h == m->fs[f] ? m->fs[f + 1] - 1 : h - 1;
}

/* ---- pair index: (a, b) -> value, rows by a, sorted by b ------------------------------------- */
typedef struct {
  uint32_t nA;
  uint32_t *rs;
  uint64_t *ent; /* b << 32 | value */
} dm_Pairs;

static int cmpU64(const void *x, const void *y) {
  uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
  return (a > b) - (a < b);
}

static void pairsFree(dm_Pairs *p) {
  free(p->rs); free(p->ent);
  memset(p, 0, sizeof *p);
}

/* Keys (ka[i], kb[i]) with ka[i] < nA; the value of key i is i. */
static int pairsBuild(dm_Pairs *p, uint32_t nA, uint32_t n, const uint32_t *ka, const uint32_t *kb) {
  p->nA = nA;
  p->rs = calloc((size_t)nA + 1, sizeof *p->rs);
  p->ent = malloc(((size_t)n + 1) * sizeof *p->ent);
  if (!p->rs || !p->ent) { pairsFree(p); return MESH_ERR_MEMORY; }
  for (uint32_t i = 0; i < n; i++) p->rs[ka[i] + 1]++;
  for (uint32_t a = 0; a < nA; a++) p->rs[a + 1] += p->rs[a];
  for (uint32_t i = 0; i < n; i++) p->ent[p->rs[ka[i]]++] = (uint64_t)kb[i] << 32 | i;
  for (uint32_t a = nA; a > 0; a--) p->rs[a] = p->rs[a - 1];
  p->rs[0] = 0;
  for (uint32_t a = 0; a < nA; a++) {
    uint64_t *r = p->ent + p->rs[a];
    uint32_t len = p->rs[a + 1] - p->rs[a];
    if (len > 16) { qsort(r, len, sizeof *r, cmpU64); continue; }
    for (uint32_t i = 1; i < len; i++) { /* rows are short: insertion sort */
      uint64_t x = r[i];
      uint32_t j = i;
      while (j > 0 && r[j - 1] > x) { r[j] = r[j - 1]; j--; }
      r[j] = x;
    }
  }
  return 0;
}

static uint32_t pairsFind(const dm_Pairs *p, uint32_t a, uint32_t b) {
  if (a >= p->nA) return NONE;
  uint32_t lo = p->rs[a], hi = p->rs[a + 1];
  while (lo < hi) { /* first entry with key b */
    uint32_t mid = lo + (hi - lo) / 2;
    if ((uint32_t)(p->ent[mid] >> 32) < b) lo = mid + 1;
    else hi = mid;
  }
  if (lo < p->rs[a + 1] && (uint32_t)(p->ent[lo] >> 32) == b) return (uint32_t)p->ent[lo];
  return NONE;
}

/* ---- connectivity and validation --------------------------------------------------------------- */
/* Fills hf, tw, vh from fs/fi. MESH_ERR_INVALID (with msg) unless m is an oriented 2-manifold
 * (possibly with boundary) in which every vertex is used. */
static int meshConn(dm_Mesh *m, char *msg) {
  uint32_t nv = m->nv, nf = m->nf, nh = m->fs[nf];
  char vb[48], vb2[48];
  int r = 0;
  uint32_t *stamp = malloc(((size_t)nv + 1) * sizeof *stamp), *dest = malloc(((size_t)nh + 1) * sizeof *dest);
  m->hf = malloc(((size_t)nh + 1) * sizeof *m->hf);
  m->tw = malloc(((size_t)nh + 1) * sizeof *m->tw);
  m->vh = malloc(((size_t)nv + 1) * sizeof *m->vh);
  dm_Pairs out = {0};
  if (!stamp || !dest || !m->hf || !m->tw || !m->vh) { r = MESH_ERR_MEMORY; goto done; }
  for (uint32_t v = 0; v < nv; v++) stamp[v] = NONE;
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t b = m->fs[f], n = m->fs[f + 1] - b;
    if (n < 3 || n > MESH_MAX_FACE_DEGREE) {
      fmt(msg, "face %u has %u corners", f, n); r = MESH_ERR_INVALID; goto done;
    }
    for (uint32_t j = 0; j < n; j++) {
      uint32_t v = m->fi[b + j];
      if (stamp[v] == f) {
        vname(m, v, vb, sizeof vb);
        fmt(msg, "face %u repeats %s", f, vb); r = MESH_ERR_INVALID; goto done;
      }
      stamp[v] = f;
      m->hf[b + j] = f;
      dest[b + j] = m->fi[j + 1 < n ? b + j + 1 : b];
    }
  }
  if ((r = pairsBuild(&out, nv, nh, m->fi, dest)) < 0) goto done;
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t s = out.rs[v], e = out.rs[v + 1];
    if (s == e) {
      vname(m, v, vb, sizeof vb);
      fmt(msg, "%s is not used by any face", vb); r = MESH_ERR_INVALID; goto done;
    }
    for (uint32_t i = s + 1; i < e; i++)
      if ((out.ent[i] >> 32) == (out.ent[i - 1] >> 32)) {
        vname(m, v, vb, sizeof vb);
        vname(m, (uint32_t)(out.ent[i] >> 32), vb2, sizeof vb2);
        fmt(msg, "edge (%s, %s) is used twice in the same direction (inconsistent orientation or "
                 "non-manifold edge)", vb, vb2);
        r = MESH_ERR_INVALID; goto done;
      }
  }
  for (uint32_t h = 0; h < nh; h++) m->tw[h] = pairsFind(&out, dest[h], m->fi[h]);
  for (uint32_t v = 0; v < nv; v++) {
    uint32_t deg = out.rs[v + 1] - out.rs[v], h0 = (uint32_t)out.ent[out.rs[v]], h = h0, cnt = 1;
    for (;;) { /* clockwise to the start of the fan */
      uint32_t t = m->tw[h];
      if (t == NONE) break;
      t = heNext(m, t);
      if (t == h0) break;
      h = t;
    }
    m->vh[v] = h0 = h;
    for (;;) { /* counter-clockwise over the fan */
      uint32_t t = m->tw[hePrev(m, h)];
      if (t == NONE || t == h0) break;
      h = t;
      cnt++;
    }
    if (cnt != deg) {
      vname(m, v, vb, sizeof vb);
      fmt(msg, "%s is non-manifold (its faces form more than one fan)", vb);
      r = MESH_ERR_INVALID; goto done;
    }
  }
done:
  free(stamp); free(dest);
  pairsFree(&out);
  return r;
}

/* ---- labelings (one refinement step) ----------------------------------------------------------- */
static int stepAlloc(dm_Step *s, uint32_t nv) {
  s->ty = calloc((size_t)nv + 1, 1);
  s->oa = malloc(((size_t)nv + 1) * sizeof *s->oa);
  s->ob = malloc(((size_t)nv + 1) * sizeof *s->ob);
  if (!s->ty || !s->oa || !s->ob) return MESH_ERR_MEMORY;
  for (uint32_t i = 0; i < nv; i++) s->oa[i] = s->ob[i] = NONE;
  return 0;
}

/* Coarse vertex ids for the fine vertices labelled V, in fine order; inherits input ids. */
static int coarseVerts(const dm_Mesh *M, const uint8_t *lab, dm_Step *s) {
  uint32_t n = 0;
  for (uint32_t x = 0; x < M->nv; x++) n += lab[x] == TY_V;
  s->c.nv = n;
  s->c.inId = malloc(((size_t)n + 1) * sizeof *s->c.inId);
  if (!s->c.inId) return MESH_ERR_MEMORY;
  n = 0;
  for (uint32_t x = 0; x < M->nv; x++)
    if (lab[x] == TY_V) { s->oa[x] = n; s->c.inId[n++] = M->inId ? M->inId[x] : NONE; }
  return 0;
}

/* Records that fine vertex e is the edge point of coarse edge (a, b); the other side must agree. */
static int setEdge(const dm_Mesh *M, dm_Step *s, uint32_t e, uint32_t a, uint32_t b, char *msg) {
  char vb[48];
  if (s->ty[e] != TY_E) { vname(M, e, vb, sizeof vb); fmt(msg, "%s: labeling conflict", vb); return MESH_ERR_NOSTRUCT; }
  if (s->oa[e] == NONE) { s->oa[e] = a; s->ob[e] = b; return 0; }
  if (s->oa[e] == b && s->ob[e] == a) return 0;
  vname(M, e, vb, sizeof vb);
  fmt(msg, "%s: edge point of two different edges", vb);
  return MESH_ERR_NOSTRUCT;
}

static int setLabel(const dm_Mesh *M, uint8_t *lab, uint32_t x, uint8_t l, char *msg) {
  char vb[48];
  if (lab[x] == 0) lab[x] = l;
  else if (lab[x] != l) { vname(M, x, vb, sizeof vb); fmt(msg, "%s: labeling conflict", vb); return MESH_ERR_NOSTRUCT; }
  return 0;
}

/* Quad split: face label = corner index of its v vertex (f opposite, e between). */
static int labelQuad(const dm_Mesh *M, int variant, dm_Step *s, char *msg) {
  static const uint8_t role[4] = {TY_V, TY_E, TY_F, TY_E};
  uint32_t nf = M->nf, qn = 1, nc = 0;
  char vb[48];
  int r = 0;
  uint8_t *fl = malloc((size_t)nf + 1);
  uint32_t *q = malloc(((size_t)nf + 1) * sizeof *q), *ring = NULL;
  if (!fl || !q || (r = stepAlloc(s, M->nv)) < 0) { r = MESH_ERR_MEMORY; goto done; }
  memset(fl, 0xFF, nf);
  fl[0] = (uint8_t)variant;
  q[0] = 0;
  for (uint32_t qi = 0; qi < qn; qi++) {
    uint32_t f = q[qi], b = M->fs[f], vp = fl[f];
    for (uint32_t i = 0; i < 4; i++)
      if ((r = setLabel(M, s->ty, M->fi[b + i], role[(i - vp) & 3], msg)) < 0) goto done;
    for (uint32_t i = 0; i < 4; i++) {
      uint32_t t = M->tw[b + i];
      if (t == NONE) continue;
      uint32_t g = M->hf[t], j = t - M->fs[g], ri = (i - vp) & 3, ng;
      /* t runs x(i+1) -> x(i): x(i+1) is corner j of g, x(i) corner j+1; one of them is v or f */
      if (ri == 0 || ri == 2) ng = (j + 1 - ri) & 3;
      else ng = (j - ((i + 1 - vp) & 3)) & 3;
      if (fl[g] == 0xFF) { fl[g] = (uint8_t)ng; q[qn++] = g; }
      else if (fl[g] != ng) {
        vname(M, M->fi[b + i], vb, sizeof vb);
        fmt(msg, "%s: labeling conflict", vb); r = MESH_ERR_NOSTRUCT; goto done;
      }
    }
  }
  if (qn != nf) { fmt(msg, "mesh is not connected"); r = MESH_ERR_NOSTRUCT; goto done; }
  if ((r = coarseVerts(M, s->ty, s)) < 0) goto done;
  for (uint32_t x = 0; x < M->nv; x++) nc += s->ty[x] == TY_F;
  s->c.nf = nc;
  s->c.fs = malloc(((size_t)nc + 1) * sizeof *s->c.fs);
  s->c.fi = malloc(((size_t)nf + 1) * sizeof *s->c.fi);
  ring = malloc(((size_t)nf + 1) * sizeof *ring); /* edge points of the current coarse face */
  if (!s->c.fs || !s->c.fi || !ring) { r = MESH_ERR_MEMORY; goto done; }
  uint32_t k = 0, pos = 0;
  s->c.fs[0] = 0;
  for (uint32_t x = 0; x < M->nv; x++) {
    if (s->ty[x] != TY_F) continue;
    uint32_t h0 = M->vh[x], h = h0, n = 0, b0 = pos;
    do { /* counter-clockwise around the face point: corners c_i and edge points e(c_i, c_i+1) */
      uint32_t g = M->hf[h], j = h - M->fs[g];
      if (pos >= nf) { vname(M, x, vb, sizeof vb); fmt(msg, "%s: labeling conflict", vb); r = MESH_ERR_NOSTRUCT; goto done; }
      s->c.fi[pos++] = s->oa[M->fi[M->fs[g] + ((j + 2) & 3)]];
      ring[n++] = M->fi[M->fs[g] + ((j + 3) & 3)];
      h = M->tw[hePrev(M, h)];
      if (h == NONE) {
        vname(M, x, vb, sizeof vb);
        fmt(msg, "%s: face-type vertex on the boundary", vb); r = MESH_ERR_NOSTRUCT; goto done;
      }
    } while (h != h0);
    for (uint32_t i = 0; i < n; i++)
      if ((r = setEdge(M, s, ring[i], s->c.fi[b0 + i], s->c.fi[b0 + (i + 1) % n], msg)) < 0) goto done;
    s->oa[x] = k++;
    s->c.fs[k] = pos;
  }
  for (uint32_t x = 0; x < M->nv; x++)
    if (s->ty[x] == TY_E && s->oa[x] == NONE) {
      vname(M, x, vb, sizeof vb); fmt(msg, "%s: edge point without a face", vb); r = MESH_ERR_NOSTRUCT; goto done;
    }
done:
  free(fl); free(q); free(ring);
  return r;
}

/* 1-to-4 split: face label 0..2 = corner triangle with its v vertex at that corner, 3 = central. */
static int labelTri(const dm_Mesh *M, int variant, dm_Step *s, char *msg) {
  uint32_t nf = M->nf, qn = 1, nc = 0;
  char vb[48];
  int r = 0;
  uint8_t *fl = malloc((size_t)nf + 1);
  uint32_t *q = malloc(((size_t)nf + 1) * sizeof *q);
  if (!fl || !q || (r = stepAlloc(s, M->nv)) < 0) { r = MESH_ERR_MEMORY; goto done; }
  memset(fl, 0xFF, nf);
  fl[0] = (uint8_t)(variant == 0 ? 3 : variant - 1);
  q[0] = 0;
  for (uint32_t qi = 0; qi < qn; qi++) {
    uint32_t f = q[qi], b = M->fs[f], a = fl[f];
    for (uint32_t i = 0; i < 3; i++)
      if ((r = setLabel(M, s->ty, M->fi[b + i], a == i ? TY_V : TY_E, msg)) < 0) goto done;
    for (uint32_t i = 0; i < 3; i++) {
      uint32_t t = M->tw[b + i];
      if (t == NONE) continue;
      uint32_t g = M->hf[t], j = t - M->fs[g], ng;
      if (a == 3) ng = (j + 2) % 3;         /* neighbours of the central triangle: apex opposite */
      else if (i == a) ng = (j + 1) % 3;    /* the apex x(i) is corner j+1 of g */
      else if ((i + 1) % 3 == a) ng = j;    /* the apex x(i+1) is corner j of g */
      else ng = 3;                          /* the edge opposite the apex borders the central one */
      if (fl[g] == 0xFF) { fl[g] = (uint8_t)ng; q[qn++] = g; }
      else if (fl[g] != ng) {
        vname(M, M->fi[b + i], vb, sizeof vb);
        fmt(msg, "%s: labeling conflict", vb); r = MESH_ERR_NOSTRUCT; goto done;
      }
    }
  }
  if (qn != nf) { fmt(msg, "mesh is not connected"); r = MESH_ERR_NOSTRUCT; goto done; }
  if ((r = coarseVerts(M, s->ty, s)) < 0) goto done;
  for (uint32_t f = 0; f < nf; f++) nc += fl[f] == 3;
  s->c.nf = nc;
  s->c.fs = malloc(((size_t)nc + 1) * sizeof *s->c.fs);
  s->c.fi = malloc(((size_t)nc * 3 + 1) * sizeof *s->c.fi);
  if (!s->c.fs || !s->c.fi) { r = MESH_ERR_MEMORY; goto done; }
  uint32_t k = 0;
  for (uint32_t f = 0; f < nf; f++) {
    if (fl[f] != 3) continue;
    uint32_t b = M->fs[f], *c = s->c.fi + 3 * k;
    for (uint32_t j = 0; j < 3; j++) { /* coarse corner j+1 is the apex across central edge j */
      uint32_t t = M->tw[b + j];
      if (t == NONE) {
        vname(M, M->fi[b + j], vb, sizeof vb);
        fmt(msg, "%s: central triangle on the boundary", vb); r = MESH_ERR_NOSTRUCT; goto done;
      }
      uint32_t g = M->hf[t];
      c[(j + 1) % 3] = s->oa[M->fi[M->fs[g] + fl[g]]];
    }
    for (uint32_t j = 0; j < 3; j++)
      if ((r = setEdge(M, s, M->fi[b + j], c[j], c[(j + 1) % 3], msg)) < 0) goto done;
    s->c.fs[k] = 3 * k;
    k++;
  }
  s->c.fs[k] = 3 * k;
  for (uint32_t x = 0; x < M->nv; x++)
    if (s->ty[x] == TY_E && s->oa[x] == NONE) {
      vname(M, x, vb, sizeof vb); fmt(msg, "%s: edge point without a central triangle", vb);
      r = MESH_ERR_NOSTRUCT; goto done;
    }
done:
  free(fl); free(q);
  return r;
}

/* Doo-Sabin: every fine vertex has 4 faces F, E, V, E in ring order; ph[x] = ring index of its F. */
enum { FL_F = 1, FL_E = 2, FL_V = 3 };
static int labelDual(const dm_Mesh *M, int variant, dm_Step *s, char *msg) {
  uint32_t nv = M->nv, nf = M->nf, qn = 0;
  char vb[48];
  int r = 0;
  uint8_t *fl = calloc((size_t)nf + 1, 1), *ph = malloc((size_t)nv + 1);
  uint32_t *ring = malloc(((size_t)nv * 4 + 1) * sizeof *ring), *q = malloc(((size_t)nf + 1) * sizeof *q);
  uint32_t *vid = malloc(((size_t)nf + 1) * sizeof *vid);
  if (!fl || !ph || !ring || !q || !vid || (r = stepAlloc(s, nv)) < 0) { r = MESH_ERR_MEMORY; goto done; }
  memset(ph, 0xFF, nv);
  for (uint32_t x = 0; x < nv; x++) {
    uint32_t h = M->vh[x];
    for (int k = 0; k < 4; k++) { ring[4 * x + k] = M->hf[h]; h = M->tw[hePrev(M, h)]; }
  }
  /* seed vertex 0, then propagate through F- and V-faces (every vertex lies in one of each) */
  {
    uint32_t *vq = malloc(((size_t)nv + 1) * sizeof *vq), vn = 0;
    if (!vq) { r = MESH_ERR_MEMORY; goto done; }
    ph[0] = (uint8_t)variant;
    vq[vn++] = 0;
    for (uint32_t qi = 0; qi < vn || qn > 0;) {
      if (qi < vn) {
        uint32_t x = vq[qi++];
        for (uint32_t k = 0; k < 4; k++) {
          uint32_t g = ring[4 * x + k], d = (k - ph[x]) & 3;
          uint8_t l = d == 0 ? FL_F : d == 2 ? FL_V : FL_E;
          if (fl[g] == 0) { fl[g] = l; if (l != FL_E) q[qn++] = g; }
          else if (fl[g] != l) {
            vname(M, x, vb, sizeof vb); fmt(msg, "%s: labeling conflict", vb);
            r = MESH_ERR_NOSTRUCT; free(vq); goto done;
          }
        }
        continue;
      }
      uint32_t g = q[--qn];
      for (uint32_t h = M->fs[g]; h < M->fs[g + 1]; h++) {
        uint32_t y = M->fi[h], p = 0;
        if (ph[y] != 0xFF) continue; /* its ring was labelled (and checked) already */
        while (p < 4 && ring[4 * y + p] != g) p++;
        if (p == 4) { fmt(msg, "internal: face not in its vertex ring"); r = MESH_ERR_NOSTRUCT; free(vq); goto done; }
        ph[y] = (uint8_t)((fl[g] == FL_F ? p : p + 2) & 3);
        vq[vn++] = y;
      }
    }
    free(vq);
    if (vn != nv) { fmt(msg, "mesh is not connected"); r = MESH_ERR_NOSTRUCT; goto done; }
  }
  uint32_t ncv = 0, ncf = 0;
  for (uint32_t g = 0; g < nf; g++) {
    if (fl[g] == FL_E && M->fs[g + 1] - M->fs[g] != 4) {
      fmt(msg, "face %u: edge-type face is not a quad", g); r = MESH_ERR_NOSTRUCT; goto done;
    }
    vid[g] = fl[g] == FL_V ? ncv++ : fl[g] == FL_F ? ncf++ : NONE;
  }
  s->c.nv = ncv;
  s->c.nf = ncf;
  s->c.fs = malloc(((size_t)ncf + 1) * sizeof *s->c.fs);
  s->c.fi = malloc(((size_t)nv + 1) * sizeof *s->c.fi); /* one coarse corner per fine vertex */
  s->c.inId = malloc(((size_t)ncv + 1) * sizeof *s->c.inId);
  if (!s->c.fs || !s->c.fi || !s->c.inId) { r = MESH_ERR_MEMORY; goto done; }
  for (uint32_t i = 0; i < ncv; i++) s->c.inId[i] = NONE;
  uint32_t pos = 0;
  s->c.fs[0] = 0;
  for (uint32_t g = 0; g < nf; g++) {
    if (fl[g] != FL_F) continue;
    for (uint32_t h = M->fs[g]; h < M->fs[g + 1]; h++) {
      uint32_t y = M->fi[h];
      if (pos >= nv || s->ty[y]) { vname(M, y, vb, sizeof vb); fmt(msg, "%s: labeling conflict", vb); r = MESH_ERR_NOSTRUCT; goto done; }
      s->ty[y] = TY_C;
      s->oa[y] = vid[g];
      s->ob[y] = h - M->fs[g];
      s->c.fi[pos++] = vid[ring[4 * y + ((ph[y] + 2) & 3)]];
    }
    s->c.fs[vid[g] + 1] = pos;
  }
  if (pos != nv) { fmt(msg, "not every vertex lies in a face-type face"); r = MESH_ERR_NOSTRUCT; goto done; }
done:
  free(fl); free(ph); free(ring); free(q); free(vid);
  return r;
}

/* Structural requirements of one step, checked before any labeling. */
static int precheck(int topo, const dm_Mesh *M, char *msg) {
  char vb[48];
  if (topo == LIFT_TOPO_QUAD || topo == LIFT_TOPO_TRI) {
    uint32_t want = topo == LIFT_TOPO_QUAD ? 4 : 3;
    for (uint32_t f = 0; f < M->nf; f++)
      if (M->fs[f + 1] - M->fs[f] != want) {
        fmt(msg, want == 4 ? "not all faces are quads" : "not all faces are triangles");
        return MESH_ERR_NOSTRUCT;
      }
    return 0;
  }
  for (uint32_t h = 0; h < M->fs[M->nf]; h++)
    if (M->tw[h] == NONE) { fmt(msg, "the mesh has a boundary (dual needs a closed mesh)"); return MESH_ERR_NOSTRUCT; }
  for (uint32_t x = 0; x < M->nv; x++) {
    uint32_t h0 = M->vh[x], h = h0, n = 0;
    do { h = M->tw[hePrev(M, h)]; n++; } while (h != h0 && n <= 4);
    if (n != 4) { vname(M, x, vb, sizeof vb); fmt(msg, "%s has valence %s4", vb, n > 4 ? "above " : "below "); return MESH_ERR_NOSTRUCT; }
  }
  return 0;
}

/* ---- matching against mesh_buildHier ------------------------------------------------------------ */
/* Finds each face g (corners mapped through sl, or identity) among bf: outF[g] = face index, outR[g] =
 * the corner of that face equal to g's corner 0. Fails unless this is a bijection of equal faces. */
static int matchFaces(uint32_t nf, const uint32_t *fs, const uint32_t *fi, const uint32_t *sl,
                      const lift_Csr *bf, uint32_t nSlots, uint32_t *outF, uint8_t *outR, char *msg) {
  if (bf->rows != nf || bf->start[nf] != fs[nf]) {
    fmt(msg, "refinement has %u faces, the mesh %u", bf->rows, nf); return MESH_ERR_NOSTRUCT;
  }
  uint32_t nh = fs[nf];
  int r = 0;
  uint32_t *dest = calloc((size_t)nh + 1, sizeof *dest), *bhf = calloc((size_t)nh + 1, sizeof *bhf);
  uint8_t *used = calloc((size_t)nf + 1, 1);
  dm_Pairs P = {0};
  if (!dest || !bhf || !used) { r = MESH_ERR_MEMORY; goto done; }
  for (uint32_t F = 0; F < nf; F++) {
    uint32_t b = bf->start[F], n = bf->start[F + 1] - b;
    for (uint32_t j = 0; j < n; j++) {
      if (bf->idx[b + j] >= nSlots) { fmt(msg, "refinement slot out of range"); r = MESH_ERR_NOSTRUCT; goto done; }
      dest[b + j] = bf->idx[b + (j + 1) % n];
      bhf[b + j] = F;
    }
  }
  if ((r = pairsBuild(&P, nSlots, nh, bf->idx, dest)) < 0) goto done;
  for (uint32_t g = 0; g < nf; g++) {
    uint32_t b = fs[g], n = fs[g + 1] - b;
#define SL(x) (sl ? sl[x] : (x))
    uint32_t h = pairsFind(&P, SL(fi[b]), SL(fi[b + 1]));
    uint32_t F = h == NONE ? 0 : bhf[h], bb = h == NONE ? 0 : bf->start[F];
    int ok = h != NONE && bf->start[F + 1] - bb == n && !used[F];
    for (uint32_t i = 0; ok && i < n; i++) ok = bf->idx[bb + (h - bb + i) % n] == SL(fi[b + i]);
#undef SL
    if (!ok) { fmt(msg, "face %u does not match the refinement", g); r = MESH_ERR_NOSTRUCT; goto done; }
    used[F] = 1;
    outF[g] = F;
    outR[g] = (uint8_t)(h - bb);
  }
done:
  free(dest); free(bhf); free(used);
  pairsFree(&P);
  return r;
}

/* Slots of the fine level of step lv from the origins (coarse slots csl (NULL: identity), coarse
 * face map cF/cR), then the fine face map. Outputs are allocated here. */
static int stepMap(const lift_Level *lv, const dm_View *fine, const uint32_t *cfs, const uint32_t *csl,
                   const uint32_t *cF, const uint8_t *cR, uint32_t **slOut, uint32_t **fOut,
                   uint8_t **rOut, char *msg) {
  uint32_t nv = fine->nv;
  int r = 0;
  uint32_t *sl = malloc(((size_t)nv + 1) * sizeof *sl), *fo = malloc(((size_t)fine->nf + 1) * sizeof *fo);
  uint32_t *ka = NULL, *kb = NULL;
  uint8_t *ro = malloc((size_t)fine->nf + 1), *used = calloc((size_t)nv + 1, 1);
  dm_Pairs E = {0};
  *slOut = *fOut = NULL;
  *rOut = NULL;
  if (!sl || !fo || !ro || !used) { r = MESH_ERR_MEMORY; goto done; }
  if (lv->nFine != nv) { fmt(msg, "refinement has %u vertices, the mesh %u", lv->nFine, nv); r = MESH_ERR_NOSTRUCT; goto done; }
  if (lv->topo != LIFT_TOPO_DUAL) {
    ka = malloc(((size_t)lv->ne + 1) * sizeof *ka);
    kb = malloc(((size_t)lv->ne + 1) * sizeof *kb);
    if (!ka || !kb) { r = MESH_ERR_MEMORY; goto done; }
    for (uint32_t e = 0; e < lv->ne; e++) {
      uint32_t a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
      if (a >= lv->nv || b >= lv->nv) { fmt(msg, "refinement edge out of range"); r = MESH_ERR_NOSTRUCT; goto done; }
      ka[e] = a < b ? a : b;
      kb[e] = a < b ? b : a;
    }
    if ((r = pairsBuild(&E, lv->nv, lv->ne, ka, kb)) < 0) goto done;
  }
  for (uint32_t x = 0; x < nv; x++) {
    uint32_t a = fine->oa[x], b = fine->ob[x], s = NONE;
    switch (fine->ty[x]) {
    case TY_V: s = csl ? csl[a] : a; break;
    case TY_E: {
      uint32_t sa = csl ? csl[a] : a, sb = csl ? csl[b] : b;
      uint32_t e = pairsFind(&E, sa < sb ? sa : sb, sa < sb ? sb : sa);
      if (e != NONE) s = lv->nv + e;
    } break;
    case TY_F: s = lv->nv + lv->ne + cF[a]; break;
    case TY_C: {
      uint32_t F = cF[a], n = cfs[a + 1] - cfs[a];
      if (F < lv->faceCorners.rows && lv->faceCorners.start[F + 1] - lv->faceCorners.start[F] == n)
        s = lv->faceCorners.idx[lv->faceCorners.start[F] + (b + cR[a]) % n];
    } break;
    default: break;
    }
    if (s >= nv || used[s]) { fmt(msg, "fine vertex %u has no unique slot in the refinement", x); r = MESH_ERR_NOSTRUCT; goto done; }
    used[s] = 1;
    sl[x] = s;
  }
  if ((r = matchFaces(fine->nf, fine->fs, fine->fi, sl, &lv->fineFaces, nv, fo, ro, msg)) < 0) goto done;
  *slOut = sl; *fOut = fo; *rOut = ro;
  sl = fo = NULL;
  ro = NULL;
done:
  free(sl); free(fo); free(ro); free(used); free(ka); free(kb);
  pairsFree(&E);
  return r;
}

static dm_View viewOf(const dm_Mesh *m, const dm_Step *s) {
  dm_View v = {m->nv, m->nf, m->fs, m->fi, s ? s->ty : NULL, s ? s->oa : NULL, s ? s->ob : NULL};
  return v;
}

/* Exact check of one step: the fine mesh M equals one refinement of s->c under the labeling. */
static int verifyStep(int topo, const dm_Mesh *M, const dm_Step *s, char *msg) {
  const dm_Mesh *C = &s->c;
  mesh_Hier h;
  mesh_Err e;
  uint32_t *fm = malloc(((size_t)C->nf + 1) * sizeof *fm), *sl1 = NULL, *fm1 = NULL;
  uint8_t *rot = malloc((size_t)C->nf + 1), *rot1 = NULL;
  int r;
  memset(&h, 0, sizeof h);
  e.msg[0] = 0;
  if (!fm || !rot) { r = MESH_ERR_MEMORY; goto done; }
  if (topo == LIFT_TOPO_DUAL)
    for (uint32_t i = 0; i < C->fs[C->nf]; i++)
      if (C->tw[i] == NONE) { fmt(msg, "coarse mesh has a boundary"); r = MESH_ERR_NOSTRUCT; goto done; }
  r = mesh_buildHier(&h, (lift_Topology)topo, 1, C->nv, C->nf, C->fs, C->fi, M->nv, &e);
  if (r == MESH_ERR_MEMORY) goto done;
  if (r < 0) { fmt(msg, "coarse mesh rejected by the refinement: %s", e.msg); r = MESH_ERR_NOSTRUCT; goto done; }
  if ((r = matchFaces(C->nf, C->fs, C->fi, NULL, &h.baseFaces, C->nv, fm, rot, msg)) < 0) goto done;
  dm_View v = viewOf(M, s);
  r = stepMap(&h.lev[0], &v, C->fs, NULL, fm, rot, &sl1, &fm1, &rot1, msg);
done:
  mesh_freeHier(&h);
  free(fm); free(rot); free(sl1); free(fm1); free(rot1);
  return r;
}

/* ---- recursion ---------------------------------------------------------------------------------- */
static void stopWhy(char *why, int depth, const char *msg) {
  if (depth == 0) fmt(why, "%s", msg);
  else fmt(why, "after %d level%s: %s", depth, depth > 1 ? "s" : "", msg);
}

/* Tie-break between chains with equal level counts. A quad split or Doo-Sabin refinement of a closed
 * mesh equals that of its dual mesh (and regular tori have several cosets), so the base can be
 * ambiguous. Prefer the base closest to all-quad (smallest sum of |degree - 4|: the original for
 * quad-dominant bases of any genus), then more vertices; else keep the first found. */
static uint64_t quadDefect(const dm_Mesh *m) {
  uint64_t s = 0;
  for (uint32_t f = 0; f < m->nf; f++) {
    uint32_t d = m->fs[f + 1] - m->fs[f];
    s += d > 4 ? d - 4 : 4 - d;
  }
  return s;
}
static int preferBase(const dm_Step *a, const dm_Step *b) {
  while (a->next) a = a->next;
  while (b->next) b = b->next;
  uint64_t qa = quadDefect(&a->c), qb = quadDefect(&b->c);
  if (qa != qb) return qa < qb;
  return a->c.nv > b->c.nv;
}

/* Most levels (<= remaining) below M; *out = the steps; why = why the chain stops. */
static int detectRec(int topo, const dm_Mesh *M, int depth, int remaining, dm_Step **out, char *why) {
  char msg[MSG], first[MSG], sub[MSG], bestWhy[MSG];
  int best = 0, r;
  *out = NULL;
  first[0] = bestWhy[0] = 0;
  if (remaining <= 0) { fmt(why, "maximum level count reached"); return 0; }
  if ((r = precheck(topo, M, msg)) < 0) { stopWhy(why, depth, msg); return r == MESH_ERR_NOSTRUCT ? 0 : r; }
  for (int var = 0; var < 4; var++) {
    dm_Step *s = calloc(1, sizeof *s);
    if (!s) { r = MESH_ERR_MEMORY; goto fail; }
    r = topo == LIFT_TOPO_QUAD ? labelQuad(M, var, s, msg)
      : topo == LIFT_TOPO_TRI  ? labelTri(M, var, s, msg) : labelDual(M, var, s, msg);
    if (r == 0) {
      r = meshConn(&s->c, msg);
      if (r == MESH_ERR_INVALID) {
        char t[MSG];
        fmt(t, "coarse mesh invalid: %s", msg);
        memcpy(msg, t, MSG);
        r = MESH_ERR_NOSTRUCT;
      }
    }
    if (r == 0) r = verifyStep(topo, M, s, msg);
    if (r == MESH_ERR_NOSTRUCT) {
      if (!first[0]) stopWhy(first, depth, msg);
      stepFree(s);
      continue;
    }
    if (r < 0) { stepFree(s); goto fail; }
    int lv = detectRec(topo, &s->c, depth + 1, remaining - 1, &s->next, sub);
    if (lv < 0) { r = lv; stepFree(s); goto fail; }
    if (1 + lv > best || (1 + lv == best && preferBase(s, *out))) {
      stepFree(*out);
      *out = s;
      best = 1 + lv;
      memcpy(bestWhy, sub, MSG);
    } else stepFree(s);
  }
  memcpy(why, best ? bestWhy : first, MSG);
  return best;
fail:
  stepFree(*out);
  *out = NULL;
  return r;
}

/* ---- components --------------------------------------------------------------------------------- */
typedef struct {
  dm_Mesh m;        /* the component, local numbering; m.inId = input vertex ids */
  uint32_t *inFace; /* local face -> input face                                */
} dm_Comp;

static void compsFree(dm_Comp *c, uint32_t n) {
  if (!c) return;
  for (uint32_t i = 0; i < n; i++) { meshFree(&c[i].m); free(c[i].inFace); }
  free(c);
}

static void chainsFree(dm_Step **ch, uint32_t n) {
  if (!ch) return;
  for (uint32_t i = 0; i < n; i++) stepFree(ch[i]);
  free(ch);
}

/* Validates m, then splits it into connected components, each renumbered in breadth-first face order
 * (vertices by first use) so that all later passes walk memory mostly in order even for shuffled
 * input. Components come in the order of their first input face. */
static int splitComps(const mesh_Mesh *m, dm_Comp **out, uint32_t *nOut, char *msg) {
  uint32_t nv = m->nv, nf = m->nf, nc = 0, made = 0, qn = 0;
  int r = 0;
  dm_Comp *c = NULL;
  dm_Mesh g;
  memset(&g, 0, sizeof g);
  g.nv = nv;
  g.nf = nf;
  g.fs = m->faceStart; /* borrowed: detached again before meshFree */
  g.fi = m->faceIdx;
  g.inId = malloc(((size_t)nv + 1) * sizeof *g.inId);
  uint32_t *order = malloc(((size_t)nf + 1) * sizeof *order), *cstart = malloc(((size_t)nf + 2) * sizeof *cstart);
  uint32_t *vmap = malloc(((size_t)nv + 1) * sizeof *vmap);
  uint8_t *seen = calloc((size_t)nf + 1, 1);
  *out = NULL;
  *nOut = 0;
  if (!g.inId || !order || !cstart || !vmap || !seen) { r = MESH_ERR_MEMORY; goto done; }
  for (uint32_t v = 0; v < nv; v++) { g.inId[v] = v; vmap[v] = NONE; }
  if ((r = meshConn(&g, msg)) < 0) goto done;
  for (uint32_t f0 = 0; f0 < nf; f0++) { /* breadth-first over faces, across edges */
    if (seen[f0]) continue;
    cstart[nc++] = qn;
    seen[f0] = 1;
    order[qn++] = f0;
    for (uint32_t qi = cstart[nc - 1]; qi < qn; qi++)
      for (uint32_t h = g.fs[order[qi]]; h < g.fs[order[qi] + 1]; h++) {
        uint32_t t = g.tw[h];
        if (t != NONE && !seen[g.hf[t]]) { seen[g.hf[t]] = 1; order[qn++] = g.hf[t]; }
      }
  }
  cstart[nc] = qn;
  c = calloc((size_t)nc + 1, sizeof *c);
  if (!c) { r = MESH_ERR_MEMORY; goto done; }
  for (made = 0; made < nc; made++) {
    dm_Comp *k = &c[made];
    uint32_t f0 = cstart[made], f1 = cstart[made + 1], corners = 0, lv = 0;
    for (uint32_t i = f0; i < f1; i++) corners += g.fs[order[i] + 1] - g.fs[order[i]];
    k->m.nf = f1 - f0;
    k->m.fs = malloc(((size_t)k->m.nf + 1) * sizeof *k->m.fs);
    k->m.fi = malloc(((size_t)corners + 1) * sizeof *k->m.fi);
    k->m.inId = malloc(((size_t)corners + 1) * sizeof *k->m.inId); /* trimmed below */
    k->inFace = malloc(((size_t)k->m.nf + 1) * sizeof *k->inFace);
    if (!k->m.fs || !k->m.fi || !k->m.inId || !k->inFace) { r = MESH_ERR_MEMORY; made++; goto done; }
    uint32_t pos = 0;
    k->m.fs[0] = 0;
    for (uint32_t i = f0; i < f1; i++) {
      uint32_t f = order[i];
      for (uint32_t h = g.fs[f]; h < g.fs[f + 1]; h++) {
        uint32_t v = g.fi[h];
        if (vmap[v] == NONE) { k->m.inId[lv] = v; vmap[v] = lv++; }
        k->m.fi[pos++] = vmap[v];
      }
      k->m.fs[i - f0 + 1] = pos;
      k->inFace[i - f0] = f;
    }
    k->m.nv = lv;
    uint32_t *shrunk = realloc(k->m.inId, ((size_t)lv + 1) * sizeof *shrunk);
    if (shrunk) k->m.inId = shrunk;
    if ((r = meshConn(&k->m, msg)) < 0) { made++; goto done; }
  }
done:
  g.fs = g.fi = NULL;
  meshFree(&g);
  free(order); free(cstart); free(vmap); free(seen);
  if (r < 0) { compsFree(c, made); return r; }
  *out = c;
  *nOut = nc;
  return 0;
}

/* ---- assembling the result ---------------------------------------------------------------------- */
/* Level d (0 = input, L = base) of all components, concatenated. */
typedef struct {
  uint32_t nv, nf;
  uint32_t *fs, *fi;
  uint8_t *ty;
  uint32_t *oa, *ob;
} dm_Cat;

static void catFree(dm_Cat *c, int n) {
  for (int i = 0; i < n; i++) { free(c[i].fs); free(c[i].fi); free(c[i].ty); free(c[i].oa); free(c[i].ob); }
}

static const dm_Mesh *compLevel(const dm_Comp *c, const dm_Step *chain, int d, const dm_Step **st) {
  const dm_Mesh *m = &c->m;
  const dm_Step *s = chain;
  for (int i = 0; i < d; i++) { m = &s->c; s = s->next; }
  *st = s;
  return m;
}

static int concatLevels(const dm_Comp *cs, dm_Step *const *ch, uint32_t nc, int L, dm_Cat *cat) {
  for (int d = 0; d <= L; d++) {
    dm_Cat *k = &cat[d];
    size_t corners = 0;
    for (uint32_t i = 0; i < nc; i++) {
      const dm_Step *s;
      const dm_Mesh *m = compLevel(&cs[i], ch[i], d, &s);
      k->nv += m->nv; k->nf += m->nf; corners += m->fs[m->nf];
    }
    k->fs = malloc(((size_t)k->nf + 1) * sizeof *k->fs);
    k->fi = malloc((corners + 1) * sizeof *k->fi);
    if (d < L) {
      k->ty = malloc((size_t)k->nv + 1);
      k->oa = malloc(((size_t)k->nv + 1) * sizeof *k->oa);
      k->ob = malloc(((size_t)k->nv + 1) * sizeof *k->ob);
      if (!k->ty || !k->oa || !k->ob) return MESH_ERR_MEMORY;
    }
    if (!k->fs || !k->fi) return MESH_ERR_MEMORY;
    uint32_t vo = 0, fo = 0, ho = 0, cvo = 0, cfo = 0;
    k->fs[0] = 0;
    for (uint32_t i = 0; i < nc; i++) {
      const dm_Step *s;
      const dm_Mesh *m = compLevel(&cs[i], ch[i], d, &s);
      for (uint32_t f = 0; f < m->nf; f++) k->fs[fo + f + 1] = ho + m->fs[f + 1];
      for (uint32_t h = 0; h < m->fs[m->nf]; h++) k->fi[ho + h] = vo + m->fi[h];
      if (d < L)
        for (uint32_t x = 0; x < m->nv; x++) {
          uint8_t t = s->ty[x];
          k->ty[vo + x] = t;
          k->oa[vo + x] = s->oa[x] + (t == TY_F || t == TY_C ? cfo : cvo);
          k->ob[vo + x] = t == TY_E ? s->ob[x] + cvo : s->ob[x];
        }
      vo += m->nv; fo += m->nf; ho += m->fs[m->nf];
      if (d < L) { cvo += s->c.nv; cfo += s->c.nf; }
    }
  }
  return 0;
}

static int setIdentity(mesh_Detect *d, const mesh_Mesh *m) {
  d->levels = 0;
  d->baseNv = m->nv;
  d->baseNf = m->nf;
  d->baseFaceStart = malloc(((size_t)m->nf + 1) * sizeof *d->baseFaceStart);
  d->baseFaceIdx = malloc(((size_t)m->faceStart[m->nf] + 1) * sizeof *d->baseFaceIdx);
  d->vertSlot = malloc(((size_t)m->nv + 1) * sizeof *d->vertSlot);
  d->faceSlot = malloc(((size_t)m->nf + 1) * sizeof *d->faceSlot);
  d->faceRot = calloc((size_t)m->nf + 1, 1);
  if (!d->baseFaceStart || !d->baseFaceIdx || !d->vertSlot || !d->faceSlot || !d->faceRot) return MESH_ERR_MEMORY;
  memcpy(d->baseFaceStart, m->faceStart, ((size_t)m->nf + 1) * sizeof *d->baseFaceStart);
  memcpy(d->baseFaceIdx, m->faceIdx, (size_t)m->faceStart[m->nf] * sizeof *d->baseFaceIdx);
  for (uint32_t v = 0; v < m->nv; v++) d->vertSlot[v] = v;
  for (uint32_t f = 0; f < m->nf; f++) d->faceSlot[f] = f;
  return 0;
}

/* The base faces in traversal order (what the codec's base coding is cheapest on, FORMAT.md#base_block): each
 * face after the first of its component shares an edge with an earlier face and starts at that edge (its
 * corners 0 and 1 are b, a of its half-edge b -> a whose twin a -> b is in the earlier face). Greedy strips:
 * go on from the face just placed while it has an unplaced neighbour (the first in its corner order), else
 * resume from the neighbour queued most recently, else the next unplaced face in input order. Same faces, same
 * vertex numbers, only order and rotation change. Outputs allocated here. */
static int orderBase(uint32_t nv, uint32_t nf, const uint32_t *fs, const uint32_t *fi, uint32_t **ofs,
                     uint32_t **ofi) {
  uint32_t nh = fs[nf];
  uint32_t *dest = calloc((size_t)nh + 1, sizeof *dest), *hface = malloc(((size_t)nh + 1) * sizeof *hface);
  uint32_t *stack = malloc(((size_t)nh + 1) * sizeof *stack), *rs = malloc(((size_t)nf + 1) * sizeof *rs);
  uint32_t *ri = malloc(((size_t)nh + 1) * sizeof *ri);
  uint8_t *placed = calloc((size_t)nf + 1, 1);
  dm_Pairs P = {0};
  int r = 0;
  if (!dest || !hface || !stack || !rs || !ri || !placed) { r = MESH_ERR_MEMORY; goto done; }
  for (uint32_t f = 0; f < nf; f++)
    for (uint32_t k = fs[f]; k < fs[f + 1]; k++) {
      dest[k] = fi[k + 1 < fs[f + 1] ? k + 1 : fs[f]];
      hface[k] = f;
    }
  if ((r = pairsBuild(&P, nv, nh, fi, dest)) < 0) goto done;
  uint32_t out = 0, corners = 0, sp = 0, seed = 0, cur = NONE, curStart = 0;
  while (out < nf) {
    uint32_t g = NONE, gh = 0; /* next face, and its half-edge to start at */
    if (cur != NONE) { /* the first unplaced neighbour of cur goes next, the others are queued */
      uint32_t b = fs[cur], n = fs[cur + 1] - b;
      for (uint32_t j = 0; j < n; j++) {
        uint32_t h = b + (curStart - b + j) % n, t = pairsFind(&P, dest[h], fi[h]);
        if (t == NONE || placed[hface[t]]) continue;
        if (g == NONE) g = hface[t], gh = t;
        else stack[sp++] = t;
      }
    }
    while (g == NONE && sp > 0) {
      uint32_t t = stack[--sp];
      if (!placed[hface[t]]) g = hface[t], gh = t;
    }
    while (g == NONE) {
      if (!placed[seed]) g = seed, gh = fs[seed];
      seed++;
    }
    uint32_t b = fs[g], n = fs[g + 1] - b;
    rs[out++] = corners;
    for (uint32_t j = 0; j < n; j++) ri[corners++] = fi[b + (gh - b + j) % n];
    placed[g] = 1;
    cur = g;
    curStart = gh;
  }
  rs[nf] = corners;
  *ofs = rs;
  *ofi = ri;
  rs = ri = NULL;
done:
  free(dest); free(hface); free(stack); free(rs); free(ri); free(placed);
  pairsFree(&P);
  return r;
}

/* Rebuilds the L-level hierarchy from the found base (in traversal order, orderBase) and maps the input onto
 * its numbering. */
static int finalize(mesh_Detect *d, int topo, int L, const dm_Comp *cs, dm_Step *const *ch, uint32_t nc,
                    const mesh_Mesh *m, char *msg) {
  dm_Cat cat[MESH_MAX_LEVELS + 1];
  mesh_Hier h;
  mesh_Err e;
  uint32_t *sl = NULL, *fm = NULL, *ofs = NULL, *ofi = NULL;
  uint8_t *rot = NULL;
  int r;
  memset(cat, 0, sizeof cat);
  memset(&h, 0, sizeof h);
  if ((r = concatLevels(cs, ch, nc, L, cat)) < 0) goto done;
  const dm_Cat *base = &cat[L];
  if ((r = orderBase(base->nv, base->nf, base->fs, base->fi, &ofs, &ofi)) < 0) goto done;
  r = mesh_buildHier(&h, (lift_Topology)topo, L, base->nv, base->nf, ofs, ofi, MESH_MAX_VERTICES, &e);
  if (r < 0) { if (r != MESH_ERR_MEMORY) { fmt(msg, "internal: hierarchy rebuild failed: %s", e.msg); r = MESH_ERR_NOSTRUCT; } goto done; }
  fm = malloc(((size_t)base->nf + 1) * sizeof *fm);
  rot = malloc((size_t)base->nf + 1);
  if (!fm || !rot) { r = MESH_ERR_MEMORY; goto done; }
  if ((r = matchFaces(base->nf, base->fs, base->fi, NULL, &h.baseFaces, base->nv, fm, rot, msg)) < 0) goto done;
  for (int k = 0; k < L; k++) {
    const dm_Cat *fc = &cat[L - 1 - k], *cc = &cat[L - k];
    dm_View v = {fc->nv, fc->nf, fc->fs, fc->fi, fc->ty, fc->oa, fc->ob};
    uint32_t *sl2, *fm2;
    uint8_t *rot2;
    r = stepMap(&h.lev[k], &v, cc->fs, sl, fm, rot, &sl2, &fm2, &rot2, msg);
    free(sl); free(fm); free(rot);
    sl = sl2; fm = fm2; rot = rot2;
    if (r < 0) goto done;
  }
  d->topo = (lift_Topology)topo;
  d->levels = L;
  d->baseNv = base->nv;
  d->baseNf = base->nf;
  d->baseFaceStart = ofs; ofs = NULL;
  d->baseFaceIdx = ofi; ofi = NULL;
  d->vertSlot = malloc(((size_t)m->nv + 1) * sizeof *d->vertSlot);
  d->faceSlot = malloc(((size_t)m->nf + 1) * sizeof *d->faceSlot);
  d->faceRot = malloc((size_t)m->nf + 1);
  if (!d->vertSlot || !d->faceSlot || !d->faceRot) { r = MESH_ERR_MEMORY; goto done; }
  uint32_t vo = 0, fo = 0;
  for (uint32_t i = 0; i < nc; i++) {
    for (uint32_t x = 0; x < cs[i].m.nv; x++) d->vertSlot[cs[i].m.inId[x]] = sl[vo + x];
    for (uint32_t g = 0; g < cs[i].m.nf; g++) {
      d->faceSlot[cs[i].inFace[g]] = fm[fo + g];
      d->faceRot[cs[i].inFace[g]] = rot[fo + g];
    }
    vo += cs[i].m.nv; fo += cs[i].m.nf;
  }
done:
  mesh_freeHier(&h);
  catFree(cat, L + 1);
  free(sl); free(fm); free(rot); free(ofs); free(ofi);
  return r;
}

void mesh_freeDetect(mesh_Detect *d) {
  if (!d) return;
  free(d->baseFaceStart); free(d->baseFaceIdx); free(d->vertSlot); free(d->faceSlot); free(d->faceRot);
  memset(d, 0, sizeof *d);
}

static const char *topoName(int t) { return t == LIFT_TOPO_QUAD ? "quad" : t == LIFT_TOPO_TRI ? "tri" : "dual"; }

int mesh_detect(mesh_Detect *d, const mesh_Mesh *m, int topo, int maxLevels, mesh_Err *err) {
  mesh_Err dummy;
  char msg[MSG];
  dm_Comp *cs = NULL;
  uint32_t nc = 0;
  int r;
  if (!err) err = &dummy;
  err->msg[0] = 0;
  if (!d) { fmt(err->msg, "mesh_detect: no result struct"); return MESH_ERR_PARAM; }
  memset(d, 0, sizeof *d);
  if (!m || topo < 0 || topo > LIFT_TOPO_DUAL || maxLevels < 0) {
    fmt(err->msg, "mesh_detect: bad parameters"); return MESH_ERR_PARAM;
  }
  if (maxLevels > MESH_MAX_LEVELS) maxLevels = MESH_MAX_LEVELS;
  if (m->nv == 0 || m->nf == 0 || !m->faceStart || !m->faceIdx) { fmt(err->msg, "empty mesh"); return MESH_ERR_INVALID; }
  if (m->nv > MESH_MAX_VERTICES) { fmt(err->msg, "%u vertices exceed the limit", m->nv); return MESH_ERR_LIMIT; }
  if (m->faceStart[0] != 0) { fmt(err->msg, "face list does not start at 0"); return MESH_ERR_INVALID; }
  for (uint32_t f = 0; f < m->nf; f++) {
    if (m->faceStart[f + 1] < m->faceStart[f] + 3) { fmt(err->msg, "face %u has fewer than 3 corners", f); return MESH_ERR_INVALID; }
    if (m->faceStart[f + 1] - m->faceStart[f] > MESH_MAX_FACE_DEGREE) {
      fmt(err->msg, "face %u has more than %u corners", f, MESH_MAX_FACE_DEGREE); return MESH_ERR_LIMIT;
    }
  }
  for (uint32_t h = 0; h < m->faceStart[m->nf]; h++)
    if (m->faceIdx[h] >= m->nv) { fmt(err->msg, "corner %u: vertex index %u out of range", h, m->faceIdx[h]); return MESH_ERR_INVALID; }
  if ((r = splitComps(m, &cs, &nc, msg)) < 0) { fmt(err->msg, "%s", msg); return r; }

  int bestTopo = 0, bestL = -1;
  char bestWhy[MSG], all[MSG], why[MSG], cwhy[MSG];
  dm_Step **best = NULL, **ch = calloc((size_t)nc + 1, sizeof *ch);
  all[0] = bestWhy[0] = 0;
  if (!ch) { r = MESH_ERR_MEMORY; goto fail; }
  for (int t = LIFT_TOPO_QUAD; t <= LIFT_TOPO_DUAL; t++) {
    if (topo && t != topo) continue;
    int L = maxLevels;
    for (uint32_t i = 0; i < nc; i++) {
      int lv = detectRec(t, &cs[i].m, 0, L, &ch[i], cwhy);
      if (lv < 0) { r = lv; goto fail; }
      if (lv < L || i == 0) {
        L = lv;
        if (nc > 1) fmt(why, "component %u: %s", i, cwhy);
        else fmt(why, "%s", cwhy);
      }
    }
    if (!topo) fmtAppend(all, "%s%s: %s", all[0] ? "; " : "", topoName(t), why);
    else fmt(all, "%s", why);
    if (L > bestL) {
      for (uint32_t i = 0; i < nc; i++) { /* keep exactly L steps of every component */
        dm_Step **p = &ch[i];
        for (int k = 0; k < L; k++) p = &(*p)->next;
        stepFree(*p);
        *p = NULL;
      }
      chainsFree(best, nc);
      best = ch;
      bestL = L;
      bestTopo = t;
      fmt(bestWhy, "%s", why);
      if (!(ch = calloc((size_t)nc + 1, sizeof *ch))) { r = MESH_ERR_MEMORY; goto fail; }
    } else
      for (uint32_t i = 0; i < nc; i++) { stepFree(ch[i]); ch[i] = NULL; }
    if (bestL == maxLevels) break;
  }
  chainsFree(ch, nc);
  ch = NULL;
  if (bestL <= 0) {
    /* the input is its own base: under the topology asked for if a hierarchy of it can be built (triangle
     * topology: triangles only; dual: a closed mesh), else under quad, which takes any oriented manifold */
    int t0 = topo ? topo : LIFT_TOPO_QUAD;
    for (uint32_t i = 0; i < nc && t0 != LIFT_TOPO_QUAD; i++) {
      const dm_Mesh *M = &cs[i].m;
      for (uint32_t f = 0; f < M->nf && t0 == LIFT_TOPO_TRI; f++)
        if (M->fs[f + 1] - M->fs[f] != 3) t0 = LIFT_TOPO_QUAD;
      for (uint32_t h = 0; h < M->fs[M->nf] && t0 == LIFT_TOPO_DUAL; h++)
        if (M->tw[h] == NONE) t0 = LIFT_TOPO_QUAD;
    }
    chainsFree(best, nc);
    compsFree(cs, nc);
    d->topo = (lift_Topology)t0;
    if ((r = setIdentity(d, m)) < 0) { mesh_freeDetect(d); fmt(err->msg, "out of memory during detection"); return r; }
    fmt(err->msg, "%s", all);
    return 0;
  }
  r = finalize(d, bestTopo, bestL, cs, best, nc, m, msg);
  chainsFree(best, nc);
  compsFree(cs, nc);
  best = NULL;
  cs = NULL;
  if (r == MESH_ERR_NOSTRUCT) { /* cannot happen after the per-step checks; never return a wrong map */
    mesh_freeDetect(d);
    d->topo = (lift_Topology)bestTopo;
    if ((r = setIdentity(d, m)) < 0) goto fail;
    fmt(err->msg, "%s", msg);
    return 0;
  }
  if (r < 0) goto fail;
  fmt(err->msg, "%s", bestWhy);
  return 0;
fail:
  chainsFree(ch, nc);
  chainsFree(best, nc);
  compsFree(cs, nc);
  mesh_freeDetect(d);
  if (r == MESH_ERR_MEMORY) fmt(err->msg, "out of memory during detection");
  return r;
}
