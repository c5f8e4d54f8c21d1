/* t_meshcheck.c -- mesh_validate error cases and mesh_stats figures on meshes whose topology is known
 * by construction (cube, open cube, tori, cylinders, disjoint unions). */
#include <string.h>
#include "mesh.h"
#include "test.h"

static t_Counts tc;

/* Growable mesh under construction: integer positions, polygon faces. */
typedef struct { mesh_Mesh m; uint32_t capV, capF, capC; } Gen;

static uint32_t addV(Gen *g, int x, int y, int z) {
  if (g->m.nv == g->capV) {
    g->capV = g->capV * 2 + 16;
    g->m.ipos = realloc(g->m.ipos, 3 * (size_t)g->capV * sizeof(int32_t));
  }
  int32_t *p = g->m.ipos + 3 * (size_t)g->m.nv;
  p[0] = x, p[1] = y, p[2] = z;
  return g->m.nv++;
}

static void addF(Gen *g, int n, const uint32_t *v) {
  if (g->m.nf + 1 >= g->capF) {
    g->capF = g->capF * 2 + 16;
    g->m.faceStart = realloc(g->m.faceStart, g->capF * sizeof(uint32_t));
  }
  if (g->m.nf == 0) g->m.faceStart[0] = 0;
  uint32_t s = g->m.faceStart[g->m.nf];
  if (s + (uint32_t)n > g->capC) {
    g->capC = (s + (uint32_t)n) * 2;
    g->m.faceIdx = realloc(g->m.faceIdx, g->capC * sizeof(uint32_t));
  }
  if (n) memcpy(g->m.faceIdx + s, v, (size_t)n * sizeof *v);
  g->m.faceStart[++g->m.nf] = s + (uint32_t)n;
}
static void addF3(Gen *g, uint32_t a, uint32_t b, uint32_t c) { uint32_t v[] = {a, b, c}; addF(g, 3, v); }
static void addF4(Gen *g, uint32_t a, uint32_t b, uint32_t c, uint32_t d) { uint32_t v[] = {a, b, c, d}; addF(g, 4, v); }

static void genInit(Gen *g) {
  memset(g, 0, sizeof *g);
  g->m.faceStart = calloc(1, sizeof(uint32_t));
  g->capF = 1;
}

/* Outward-oriented cube (all quads) with vertex offset o; skip = face to leave out (-1 none). */
static void cube(Gen *g, int skip, int dx) {
  uint32_t o = g->m.nv;
  for (int i = 0; i < 8; i++) addV(g, (i >> 2 & 1) + dx, i >> 1 & 1, i & 1);
  static const uint32_t f[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (int k = 0; k < 6; k++)
    if (k != skip) addF4(g, o + f[k][0], o + f[k][1], o + f[k][2], o + f[k][3]);
}

/* n x m quad grid; wrapU/wrapV glue opposite sides (torus when both, cylinder when one). */
static void grid(Gen *g, int n, int m, int wrapU, int wrapV) {
  uint32_t o = g->m.nv;
  int nu = wrapU ? n : n + 1, nvv = wrapV ? m : m + 1;
  for (int j = 0; j < nvv; j++)
    for (int i = 0; i < nu; i++) addV(g, i, j, 0);
  for (int j = 0; j < m; j++)
    for (int i = 0; i < n; i++) {
      uint32_t a = o + (uint32_t)(j * nu + i), b = o + (uint32_t)(j * nu + (i + 1) % nu);
      uint32_t c = o + (uint32_t)(((j + 1) % nvv) * nu + (i + 1) % nu), d = o + (uint32_t)(((j + 1) % nvv) * nu + i);
      addF4(g, a, b, c, d);
    }
}

static int expectInvalid(Gen *g, const char *needle, unsigned flags) {
  mesh_Err e = {{0}};
  int r = mesh_validate(&g->m, flags, &e);
  int ok = r == MESH_ERR_INVALID && strstr(e.msg, needle) != NULL;
  if (!ok) fprintf(stderr, "want '%s', got %d '%s'\n", needle, r, e.msg);
  mesh_free(&g->m);
  return ok;
}

static void testValidateErrors(void) {
  Gen g;
  mesh_Err e = {{0}};

  genInit(&g);
  cube(&g, -1, 0);
  CHECKF(&tc, mesh_validate(&g.m, 0, &e) == 0, "%s", e.msg);
  g.m.faceIdx[13] = 8;
  CHECK(&tc, expectInvalid(&g, "face 3: corner 1 refers to vertex 8", 0));

  genInit(&g);
  cube(&g, -1, 0);
  addF(&g, 2, (const uint32_t[]){0, 1});
  CHECK(&tc, expectInvalid(&g, "face 6 has 2 corners", 0));

  genInit(&g);
  cube(&g, -1, 0);
  addF(&g, 0, NULL);
  CHECK(&tc, expectInvalid(&g, "face 6 has 0 corners", 0));

  genInit(&g);
  cube(&g, 5, 0);
  addF4(&g, 1, 5, 7, 5);
  CHECK(&tc, expectInvalid(&g, "face 5 uses vertex 5 twice (corners 1 and 3)", 0));

  genInit(&g); /* degree beyond the limit */
  for (uint32_t i = 0; i <= MESH_MAX_FACE_DEGREE; i++) addV(&g, (int)i, 0, 0);
  {
    uint32_t v[MESH_MAX_FACE_DEGREE + 1];
    for (uint32_t i = 0; i <= MESH_MAX_FACE_DEGREE; i++) v[i] = i;
    addF(&g, MESH_MAX_FACE_DEGREE + 1, v);
  }
  CHECK(&tc, expectInvalid(&g, "face 0 has 65 corners (limit 64)", 0));

  genInit(&g); /* three triangles on edge (0,1) */
  for (int i = 0; i < 5; i++) addV(&g, i, i * i, 0);
  addF3(&g, 0, 1, 2);
  addF3(&g, 1, 0, 3);
  addF3(&g, 0, 1, 4);
  CHECK(&tc, expectInvalid(&g, "non-manifold edge (0,1): used by 3 faces (faces 0, 1, 2)", 0));

  genInit(&g); /* one flipped face of a cube */
  cube(&g, -1, 0);
  {
    uint32_t *f = g.m.faceIdx + g.m.faceStart[2], t = f[1];
    f[1] = f[3], f[3] = t;
  }
  CHECK(&tc, expectInvalid(&g, "inconsistent orientation", 0));

  genInit(&g); /* two triangles sharing only a vertex: a bow tie */
  for (int i = 0; i < 5; i++) addV(&g, i, 0, i);
  addF3(&g, 0, 1, 2);
  addF3(&g, 0, 3, 4);
  CHECK(&tc, expectInvalid(&g, "non-manifold vertex 0: its faces form 2 separate fans", 0));

  genInit(&g); /* two cubes glued at one corner: closed fans, still two of them */
  cube(&g, -1, 0);
  cube(&g, -1, 1);
  for (uint32_t i = 0; i < g.m.faceStart[g.m.nf]; i++)
    if (g.m.faceIdx[i] == 8) g.m.faceIdx[i] = 4; /* second cube's corner (1,0,0) is the first's (1,0,0) */
  CHECK(&tc, expectInvalid(&g, "non-manifold vertex 4: its faces form 2 separate fans", MESH_ALLOW_UNREFERENCED));

  genInit(&g);
  cube(&g, -1, 0);
  addV(&g, 9, 9, 9);
  CHECK(&tc, mesh_validate(&g.m, MESH_ALLOW_UNREFERENCED, &e) == 0);
  CHECK(&tc, expectInvalid(&g, "vertex 8 is not used by any face", 0));

  genInit(&g);
  cube(&g, -1, 0);
  g.m.faceStart[3] = 100;
  CHECK(&tc, expectInvalid(&g, "face 2: bad faceStart", 0));
}

static void checkStats(Gen *g, uint32_t ne, uint32_t loops, uint32_t comps, uint32_t closed, int64_t euler, int64_t genus,
                       int line) {
  mesh_Stats s;
  mesh_Err e = {{0}};
  int r = mesh_stats(&s, &g->m, &e);
  CHECKF(&tc, r == 0 && s.manifold, "line %d: %d %s / %s", line, r, e.msg, s.why);
  CHECKF(&tc, s.ne == ne && s.boundaryLoops == loops && s.components == comps && s.closedComponents == closed &&
                  s.euler == euler && s.genus == genus,
         "line %d: E %llu loops %u comps %u closed %u chi %lld genus %lld", line, (unsigned long long)s.ne, s.boundaryLoops,
         s.components, s.closedComponents, (long long)s.euler, (long long)s.genus);
  CHECK(&tc, mesh_validate(&g->m, MESH_ALLOW_UNREFERENCED, &e) == 0);
}

static void testStats(void) {
  Gen g;
  mesh_Stats s;
  mesh_Err e = {{0}};

  genInit(&g);
  cube(&g, -1, 0);
  checkStats(&g, 12, 0, 1, 1, 2, 0, __LINE__);
  mesh_stats(&s, &g.m, &e);
  CHECK(&tc, s.nv == 8 && s.nf == 6 && s.corners == 24 && s.degreeHist[4] == 6 && s.valenceHist[3] == 8);
  CHECK(&tc, s.minValence == 3 && s.maxValence == 3 && s.boundaryEdges == 0 && s.isInteger && s.unreferenced == 0);
  CHECK(&tc, s.imin[0] == 0 && s.imax[0] == 1 && s.bboxMax[2] == 1.0);
  mesh_free(&g.m);

  genInit(&g); /* open box: one loop of 4 edges */
  cube(&g, 3, 0);
  checkStats(&g, 12, 1, 1, 0, 1, 0, __LINE__);
  mesh_stats(&s, &g.m, &e);
  CHECK(&tc, s.boundaryEdges == 4 && s.valenceHist[3] == 8);
  mesh_free(&g.m);

  genInit(&g); /* torus 7 x 5 */
  grid(&g, 7, 5, 1, 1);
  checkStats(&g, 70, 0, 1, 1, 0, 1, __LINE__);
  mesh_stats(&s, &g.m, &e);
  CHECK(&tc, s.valenceHist[4] == 35 && s.maxValence == 4);
  mesh_free(&g.m);

  genInit(&g); /* cylinder: two boundary loops, genus 0 */
  grid(&g, 6, 3, 1, 0);
  checkStats(&g, 6 * 3 + 6 * 4, 2, 1, 0, 0, 0, __LINE__);
  mesh_free(&g.m);

  genInit(&g); /* flat 4 x 3 grid: a disc */
  grid(&g, 4, 3, 0, 0);
  checkStats(&g, 4 * 4 + 5 * 3, 1, 1, 0, 1, 0, __LINE__);
  mesh_stats(&s, &g.m, &e);
  CHECK(&tc, s.boundaryEdges == 14 && s.valenceHist[2] == 4 && s.valenceHist[3] == 10 && s.valenceHist[4] == 6);
  mesh_free(&g.m);

  genInit(&g); /* two tori + a cube + a tetrahedron (triangles) + an isolated vertex */
  grid(&g, 5, 4, 1, 1);
  grid(&g, 3, 3, 1, 1);
  cube(&g, -1, 10);
  {
    uint32_t o = g.m.nv;
    for (int i = 0; i < 4; i++) addV(&g, 20 + (i & 1), i >> 1, i == 3);
    addF3(&g, o, o + 2, o + 1);
    addF3(&g, o, o + 1, o + 3);
    addF3(&g, o, o + 3, o + 2);
    addF3(&g, o + 1, o + 2, o + 3);
  }
  addV(&g, -5, -5, -5);
  checkStats(&g, 40 + 18 + 12 + 6, 0, 4, 4, 0 + 0 + 2 + 2, 2, __LINE__);
  mesh_stats(&s, &g.m, &e);
  CHECK(&tc, s.unreferenced == 1 && s.degreeHist[3] == 4 && s.degreeHist[4] == 20 + 9 + 6 && s.imin[0] == -5);
  mesh_free(&g.m);

  genInit(&g); /* stats survive a non-manifold mesh */
  for (int i = 0; i < 5; i++) addV(&g, i, 0, 0);
  addF3(&g, 0, 1, 2);
  addF3(&g, 1, 0, 3);
  addF3(&g, 0, 1, 4);
  CHECK(&tc, mesh_stats(&s, &g.m, &e) == 0 && !s.manifold && strstr(s.why, "non-manifold edge") && s.genus == -1);
  CHECK(&tc, s.ne == 7 && s.boundaryEdges == 6 && s.components == 1 && s.valenceHist[4] == 2);
  g.m.faceIdx[0] = 77;
  CHECK(&tc, mesh_stats(&s, &g.m, &e) == MESH_ERR_INVALID && strstr(e.msg, "vertex 77"));
  mesh_free(&g.m);

  genInit(&g); /* empty mesh */
  CHECK(&tc, mesh_stats(&s, &g.m, &e) == 0 && s.nv == 0 && s.ne == 0 && s.components == 0 && s.manifold);
  mesh_free(&g.m);

  genInit(&g); /* a larger torus: linear-time path */
  grid(&g, 400, 300, 1, 1);
  checkStats(&g, 240000, 0, 1, 1, 0, 1, __LINE__);
  mesh_free(&g.m);

  genInit(&g); /* a fan of 200 triangles around one vertex: the large-bucket sort */
  addV(&g, 0, 0, 0);
  for (int i = 0; i < 200; i++) addV(&g, i, 1, 0);
  for (uint32_t i = 0; i < 200; i++) addF3(&g, 0, 1 + i, 1 + (i + 1) % 200);
  checkStats(&g, 400, 1, 1, 0, 1, 0, __LINE__);
  mesh_stats(&s, &g.m, &e);
  CHECK(&tc, s.maxValence == 200 && s.valenceHist[MESH_STATS_MAX_VALENCE] == 1 && s.valenceHist[3] == 200);
  mesh_free(&g.m);
}

int main(void) {
  testValidateErrors();
  testStats();
  return t_report("t_meshcheck", &tc);
}
