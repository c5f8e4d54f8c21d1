/* cli_mesh.c -- helpers shared by the commands: sl_Mesh <-> mesh_Mesh, option values. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"

void cli_viewMesh(sl_Mesh *s, const mesh_Mesh *m) {
  memset(s, 0, sizeof *s);
  s->vertexCount = m->nv;
  s->pos = m->ipos;
  s->faceCount = m->nf;
  s->faceStart = m->faceStart;
  s->faceIndex = m->faceIdx;
  s->hasQuant = m->hasQuant;
  memcpy(s->origin, m->origin, sizeof s->origin);
  s->step = m->step;
}

void cli_takeMesh(mesh_Mesh *m, sl_Mesh *s) {
  memset(m, 0, sizeof *m);
  m->nv = s->vertexCount;
  m->nf = s->faceCount;
  m->ipos = s->pos; /* both sides allocate with malloc: mesh_free releases them */
  m->faceStart = s->faceStart;
  m->faceIdx = s->faceIndex;
  m->hasQuant = s->hasQuant;
  memcpy(m->origin, s->origin, sizeof m->origin);
  m->step = s->step;
  memset(s, 0, sizeof *s);
}

int cli_parseNum(const char *cmd, const char *opt, const char *s, double lo, double hi, double *out) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (!*s || *end || errno || !(v >= lo && v <= hi))
    return cli_fail(cmd, "%s needs a number in %g..%g, got '%s'", opt, lo, hi, s);
  *out = v;
  return 0;
}

int cli_parseInt(const char *cmd, const char *opt, const char *s, int lo, int hi, int *out) {
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (!*s || *end || errno || v < lo || v > hi)
    return cli_fail(cmd, "%s needs an integer in %d..%d, got '%s'", opt, lo, hi, s);
  *out = (int)v;
  return 0;
}
