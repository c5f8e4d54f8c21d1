/* t_slview.h -- a test mesh (mesh_Mesh) seen as the codec's sl_Mesh, sharing its arrays. */
#ifndef T_SLVIEW_H
#define T_SLVIEW_H

#include <string.h>
#include "mesh.h"
#include "sublift.h"

static inline sl_Mesh t_slView(const mesh_Mesh *m) {
  sl_Mesh s;
  memset(&s, 0, sizeof s);
  s.vertexCount = m->nv;
  s.pos = m->ipos;
  s.faceCount = m->nf;
  s.faceStart = m->faceStart;
  s.faceIndex = m->faceIdx;
  s.hasQuant = m->hasQuant;
  memcpy(s.origin, m->origin, sizeof s.origin);
  s.step = m->step;
  return s;
}

#endif
