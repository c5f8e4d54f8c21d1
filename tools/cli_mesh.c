/* cli_mesh.c -- conversions between the codec's sl_Mesh and mesh/'s mesh_Mesh for the commands. */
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
