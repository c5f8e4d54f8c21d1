/* b_hier.c -- refinement hierarchies and detection on >= 1M-vertex meshes (issue 2):
 *  - mesh_buildHier CPU time and the table memory in bytes per finest-level vertex: every lift_Level
 *    array of every level, counted from the CSR and edge sizes (fineFaces of the last step, the finest
 *    mesh itself, is included and also shown on its own), cross-checked with the heap growth;
 *  - mesh_detect CPU time on the finest mesh given as a flat mesh with vertices and faces shuffled and
 *    faces rotated, for the known topology and for all topologies (topo 0, what `sublift info` does),
 *    and its result, verified: same topology and L, base counts, and the returned permutation maps every
 *    input face onto the rebuilt hierarchy's finest faces.
 * Usage: [LARGE=1] b_hier [reps]   (best of reps runs, default 1); prints Markdown (bench/run.sh appends it to
 * bench.md). LARGE=1 adds the 2.6M-vertex case. Exit status 1 if a detection result is wrong. */
#include "bench_util.h" /* first: it sets _GNU_SOURCE */

#include <math.h>

#include "lift.h"
#include "mesh_hier.h"
#include "remesh.h"

typedef struct {
  const char *name;
  lift_Topology topo;
  int levels;
  uint32_t nv, nf;
  const int32_t *pos;
  const uint32_t *start, *idx;
} bh_Case;

static const int32_t k_cubeP[] = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1, -1, -1, 1, 1, -1, 1, 1, 1, 1, -1, 1, 1};
static const uint32_t k_cubeS[] = {0, 4, 8, 12, 16, 20, 24};
static const uint32_t k_cubeI[] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7};
static const int32_t k_icoP[] = {-100, 162, 0, 100, 162, 0, -100, -162, 0, 100, -162, 0, 0, -100, 162, 0, 100, 162,
                                 0, -100, -162, 0, 100, -162, 162, 0, -100, 162, 0, 100, -162, 0, -100, -162, 0, 100};
static const uint32_t k_icoS[] = {0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 33, 36, 39, 42, 45, 48, 51, 54, 57, 60};
static const uint32_t k_icoI[] = {0, 11, 5, 0, 5, 1, 0, 1, 7, 0, 7, 10, 0, 10, 11, 1, 5, 9, 5, 11, 4, 11, 10, 2,
                                  10, 7, 6, 7, 1, 8, 3, 9, 4, 3, 4, 2, 3, 2, 6, 3, 6, 8, 3, 8, 9, 4, 9, 5, 2, 4, 11,
                                  6, 2, 10, 8, 6, 7, 9, 8, 1};

static uint64_t csrBytes(const lift_Csr *c) {
  return c->start ? 4 * ((uint64_t)c->rows + 1 + c->start[c->rows]) : 0;
}

/* Bytes of the arrays lift_Level exposes (what the lifting kernels walk). */
static uint64_t levelBytes(const lift_Level *lv) {
  uint64_t b = 0, ne2 = 2 * (uint64_t)lv->ne * 4;
  if (lv->edgeVerts) b += ne2;
  if (lv->edgeFaces) b += ne2;
  if (lv->edgeWings) b += ne2;
  if (lv->vertBoundary) b += lv->nv;
  const lift_Csr *c[] = {&lv->faceVerts, &lv->faceEdges, &lv->vertEdges, &lv->vertVerts, &lv->vertFaces,
                         &lv->faceCorners, &lv->vertCorners, &lv->fineFaces};
  for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) b += csrBytes(c[i]);
  return b;
}

/* CPU time of the process: the code is single-threaded, and CPU time is robust on a loaded machine. */
static double cpuNow(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static size_t heapBytes(void) {
  struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}

static uint64_t rnd(uint64_t *s) { /* splitmix64 */
  uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/* The finest level as a flat integer mesh: smooth positions (rm_subdivide, scaled to about 2^20), vertices
 * and faces in random order, every face rotated by a random offset. */
static int flatShuffled(const mesh_Hier *h, const bh_Case *c, mesh_Mesh *m, uint64_t seed) {
  int L = h->levels;
  uint32_t n = h->nVerts[L], nf = h->nFaces[L];
  const lift_Csr *ff = mesh_hierFaces(h, L);
  double *a = malloc(3 * (size_t)n * sizeof *a), *b = malloc(3 * (size_t)n * sizeof *b);
  uint32_t *perm = malloc((size_t)n * sizeof *perm), *order = malloc((size_t)nf * sizeof *order);
  memset(m, 0, sizeof *m);
  m->nv = n;
  m->nf = nf;
  m->ipos = malloc(3 * (size_t)n * sizeof *m->ipos);
  m->faceStart = malloc(((size_t)nf + 1) * sizeof *m->faceStart);
  m->faceIdx = malloc((size_t)ff->start[nf] * sizeof *m->faceIdx);
  if (!a || !b || !perm || !order || !m->ipos || !m->faceStart || !m->faceIdx) {
    free(a); free(b); free(perm); free(order); mesh_free(m);
    return -1;
  }
  for (size_t i = 0; i < 3 * (size_t)c->nv; i++) a[i] = c->pos[i];
  for (int k = 0; k < L; k++) {
    rm_subdivide(&h->lev[k], a, b);
    double *t = a; a = b; b = t;
  }
  double ext = 0;
  for (size_t i = 0; i < 3 * (size_t)n; i++) ext = fabs(a[i]) > ext ? fabs(a[i]) : ext;
  for (uint32_t i = 0; i < n; i++) perm[i] = i;
  for (uint32_t i = n - 1; i > 0; i--) {
    uint32_t j = (uint32_t)(rnd(&seed) % ((uint64_t)i + 1)), t = perm[i];
    perm[i] = perm[j]; perm[j] = t;
  }
  for (uint32_t i = 0; i < n; i++) /* input vertex perm[i] is slot i */
    for (int k = 0; k < 3; k++) m->ipos[3 * (size_t)perm[i] + k] = (int32_t)lround(a[3 * (size_t)i + k] / ext * 1048576.0);
  for (uint32_t f = 0; f < nf; f++) order[f] = f;
  for (uint32_t f = nf - 1; f > 0; f--) {
    uint32_t j = (uint32_t)(rnd(&seed) % ((uint64_t)f + 1)), t = order[f];
    order[f] = order[j]; order[j] = t;
  }
  uint32_t at = 0;
  m->faceStart[0] = 0;
  for (uint32_t f = 0; f < nf; f++) {
    uint32_t s = ff->start[order[f]], d = ff->start[order[f] + 1] - s, r = (uint32_t)(rnd(&seed) % d);
    for (uint32_t j = 0; j < d; j++) m->faceIdx[at++] = perm[ff->idx[s + (r + j) % d]];
    m->faceStart[f + 1] = at;
  }
  free(a); free(b); free(perm); free(order);
  return 0;
}

/* The detection result reproduces the input: rebuild the hierarchy from the found base and map every
 * input face through vertSlot / faceSlot / faceRot. Returns a short verdict. */
static const char *verify(const mesh_Detect *d, const mesh_Mesh *m, const bh_Case *c, const mesh_Hier *h) {
  if (d->topo != c->topo || d->levels != c->levels) return "WRONG LEVELS";
  if (d->baseNv != h->nVerts[0] || d->baseNf != h->nFaces[0]) return "WRONG BASE";
  mesh_Hier g;
  mesh_Err err = {{0}};
  if (mesh_buildHier(&g, d->topo, d->levels, d->baseNv, d->baseNf, d->baseFaceStart, d->baseFaceIdx, 1u << 27, &err))
    return "BASE INVALID";
  const lift_Csr *ff = mesh_hierFaces(&g, g.levels);
  const char *verdict = "exact";
  uint8_t *seen = calloc(m->nv, 1);
  if (!seen || g.nVerts[g.levels] != m->nv || ff->rows != m->nf) verdict = "WRONG COUNTS";
  for (uint32_t i = 0; seen && i < m->nv && verdict[0] == 'e'; i++) {
    if (d->vertSlot[i] >= m->nv || seen[d->vertSlot[i]]++) verdict = "NOT A PERMUTATION";
  }
  for (uint32_t j = 0; seen && j < m->nf && verdict[0] == 'e'; j++) {
    uint32_t s = d->faceSlot[j], a = m->faceStart[j], deg = m->faceStart[j + 1] - a;
    if (s >= ff->rows || ff->start[s + 1] - ff->start[s] != deg || d->faceRot[j] >= deg) { verdict = "WRONG FACE"; break; }
    for (uint32_t k = 0; k < deg; k++)
      if (d->vertSlot[m->faceIdx[a + k]] != ff->idx[ff->start[s] + (d->faceRot[j] + k) % deg]) verdict = "WRONG FACE";
  }
  free(seen);
  mesh_freeHier(&g);
  return verdict;
}

static int run(const bh_Case *c, int reps) {
  mesh_Hier h;
  mesh_Err err = {{0}};
  double tb = 1e300;
  size_t heap = 0;
  for (int r = 0; r < reps; r++) {
    malloc_trim(0);
    size_t before = heapBytes();
    double t0 = cpuNow();
    if (mesh_buildHier(&h, c->topo, c->levels, c->nv, c->nf, c->start, c->idx, 1u << 27, &err)) {
      printf("| %s | | %d | mesh_buildHier failed: %s |\n", c->name, c->levels, err.msg);
      return 1;
    }
    double dt = cpuNow() - t0;
    heap = heapBytes() - before;
    if (dt < tb) tb = dt;
    if (r + 1 < reps) mesh_freeHier(&h);
  }
  int L = c->levels;
  uint32_t n = h.nVerts[L];
  uint64_t tables = 0;
  for (int k = 0; k < L; k++) tables += levelBytes(&h.lev[k]);
  uint64_t finest = csrBytes(&h.lev[L - 1].fineFaces);

  mesh_Mesh m;
  if (flatShuffled(&h, c, &m, 0x5eed + (uint64_t)L)) {
    printf("| %s | out of memory |\n", c->name);
    mesh_freeHier(&h);
    return 1;
  }
  double td[2] = {1e300, 1e300};
  const char *verdict[2] = {"", ""};
  int found[2] = {-1, -1};
  int bad = 0;
  for (int pass = 0; pass < 2; pass++)
    for (int r = 0; r < reps; r++) {
      mesh_Detect d;
      memset(&d, 0, sizeof d);
      double t0 = cpuNow();
      int rc = mesh_detect(&d, &m, pass ? 0 : (int)c->topo, MESH_MAX_LEVELS, &err);
      double dt = cpuNow() - t0;
      if (dt < td[pass]) td[pass] = dt;
      if (rc) {
        verdict[pass] = "DETECT FAILED";
        fprintf(stderr, "b_hier: %s: %s\n", c->name, err.msg);
      } else {
        found[pass] = d.levels;
        verdict[pass] = verify(&d, &m, c, &h);
      }
      bad |= strcmp(verdict[pass], "exact") != 0;
      mesh_freeDetect(&d);
    }
  static const char *topoName[] = {"?", "quad", "tri", "dual"};
  char heapTxt[32] = "n/a"; /* mallinfo2 sees nothing under ASan's allocator */
  if (heap > 0) snprintf(heapTxt, sizeof heapTxt, "%.1f", (double)heap / n);
  printf("| %s | %s | %d | %u | %u | %.0f | %.1f | %.1f | %s | %.0f | %d %s | %.0f | %d %s |\n", c->name, topoName[c->topo], L, n,
         h.nFaces[L], tb * 1e3, (double)tables / n, (double)finest / n, heapTxt, td[0] * 1e3, found[0], verdict[0],
         td[1] * 1e3, found[1], verdict[1]);
  fflush(stdout);
  mesh_free(&m);
  mesh_freeHier(&h);
  return bad;
}

int main(int argc, char **argv) {
  int reps = argc > 1 ? atoi(argv[1]) : 1;
  if (reps < 1) reps = 1;
  const char *large = getenv("LARGE");
  const bh_Case cases[] = {
    {"cube", LIFT_TOPO_QUAD, 9, 8, 6, k_cubeP, k_cubeS, k_cubeI},
    {"icosahedron", LIFT_TOPO_TRI, 8, 12, 20, k_icoP, k_icoS, k_icoI},
    {"cube", LIFT_TOPO_DUAL, 9, 8, 6, k_cubeP, k_cubeS, k_cubeI},
    {"icosahedron", LIFT_TOPO_TRI, 9, 12, 20, k_icoP, k_icoS, k_icoI}, /* LARGE=1 only: 2.6M vertices */
  };
  size_t ncases = sizeof cases / sizeof cases[0] - !(large && !strcmp(large, "1"));
  printf("Hierarchy tables and detection (issue 2), best of %d, CPU ms. *tables*: all lift_Level arrays of all\n"
         "levels, counted from their sizes; *faces*: the finest mesh's face lists (part of *tables*); *heap*: heap\n"
         "growth of mesh_buildHier; all in bytes per finest-level vertex. *detect*: mesh_detect on the finest mesh\n"
         "as a flat mesh (vertices and faces shuffled, faces rotated), for the known topology and for all\n"
         "topologies (topo 0, as `sublift info`), with the levels found and the check of the returned permutation\n"
         "against the hierarchy rebuilt from the found base (*exact*). LARGE=1 adds the 2.6M-vertex icosahedron.\n\n",
         reps);
  printf("| base | topology | L | vertices | faces | build ms | tables B/v | faces B/v | heap B/v | detect ms | "
         "found | detect any ms | found |\n");
  printf("|---|---|--:|--:|--:|--:|--:|--:|--:|--:|---|--:|---|\n");
  int bad = 0;
  for (size_t i = 0; i < ncases; i++) bad |= run(&cases[i], reps);
  return bad;
}
