/* cmd_info.c -- `sublift info FILE`: counts, degrees, topology, coordinates and the detected
 * subdivision structure of a mesh file. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#include "mesh.h"
#include "mesh_hier.h"

/* Detection lives in mesh/mesh_detect.c (another module); build with -DSL_INFO_DETECT=0 to leave it out. */
#ifndef SL_INFO_DETECT
#define SL_INFO_DETECT 1
#endif

static void usage(FILE *f) {
  fprintf(f, "usage: sublift info [--bits Q | --step S] [--topo quad|tri|dual] [--no-detect] FILE\n\n"
             "Describe a .slift stream (header, levels, schemes, a test decode) or a mesh file\n"
             "(OBJ, PLY, OFF): counts, polygon degrees, edges, boundary loops,\n"
             "components, Euler characteristic and genus, valence histogram, bounding box, integer or\n"
             "float coordinates and their quantization, and the detected subdivision structure.\n"
             "  --bits Q     quantize float coordinates to Q bits (1..24) over the largest bbox extent\n"
             "  --step S     quantize float coordinates with step S (origin 0)\n"
             "  --topo T     look only for this subdivision topology (default: all)\n"
             "  --no-detect  skip subdivision-connectivity detection\n");
}

static const char *topoName(int t) {
  return t == LIFT_TOPO_QUAD ? "quad" : t == LIFT_TOPO_TRI ? "tri" : t == LIFT_TOPO_DUAL ? "dual" : "?";
}

static void printDetect(const mesh_Mesh *m, int topo) {
#if SL_INFO_DETECT
  mesh_Detect d;
  mesh_Err e = {{0}};
  memset(&d, 0, sizeof d);
  int r = mesh_detect(&d, m, topo, MESH_MAX_LEVELS, &e);
  if (r < 0) {
    printf("structure:    none (%s)\n", e.msg);
  } else if (d.levels == 0) {
    printf("structure:    no subdivision levels found%s%s\n", e.msg[0] ? ": " : "", e.msg);
  } else {
    printf("structure:    %s topology, %d level%s over a base of %u vertices, %u faces\n", topoName(d.topo),
           d.levels, d.levels == 1 ? "" : "s", d.baseNv, d.baseNf);
  }
  mesh_freeDetect(&d);
#else
  (void)m;
  (void)topo;
  printf("structure:    (detection not built in)\n");
#endif
}

static void printHist(const char *label, const uint32_t *h, unsigned n, unsigned lastIsMore) {
  printf("%s", label);
  for (unsigned i = 0; i < n; i++)
    if (h[i]) printf(" %u%s:%u", i, lastIsMore && i + 1 == n ? "+" : "", h[i]);
  printf("\n");
}

/* A .slift stream starts with the magic "SLFT". */
static int isStream(const char *path) {
  char magic[4] = {0};
  FILE *f = fopen(path, "rb");
  if (!f) return 0;
  size_t n = fread(magic, 1, 4, f);
  fclose(f);
  return n == 4 && !memcmp(magic, "SLFT", 4);
}

int cmd_info(int argc, char **argv) {
  const char *path = NULL;
  int bits = 0, topo = 0, detect = 1;
  double step = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); return 0; }
    if (!strcmp(a, "--bits") || !strcmp(a, "--step") || !strcmp(a, "--topo")) {
      if (i + 1 >= argc) return cli_fail("info", "%s needs a value", a), 2;
      const char *v = argv[++i];
      char *end;
      if (!strcmp(a, "--bits")) {
        long b = strtol(v, &end, 10);
        if (*end || b < 1 || b > 24) return cli_fail("info", "--bits must be an integer in 1..24"), 2;
        bits = (int)b;
      } else if (!strcmp(a, "--step")) {
        step = strtod(v, &end);
        if (*end || !(step > 0)) return cli_fail("info", "--step must be a positive number"), 2;
      } else {
        topo = !strcmp(v, "quad") ? LIFT_TOPO_QUAD : !strcmp(v, "tri") ? LIFT_TOPO_TRI : !strcmp(v, "dual") ? LIFT_TOPO_DUAL : -1;
        if (topo < 0) return cli_fail("info", "--topo must be quad, tri or dual"), 2;
      }
    } else if (!strcmp(a, "--no-detect")) {
      detect = 0;
    } else if (a[0] == '-' && a[1]) {
      return cli_fail("info", "unknown option '%s' (try 'sublift info --help')", a), 2;
    } else if (path) {
      return cli_fail("info", "more than one file given"), 2;
    } else {
      path = a;
    }
  }
  if (!path) { usage(stderr); return 2; }
  if (bits && step > 0) return cli_fail("info", "give --bits or --step, not both"), 2;
  if (isStream(path)) return cmd_infoStream(path);

  mesh_Mesh m;
  mesh_Err e = {{0}};
  int r = cli_readMesh(&m, path, &e);
  if (r) return cli_fail("info", "%s: %s", path, e.msg);
  int quantized = 0;
  if (bits || step > 0) {
    if ((r = mesh_quantize(&m, bits, step, &e))) {
      mesh_free(&m);
      return cli_fail("info", "%s: %s", path, e.msg);
    }
    quantized = 1;
  }
  mesh_Stats s;
  if ((r = mesh_stats(&s, &m, &e))) {
    mesh_free(&m);
    return cli_fail("info", "%s: %s", path, e.msg);
  }
  static const char *const k_fmt[] = {"by content", "OBJ", "PLY", "OFF"};
  printf("file:         %s (%s)\n", path, cli_isGltf(path) ? "glTF" : k_fmt[mesh_formatFromPath(path)]);
  printf("vertices:     %u", s.nv);
  if (s.unreferenced) printf(" (%u not used by any face)", s.unreferenced);
  printf("\nfaces:        %u (%llu corners)\n", s.nf, (unsigned long long)s.corners);
  printHist("degrees:     ", s.degreeHist, MESH_MAX_FACE_DEGREE + 1, 0);
  printf("edges:        %llu (%llu on the boundary)\n", (unsigned long long)s.ne, (unsigned long long)s.boundaryEdges);
  printf("valence:      %u..%u\n", s.minValence, s.maxValence);
  printHist("valences:    ", s.valenceHist, MESH_STATS_MAX_VALENCE + 1, 1);
  printf("components:   %u\n", s.components);
  printf("euler:        %lld\n", (long long)s.euler);
  if (s.manifold) {
    printf("manifold:     yes, oriented\n");
    printf("boundary:     %u loop%s; %u of %u components closed\n", s.boundaryLoops, s.boundaryLoops == 1 ? "" : "s",
           s.closedComponents, s.components);
    printf("genus:        %lld%s\n", (long long)s.genus, s.components > 1 ? " (sum over components)" : "");
  } else {
    printf("manifold:     no: %s\n", s.why);
  }
  if (s.isInteger) {
    int32_t lo = 0, hi = 0;
    for (int c = 0; c < 3; c++) {
      if (s.imin[c] < lo) lo = s.imin[c];
      if (s.imax[c] > hi) hi = s.imax[c];
    }
    printf("coordinates:  integer%s, x %d..%d, y %d..%d, z %d..%d\n", quantized ? " (quantized here)" : "",
           s.imin[0], s.imax[0], s.imin[1], s.imax[1], s.imin[2], s.imax[2]);
    long long mag = -(long long)lo > hi ? -(long long)lo : hi;
    int bitsNeeded = 0;
    while (bitsNeeded < 40 && (1LL << bitsNeeded) <= mag) bitsNeeded++;
    printf("range:        |c| <= %lld (%d bits + sign); %s the codec limit %d\n", mag, bitsNeeded,
           mag <= LIFT_MAX_COORD ? "within" : "BEYOND", LIFT_MAX_COORD);
    if (m.hasQuant) {
      printf("quantization: origin %.17g %.17g %.17g, step %.17g\n", m.origin[0], m.origin[1], m.origin[2], m.step);
      printf("bbox:         %.9g %.9g %.9g .. %.9g %.9g %.9g (true units)\n", m.origin[0] + m.step * s.bboxMin[0],
             m.origin[1] + m.step * s.bboxMin[1], m.origin[2] + m.step * s.bboxMin[2], m.origin[0] + m.step * s.bboxMax[0],
             m.origin[1] + m.step * s.bboxMax[1], m.origin[2] + m.step * s.bboxMax[2]);
    } else {
      printf("quantization: none (coordinates are used as they are)\n");
    }
  } else {
    printf("coordinates:  float (encoding needs --bits or --step)\n");
    printf("bbox:         %.9g %.9g %.9g .. %.9g %.9g %.9g\n", s.bboxMin[0], s.bboxMin[1], s.bboxMin[2], s.bboxMax[0],
           s.bboxMax[1], s.bboxMax[2]);
  }
  if (!detect) printf("structure:    (detection skipped)\n");
  else if (!s.manifold) printf("structure:    none (not an oriented manifold)\n");
  else printDetect(&m, topo);
  mesh_free(&m);
  return 0;
}
