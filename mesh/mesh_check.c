/* mesh_check.c -- validation (indices, degeneracy, manifoldness, orientation) and statistics.
 * Edges are found by grouping the half-edges (one per face corner) on their unordered endpoint pair:
 * a counting sort on the smaller endpoint, then a small sort inside each bucket, so the work is linear
 * in the corner count for ordinary valences. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "mesh.h"


typedef struct {
  const mesh_Mesh *m;
  uint32_t H;          /* half-edge count = corner count; half-edge h leaves corner h           */
  uint32_t *faceOf;    /* H */
  uint32_t *order;     /* H: half-edges grouped by unordered endpoint pair                      */
  uint32_t *twin;      /* H: the opposite half-edge, LIFT_NONE on a boundary or a bad edge       */
} Topo;

static void topoFree(Topo *t) {
  free(t->faceOf);
  free(t->order);
  free(t->twin);
}

static uint32_t heNext(const Topo *t, uint32_t h) {
  uint32_t f = t->faceOf[h];
  return h + 1 < t->m->faceStart[f + 1] ? h + 1 : t->m->faceStart[f];
}
static uint32_t heFrom(const Topo *t, uint32_t h) { return t->m->faceIdx[h]; }
static uint32_t heTo(const Topo *t, uint32_t h) { return t->m->faceIdx[heNext(t, h)]; }

static int cmpU64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

/* Corner indices must already be in range. */
static int topoBuild(Topo *t, const mesh_Mesh *m, mesh_Err *err) {
  memset(t, 0, sizeof *t);
  t->m = m;
  t->H = m->faceStart[m->nf];
  size_t H = t->H ? t->H : 1;
  uint32_t *bucket = calloc((size_t)m->nv + 1, sizeof *bucket);
  uint64_t *keys = malloc(H * sizeof *keys);
  t->faceOf = malloc(H * sizeof *t->faceOf);
  t->order = malloc(H * sizeof *t->order);
  t->twin = malloc(H * sizeof *t->twin);
  if (!bucket || !keys || !t->faceOf || !t->order || !t->twin) {
    free(bucket);
    free(keys);
    topoFree(t);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory (%u corners)", t->H);
  }
  for (uint32_t f = 0; f < m->nf; f++)
    for (uint32_t h = m->faceStart[f]; h < m->faceStart[f + 1]; h++) t->faceOf[h] = f;
  for (uint32_t h = 0; h < t->H; h++) {
    uint32_t a = heFrom(t, h), b = heTo(t, h);
    bucket[(a < b ? a : b) + 1]++;
  }
  for (uint32_t v = 0; v < m->nv; v++) bucket[v + 1] += bucket[v];
  for (uint32_t h = 0; h < t->H; h++) {
    uint32_t a = heFrom(t, h), b = heTo(t, h);
    uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
    keys[bucket[lo]++] = (uint64_t)hi << 32 | h;
  }
  /* bucket[v] is now the end of v's range; its start is bucket[v-1] */
  for (uint32_t v = 0; v < m->nv; v++) {
    uint32_t s = v ? bucket[v - 1] : 0, e = bucket[v];
    if (e - s > 24) {
      qsort(keys + s, e - s, sizeof *keys, cmpU64);
    } else {
      for (uint32_t i = s + 1; i < e; i++) {
        uint64_t k = keys[i];
        uint32_t j = i;
        while (j > s && keys[j - 1] > k) { keys[j] = keys[j - 1]; j--; }
        keys[j] = k;
      }
    }
  }
  for (uint32_t i = 0; i < t->H; i++) t->order[i] = (uint32_t)keys[i];
  for (uint32_t h = 0; h < t->H; h++) t->twin[h] = LIFT_NONE;
  free(bucket);
  free(keys);
  return 0;
}

static int sameEdge(const Topo *t, uint32_t h, uint32_t g) {
  uint32_t a = heFrom(t, h), b = heTo(t, h), c = heFrom(t, g), d = heTo(t, g);
  return (a == c && b == d) || (a == d && b == c);
}

/* Length of the group of order[] starting at i. */
static uint32_t groupLen(const Topo *t, uint32_t i) {
  uint32_t j = i + 1;
  while (j < t->H && sameEdge(t, t->order[i], t->order[j])) j++;
  return j - i;
}

static int checkFaces(const mesh_Mesh *m, int degrees, mesh_Err *err) {
  if (!m || !m->faceStart || (m->nv && !m->ipos && !m->fpos)) return mesh_fail(err, MESH_ERR_PARAM, "mesh: missing arrays");
  if (m->faceStart[0] != 0) return mesh_fail(err, MESH_ERR_INVALID, "faceStart[0] is not 0");
  if (m->faceStart[m->nf] && !m->faceIdx) return mesh_fail(err, MESH_ERR_PARAM, "mesh: missing faceIdx");
  for (uint32_t f = 0; f < m->nf; f++) {
    uint32_t s = m->faceStart[f], e = m->faceStart[f + 1];
    /* faceStart[nf] is taken as the length of faceIdx */
    if (e < s || e > m->faceStart[m->nf]) return mesh_fail(err, MESH_ERR_INVALID, "face %u: bad faceStart", f);
    for (uint32_t j = s; j < e; j++)
      if (m->faceIdx[j] >= m->nv)
        return mesh_fail(err, MESH_ERR_INVALID, "face %u: corner %u refers to vertex %u, but there are only %u vertices",
                    f, j - s, m->faceIdx[j], m->nv);
    if (!degrees) continue;
    if (e - s < 3) return mesh_fail(err, MESH_ERR_INVALID, "face %u has %u corners (at least 3 needed)", f, e - s);
    if (e - s > MESH_MAX_FACE_DEGREE)
      return mesh_fail(err, MESH_ERR_INVALID, "face %u has %u corners (limit %u)", f, e - s, MESH_MAX_FACE_DEGREE);
    for (uint32_t j = s; j < e; j++)
      for (uint32_t k = j + 1; k < e; k++)
        if (m->faceIdx[j] == m->faceIdx[k])
          return mesh_fail(err, MESH_ERR_INVALID, "face %u uses vertex %u twice (corners %u and %u)", f, m->faceIdx[j], j - s, k - s);
  }
  return 0;
}

static uint32_t ufFind(uint32_t *p, uint32_t x) {
  while (p[x] != x) { p[x] = p[p[x]]; x = p[x]; }
  return x;
}
static int ufUnion(uint32_t *p, uint32_t a, uint32_t b) {
  a = ufFind(p, a);
  b = ufFind(p, b);
  if (a == b) return 0;
  if (a < b) p[b] = a; else p[a] = b;
  return 1;
}

/* Edge and vertex manifoldness, orientation; fills t->twin. Faces must have passed checkFaces. */
static int checkTopo(Topo *t, unsigned flags, mesh_Err *err) {
  const mesh_Mesh *m = t->m;
  for (uint32_t i = 0; i < t->H;) {
    uint32_t n = groupLen(t, i), h = t->order[i];
    if (n > 2)
      return mesh_fail(err, MESH_ERR_INVALID, "non-manifold edge (%u,%u): used by %u faces (faces %u, %u, %u%s)",
                  heFrom(t, h), heTo(t, h), n, t->faceOf[h], t->faceOf[t->order[i + 1]], t->faceOf[t->order[i + 2]],
                  n > 3 ? ", ..." : "");
    i += n;
  }
  for (uint32_t i = 0; i < t->H;) {
    uint32_t n = groupLen(t, i), h = t->order[i];
    if (n == 2) {
      uint32_t g = t->order[i + 1];
      if (heFrom(t, h) == heFrom(t, g))
        return mesh_fail(err, MESH_ERR_INVALID,
                    "inconsistent orientation: edge %u->%u is used in the same direction by faces %u and %u",
                    heFrom(t, h), heTo(t, h), t->faceOf[h], t->faceOf[g]);
      t->twin[h] = g;
      t->twin[g] = h;
    }
    i += n;
  }
  /* corners around a vertex joined across interior edges; more than one group = more than one fan */
  uint32_t *uf = malloc((t->H ? t->H : 1) * sizeof *uf);
  uint32_t *fans = calloc(m->nv ? m->nv : 1, sizeof *fans);
  if (!uf || !fans) {
    free(uf);
    free(fans);
    return mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
  }
  for (uint32_t h = 0; h < t->H; h++) {
    uf[h] = h;
    fans[heFrom(t, h)]++;
  }
  for (uint32_t h = 0; h < t->H; h++)
    if (t->twin[h] != LIFT_NONE && ufUnion(uf, h, heNext(t, t->twin[h]))) fans[heFrom(t, h)]--;
  int r = 0;
  for (uint32_t v = 0; v < m->nv && !r; v++) {
    if (fans[v] > 1) r = mesh_fail(err, MESH_ERR_INVALID, "non-manifold vertex %u: its faces form %u separate fans", v, fans[v]);
    else if (fans[v] == 0 && !(flags & MESH_ALLOW_UNREFERENCED))
      r = mesh_fail(err, MESH_ERR_INVALID, "vertex %u is not used by any face", v);
  }
  free(uf);
  free(fans);
  return r;
}

int mesh_validate(const mesh_Mesh *m, unsigned flags, mesh_Err *err) {
  int r = checkFaces(m, 1, err);
  if (r) return r;
  Topo t;
  if ((r = topoBuild(&t, m, err))) return r;
  r = checkTopo(&t, flags, err);
  topoFree(&t);
  return r;
}

int mesh_stats(mesh_Stats *s, const mesh_Mesh *m, mesh_Err *err) {
  if (!s) return mesh_fail(err, MESH_ERR_PARAM, "mesh_stats: NULL stats");
  memset(s, 0, sizeof *s);
  int r = checkFaces(m, 0, err);
  if (r) return r;
  s->nv = m->nv;
  s->nf = m->nf;
  s->corners = m->faceStart[m->nf];
  s->isInteger = m->ipos != NULL;
  s->genus = -1;
  for (uint32_t f = 0; f < m->nf; f++) {
    uint32_t d = m->faceStart[f + 1] - m->faceStart[f];
    s->degreeHist[d > MESH_MAX_FACE_DEGREE ? MESH_MAX_FACE_DEGREE : d]++;
  }
  for (uint32_t i = 0; i < m->nv; i++)
    for (int c = 0; c < 3; c++) {
      double v = m->ipos ? (double)m->ipos[3 * (size_t)i + c] : m->fpos[3 * (size_t)i + c];
      if (!i || v < s->bboxMin[c]) s->bboxMin[c] = v;
      if (!i || v > s->bboxMax[c]) s->bboxMax[c] = v;
      if (m->ipos) {
        s->imin[c] = (int32_t)s->bboxMin[c];
        s->imax[c] = (int32_t)s->bboxMax[c];
      }
    }

  Topo t;
  if ((r = topoBuild(&t, m, err))) return r;
  mesh_Err why;
  s->manifold = checkFaces(m, 1, &why) == 0 && checkTopo(&t, MESH_ALLOW_UNREFERENCED, &why) == 0;
  if (!s->manifold) snprintf(s->why, sizeof s->why, "%s", why.msg);

  uint32_t *val = calloc(m->nv ? m->nv : 1, sizeof *val);
  uint32_t *comp = malloc((m->nv ? m->nv : 1) * sizeof *comp);
  uint32_t *bOut = malloc((m->nv ? m->nv : 1) * sizeof *bOut);
  uint8_t *used = calloc(m->nv ? m->nv : 1, 1);
  /* per component (indexed by root vertex): V, E, F, boundary loops */
  int64_t *cv = calloc(m->nv ? m->nv : 1, 4 * sizeof *cv);
  if (!val || !comp || !bOut || !used || !cv) {
    r = mesh_fail(err, MESH_ERR_MEMORY, "out of memory");
    goto done;
  }
  for (uint32_t v = 0; v < m->nv; v++) { comp[v] = v; bOut[v] = LIFT_NONE; }
  for (uint32_t h = 0; h < t.H; h++) {
    used[heFrom(&t, h)] = 1;
    ufUnion(comp, heFrom(&t, h), heTo(&t, h));
  }
  for (uint32_t i = 0; i < t.H;) {
    uint32_t n = groupLen(&t, i), h = t.order[i];
    uint32_t a = heFrom(&t, h), b = heTo(&t, h);
    s->ne++;
    val[a]++;
    if (b != a) val[b]++;
    cv[4 * (size_t)ufFind(comp, a) + 1]++;
    if (n == 1) {
      s->boundaryEdges++;
      bOut[a] = h;
    }
    i += n;
  }
  s->minValence = UINT32_MAX;
  for (uint32_t v = 0; v < m->nv; v++) {
    if (!used[v]) { s->unreferenced++; continue; }
    s->valenceHist[val[v] > MESH_STATS_MAX_VALENCE ? MESH_STATS_MAX_VALENCE : val[v]]++;
    if (val[v] < s->minValence) s->minValence = val[v];
    if (val[v] > s->maxValence) s->maxValence = val[v];
    uint32_t root = ufFind(comp, v);
    if (root == v) s->components++;
    cv[4 * (size_t)root]++;
  }
  if (s->minValence == UINT32_MAX) s->minValence = 0;
  for (uint32_t f = 0; f < m->nf; f++)
    if (m->faceStart[f + 1] > m->faceStart[f]) cv[4 * (size_t)ufFind(comp, m->faceIdx[m->faceStart[f]]) + 2]++;
  s->euler = (int64_t)(m->nv - s->unreferenced) - (int64_t)s->ne + (int64_t)m->nf;
  if (s->manifold) {
    /* every boundary vertex of a manifold has one outgoing boundary half-edge: follow the loops */
    for (uint32_t v = 0; v < m->nv; v++) {
      if (bOut[v] == LIFT_NONE) continue;
      s->boundaryLoops++;
      cv[4 * (size_t)ufFind(comp, v) + 3]++;
      uint32_t w = v;
      while (bOut[w] != LIFT_NONE) {
        uint32_t h = bOut[w];
        bOut[w] = LIFT_NONE;
        w = heTo(&t, h);
      }
    }
    s->genus = 0;
    for (uint32_t v = 0; v < m->nv; v++) {
      if (!used[v] || ufFind(comp, v) != v) continue;
      const int64_t *c = cv + 4 * (size_t)v;
      s->genus += (2 - (c[0] - c[1] + c[2]) - c[3]) / 2;
      if (c[3] == 0) s->closedComponents++;
    }
  }
done:
  free(val);
  free(comp);
  free(bOut);
  free(used);
  free(cv);
  topoFree(&t);
  return r;
}
