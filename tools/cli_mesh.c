/* cli_mesh.c -- helpers shared by the commands: sl_Mesh <-> mesh_Mesh, option values. */
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include "cli.h"
#ifdef SL_HAVE_GLTF
#include "mesh_gltf.h"
#endif

int cli_isGltf(const char *path) {
  static const char *const k_ext[] = {".gltf", ".glb"};
  const size_t n = strlen(path);
  for (int e = 0; e < 2; e++) {
    const size_t k = strlen(k_ext[e]);
    int same = n >= k;
    for (size_t i = 0; same && i < k; i++) same = (char)(path[n - k + i] | 0x20) == k_ext[e][i];
    if (same) return 1;
  }
  return 0;
}

#ifndef SL_HAVE_GLTF
static int noGltf(const char *path, mesh_Err *err) {
  return mesh_fail(err, MESH_ERR_FORMAT, "%s: this sublift was built without glTF support (apt-get install "
                   "libtinygltf-dev, then make)", path);
}
#endif

int cli_readMesh(mesh_Mesh *m, const char *path, mesh_Err *err) {
  memset(m, 0, sizeof *m);
  if (!cli_isGltf(path)) return mesh_read(m, path, MESH_FMT_AUTO, err);
#ifdef SL_HAVE_GLTF
  return mesh_readGltf(m, path, err);
#else
  return noGltf(path, err);
#endif
}

int cli_writeMesh(const mesh_Mesh *m, const char *path, const mesh_WriteOpts *wo, mesh_Err *err) {
  if (!cli_isGltf(path)) return mesh_write(m, path, wo, err);
#ifdef SL_HAVE_GLTF
  mesh_Mesh v = *m; /* integers as stored: true scale only when floats were asked for (the node transform) */
  if (!wo || !wo->asFloat) v.hasQuant = 0;
  return mesh_writeGltf(&v, path, err);
#else
  return noGltf(path, err);
#endif
}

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
