/* sl_common.c -- pieces shared by the encoder and the decoder: names, byte helpers, CRC-32, and the
 * coefficient context model (FORMAT.md#coefficients). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "sl_internal.h"

_Static_assert(FLT_EVAL_METHOD == 0, "shear frames need IEEE double evaluation without excess precision");

const char *sl_errorName(int code) {
  switch (code) {
    case SL_OK: return "ok";
    case SL_AGAIN: return "need more input";
    case SL_DONE: return "done";
    case SL_ERR_PARAM: return "invalid parameter";
    case SL_ERR_DST_SMALL: return "destination buffer too small";
    case SL_ERR_TRUNCATED: return "truncated stream";
    case SL_ERR_CORRUPT: return "corrupted stream";
    case SL_ERR_VERSION: return "not a sublift stream or unsupported format version";
    case SL_ERR_LIMIT: return "stream exceeds the decoder's limits";
    case SL_ERR_MEMORY: return "out of memory";
    case SL_ERR_TOPOLOGY: return "no usable subdivision connectivity";
    case SL_ERR_RANGE: return "coordinate out of range";
    case SL_ERR_TRAILING: return "trailing bytes after the frame";
    case SL_ERR_INVALID_MESH: return "invalid mesh";
    default: return "unknown error";
  }
}

static const char *const k_schemeNames[] = {"auto", "linear", "cubic", "quintic", "loop", "cc", "ds",
                                            "interp-quad", "interp-tri", "interp-dual"};
static const int k_schemeTopo[] = {0, SL_TOPO_QUAD, SL_TOPO_QUAD, SL_TOPO_QUAD, SL_TOPO_TRI, SL_TOPO_QUAD,
                                   SL_TOPO_DUAL, SL_TOPO_QUAD, SL_TOPO_TRI, SL_TOPO_DUAL};
#define SCHEME_IDS ((int)(sizeof k_schemeNames / sizeof k_schemeNames[0]))

const char *sl_schemeName(int scheme) {
  return scheme >= 0 && scheme < SCHEME_IDS ? k_schemeNames[scheme] : NULL;
}
int sl_schemeFromName(const char *name) {
  if (!name) return SL_ERR_PARAM;
  for (int i = 0; i < SCHEME_IDS; i++)
    if (!strcmp(name, k_schemeNames[i])) return i;
  if (!strcmp(name, "catmull-clark")) return SL_SCHEME_CATMULL_CLARK;
  if (!strcmp(name, "doo-sabin")) return SL_SCHEME_DOO_SABIN;
  return SL_ERR_PARAM;
}
int sl_topologyOfScheme(int scheme) {
  return scheme > 0 && scheme < SCHEME_IDS ? k_schemeTopo[scheme] : 0;
}

void sl_setWhy(char *why, size_t cap, const char *fmt, ...) {
  if (!why || !cap) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, cap, fmt, ap);
  va_end(ap);
}

void sl_freeMesh(sl_Mesh *m) {
  if (!m) return;
  free(m->pos);
  free(m->faceStart);
  free(m->faceIndex);
  memset(m, 0, sizeof *m);
}

void sl_defaultCParams(sl_cParams *p) {
  memset(p, 0, sizeof *p);
  p->scheme = SL_SCHEME_AUTO;
  p->topology = SL_TOPO_ANY;
  p->maxLevels = SL_MAX_LEVELS;
}
void sl_defaultDParams(sl_dParams *p) {
  memset(p, 0, sizeof *p);
  p->maxVertices = SL_DEFAULT_MAX_VERTICES;
}

/* ---- bytes ------------------------------------------------------------------------------------------ */
/* CRC-32 (ISO-HDLC: reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF). */
static const uint32_t k_crcTable[256] = {
  0x00000000u, 0x77073096u, 0xee0e612cu, 0x990951bau, 0x076dc419u, 0x706af48fu,
  0xe963a535u, 0x9e6495a3u, 0x0edb8832u, 0x79dcb8a4u, 0xe0d5e91eu, 0x97d2d988u,
  0x09b64c2bu, 0x7eb17cbdu, 0xe7b82d07u, 0x90bf1d91u, 0x1db71064u, 0x6ab020f2u,
  0xf3b97148u, 0x84be41deu, 0x1adad47du, 0x6ddde4ebu, 0xf4d4b551u, 0x83d385c7u,
  0x136c9856u, 0x646ba8c0u, 0xfd62f97au, 0x8a65c9ecu, 0x14015c4fu, 0x63066cd9u,
  0xfa0f3d63u, 0x8d080df5u, 0x3b6e20c8u, 0x4c69105eu, 0xd56041e4u, 0xa2677172u,
  0x3c03e4d1u, 0x4b04d447u, 0xd20d85fdu, 0xa50ab56bu, 0x35b5a8fau, 0x42b2986cu,
  0xdbbbc9d6u, 0xacbcf940u, 0x32d86ce3u, 0x45df5c75u, 0xdcd60dcfu, 0xabd13d59u,
  0x26d930acu, 0x51de003au, 0xc8d75180u, 0xbfd06116u, 0x21b4f4b5u, 0x56b3c423u,
  0xcfba9599u, 0xb8bda50fu, 0x2802b89eu, 0x5f058808u, 0xc60cd9b2u, 0xb10be924u,
  0x2f6f7c87u, 0x58684c11u, 0xc1611dabu, 0xb6662d3du, 0x76dc4190u, 0x01db7106u,
  0x98d220bcu, 0xefd5102au, 0x71b18589u, 0x06b6b51fu, 0x9fbfe4a5u, 0xe8b8d433u,
  0x7807c9a2u, 0x0f00f934u, 0x9609a88eu, 0xe10e9818u, 0x7f6a0dbbu, 0x086d3d2du,
  0x91646c97u, 0xe6635c01u, 0x6b6b51f4u, 0x1c6c6162u, 0x856530d8u, 0xf262004eu,
  0x6c0695edu, 0x1b01a57bu, 0x8208f4c1u, 0xf50fc457u, 0x65b0d9c6u, 0x12b7e950u,
  0x8bbeb8eau, 0xfcb9887cu, 0x62dd1ddfu, 0x15da2d49u, 0x8cd37cf3u, 0xfbd44c65u,
  0x4db26158u, 0x3ab551ceu, 0xa3bc0074u, 0xd4bb30e2u, 0x4adfa541u, 0x3dd895d7u,
  0xa4d1c46du, 0xd3d6f4fbu, 0x4369e96au, 0x346ed9fcu, 0xad678846u, 0xda60b8d0u,
  0x44042d73u, 0x33031de5u, 0xaa0a4c5fu, 0xdd0d7cc9u, 0x5005713cu, 0x270241aau,
  0xbe0b1010u, 0xc90c2086u, 0x5768b525u, 0x206f85b3u, 0xb966d409u, 0xce61e49fu,
  0x5edef90eu, 0x29d9c998u, 0xb0d09822u, 0xc7d7a8b4u, 0x59b33d17u, 0x2eb40d81u,
  0xb7bd5c3bu, 0xc0ba6cadu, 0xedb88320u, 0x9abfb3b6u, 0x03b6e20cu, 0x74b1d29au,
  0xead54739u, 0x9dd277afu, 0x04db2615u, 0x73dc1683u, 0xe3630b12u, 0x94643b84u,
  0x0d6d6a3eu, 0x7a6a5aa8u, 0xe40ecf0bu, 0x9309ff9du, 0x0a00ae27u, 0x7d079eb1u,
  0xf00f9344u, 0x8708a3d2u, 0x1e01f268u, 0x6906c2feu, 0xf762575du, 0x806567cbu,
  0x196c3671u, 0x6e6b06e7u, 0xfed41b76u, 0x89d32be0u, 0x10da7a5au, 0x67dd4accu,
  0xf9b9df6fu, 0x8ebeeff9u, 0x17b7be43u, 0x60b08ed5u, 0xd6d6a3e8u, 0xa1d1937eu,
  0x38d8c2c4u, 0x4fdff252u, 0xd1bb67f1u, 0xa6bc5767u, 0x3fb506ddu, 0x48b2364bu,
  0xd80d2bdau, 0xaf0a1b4cu, 0x36034af6u, 0x41047a60u, 0xdf60efc3u, 0xa867df55u,
  0x316e8eefu, 0x4669be79u, 0xcb61b38cu, 0xbc66831au, 0x256fd2a0u, 0x5268e236u,
  0xcc0c7795u, 0xbb0b4703u, 0x220216b9u, 0x5505262fu, 0xc5ba3bbeu, 0xb2bd0b28u,
  0x2bb45a92u, 0x5cb36a04u, 0xc2d7ffa7u, 0xb5d0cf31u, 0x2cd99e8bu, 0x5bdeae1du,
  0x9b64c2b0u, 0xec63f226u, 0x756aa39cu, 0x026d930au, 0x9c0906a9u, 0xeb0e363fu,
  0x72076785u, 0x05005713u, 0x95bf4a82u, 0xe2b87a14u, 0x7bb12baeu, 0x0cb61b38u,
  0x92d28e9bu, 0xe5d5be0du, 0x7cdcefb7u, 0x0bdbdf21u, 0x86d3d2d4u, 0xf1d4e242u,
  0x68ddb3f8u, 0x1fda836eu, 0x81be16cdu, 0xf6b9265bu, 0x6fb077e1u, 0x18b74777u,
  0x88085ae6u, 0xff0f6a70u, 0x66063bcau, 0x11010b5cu, 0x8f659effu, 0xf862ae69u,
  0x616bffd3u, 0x166ccf45u, 0xa00ae278u, 0xd70dd2eeu, 0x4e048354u, 0x3903b3c2u,
  0xa7672661u, 0xd06016f7u, 0x4969474du, 0x3e6e77dbu, 0xaed16a4au, 0xd9d65adcu,
  0x40df0b66u, 0x37d83bf0u, 0xa9bcae53u, 0xdebb9ec5u, 0x47b2cf7fu, 0x30b5ffe9u,
  0xbdbdf21cu, 0xcabac28au, 0x53b39330u, 0x24b4a3a6u, 0xbad03605u, 0xcdd70693u,
  0x54de5729u, 0x23d967bfu, 0xb3667a2eu, 0xc4614ab8u, 0x5d681b02u, 0x2a6f2b94u,
  0xb40bbe37u, 0xc30c8ea1u, 0x5a05df1bu, 0x2d02ef8du
};

uint32_t sl_crc32(const uint8_t *p, size_t n) {
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; i++) c = k_crcTable[(c ^ p[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xffffffffu;
}

int sl_readVarint(const uint8_t *p, size_t n, uint32_t *v) {
  uint32_t x = 0;
  for (int i = 0; i < 5; i++) {
    if ((size_t)i >= n) return 0;
    uint32_t b = p[i];
    if (i == 4 && b > 0x0f) return -1; /* beyond 32 bits */
    x |= (b & 0x7f) << (7 * i);
    if (!(b & 0x80)) {
      if (i > 0 && b == 0) return -1; /* non-minimal encoding */
      *v = x;
      return i + 1;
    }
  }
  return -1;
}
size_t sl_writeVarint(uint8_t *p, uint32_t v) {
  size_t n = 0;
  while (v >= 0x80) {
    p[n++] = (uint8_t)(v | 0x80);
    v >>= 7;
  }
  p[n++] = (uint8_t)v;
  return n;
}
void sl_put32(uint8_t *p, uint32_t v) {
  p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
uint32_t sl_get32(const uint8_t *p) {
  return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
void sl_putF64(uint8_t *p, double v) {
  uint64_t u;
  memcpy(&u, &v, 8);
  sl_put32(p, (uint32_t)u);
  sl_put32(p + 4, (uint32_t)(u >> 32));
}
double sl_getF64(const uint8_t *p) {
  uint64_t u = (uint64_t)sl_get32(p) | (uint64_t)sl_get32(p + 4) << 32;
  double v;
  memcpy(&v, &u, 8);
  return v;
}

/* ---- context model ----------------------------------------------------------------------------------- */
void sl_initCoefModels(sl_CoefModels *cm) {
  memset(cm, 0, sizeof *cm); /* a zeroed ent_IntModel / ent_Bit is a fresh model of the default rate (ent.h) */
}
void sl_initBaseModels(sl_BaseModels *bm) {
  memset(bm, 0, sizeof *bm); /* zeroed models are fresh (ent.h) */
}

int sl_predInit(sl_PredLists *pl, uint32_t nv) {
  memset(pl, 0, sizeof *pl);
  pl->nv = nv;
  for (int d = 0; d < 2; d++) {
    pl->head[d] = malloc(((size_t)nv + 1) * sizeof *pl->head[d]);
    if (!pl->head[d]) {
      sl_predFree(pl);
      return SL_ERR_MEMORY;
    }
    for (uint32_t v = 0; v < nv; v++) pl->head[d][v] = LIFT_NONE;
  }
  return SL_OK;
}
void sl_predFree(sl_PredLists *pl) {
  sl_heMapFree(&pl->edges);
  for (int d = 0; d < 2; d++) free(pl->head[d]), free(pl->link[d]), free(pl->other[d]);
  memset(pl, 0, sizeof *pl);
}

static size_t he_slot(const sl_HeMap *m, uint64_t key) {
  size_t h = (size_t)sl_mix64(key) & m->mask;
  while (m->key[h] != UINT64_MAX && m->key[h] != key) h = (h + 1) & m->mask;
  return h;
}
int sl_heMapPut(sl_HeMap *m, uint32_t x, uint32_t y, uint32_t val) {
  if (!m->key || 2 * (m->n + 1) > m->mask + 1) { /* double (first: 512 slots) and re-insert */
    size_t size = m->key ? 2 * (m->mask + 1) : 512;
    uint64_t *k = malloc(size * sizeof *k);
    uint32_t *v = malloc(size * sizeof *v);
    if (!k || !v) {
      free(k), free(v);
      return SL_ERR_MEMORY;
    }
    for (size_t i = 0; i < size; i++) k[i] = UINT64_MAX;
    sl_HeMap g = {k, v, size - 1, m->n};
    for (size_t i = 0; m->key && i <= m->mask; i++)
      if (m->key[i] != UINT64_MAX) {
        size_t h = he_slot(&g, m->key[i]);
        k[h] = m->key[i], v[h] = m->val[i];
      }
    sl_heMapFree(m);
    *m = g;
  }
  uint64_t key = (uint64_t)x << 32 | y;
  size_t h = he_slot(m, key);
  if (m->key[h] == UINT64_MAX) m->key[h] = key, m->val[h] = val, m->n++;
  return SL_OK;
}
uint32_t sl_heMapGet(const sl_HeMap *m, uint32_t x, uint32_t y) {
  if (!m->key) return LIFT_NONE;
  size_t h = he_slot(m, (uint64_t)x << 32 | y);
  return m->key[h] == UINT64_MAX ? LIFT_NONE : m->val[h];
}
void sl_heMapFree(sl_HeMap *m) {
  free(m->key), free(m->val);
  memset(m, 0, sizeof *m);
}

/* Room for m more entries: the entry arrays double. */
static int pred_reserve(sl_PredLists *pl, uint32_t m) {
  size_t need = (size_t)pl->n + m;
  if (need <= pl->cap) return SL_OK;
  size_t cap = pl->cap ? pl->cap : 256;
  while (cap < need) cap *= 2;
  for (int d = 0; d < 2; d++) {
    uint32_t *l = realloc(pl->link[d], cap * sizeof *l);
    if (l) pl->link[d] = l;
    uint32_t *o = realloc(pl->other[d], cap * sizeof *o);
    if (o) pl->other[d] = o;
    if (!l || !o) return SL_ERR_MEMORY;
  }
  pl->cap = cap;
  return SL_OK;
}
int sl_predAddFace(sl_PredLists *pl, const uint32_t *corner, uint32_t n) {
  if (pred_reserve(pl, n) != SL_OK) return SL_ERR_MEMORY;
  for (uint32_t j = 0; j < n; j++) { /* half-edge x = corner[j] -> y = corner[j + 1] */
    uint32_t x = corner[j], y = corner[j + 1 < n ? j + 1 : 0], k = pl->n++;
    pl->other[0][k] = x, pl->link[0][k] = pl->head[0][y], pl->head[0][y] = k;
    pl->other[1][k] = y, pl->link[1][k] = pl->head[1][x], pl->head[1][x] = k;
    if (sl_heMapPut(&pl->edges, x, y, k) != SL_OK) return SL_ERR_MEMORY; /* a repeat (corrupt input) stays once */
  }
  return SL_OK;
}
/* open: pred entry x of v while v -> x is absent; succ entry y of v while y -> v is absent */
static int is_open(const sl_PredLists *pl, int dir, uint32_t v, uint32_t o) {
  return sl_heMapGet(&pl->edges, dir == 0 ? v : o, dir == 0 ? o : v) == LIFT_NONE;
}
int sl_openFind(const sl_PredLists *pl, int dir, uint32_t v, uint32_t x) {
  uint32_t k = pl->head[dir][v];
  int u = 0;
  for (int scanned = 0; scanned < SL_PRED_SEARCH && k != LIFT_NONE; scanned++, k = pl->link[dir][k])
    if (is_open(pl, dir, v, pl->other[dir][k])) {
      if (pl->other[dir][k] == x) return u;
      u++;
    }
  return -1;
}
uint32_t sl_openAt(const sl_PredLists *pl, int dir, uint32_t v, uint32_t u) {
  uint32_t k = pl->head[dir][v];
  for (int scanned = 0; scanned < SL_PRED_SEARCH && k != LIFT_NONE; scanned++, k = pl->link[dir][k])
    if (is_open(pl, dir, v, pl->other[dir][k]) && u-- == 0) return pl->other[dir][k];
  return LIFT_NONE;
}

void sl_freeLevelCtx(sl_LevelCtx *c) {
  if (!c) return;
  free(c->sameStart);
  free(c->same);
  free(c->coarseStart);
  free(c->coarse);
  memset(c, 0, sizeof *c);
}

/* Append the earlier detail slots of a CSR row (slots in [first, s)). */
static uint32_t add_row(uint32_t *out, uint32_t n, const lift_Csr *csr, uint32_t row, uint32_t first, uint32_t s,
                        uint32_t skip) {
  for (uint32_t k = csr->start[row]; k < csr->start[row + 1]; k++) {
    uint32_t t = csr->idx[k];
    if (t >= first && t < s && t != skip) {
      if (out) out[n] = t;
      n++;
    }
  }
  return n;
}

/* Neighbour lists, two passes: count (out == NULL), then fill. See FORMAT.md#coefficients: an edge point's
 * same-level neighbours are the edge points around both endpoints, its coarser ones the endpoints; a quad face
 * point's are its own edge points only, a Doo-Sabin corner's the corners of its V-face (format 5: the wider
 * lists of format 4 coded larger and decoded slower). */
static uint32_t level_nbrs(const lift_Level *lv, uint32_t baseVerts, uint32_t s, uint32_t *same, uint32_t *nSame,
                           uint32_t *coarse, uint32_t *nCoarse, const uint32_t *cornerVert) {
  uint32_t first = lv->nv, ns = 0, nc = 0;
  uint32_t *S = same, *C = coarse; /* NULL: count only */
#define PUSH(arr, n, v) do { if (arr) (arr)[n] = (v); (n)++; } while (0)
  if (lv->topo == LIFT_TOPO_DUAL) {
    ns = add_row(S, ns, &lv->vertCorners, cornerVert[s - first], first, s, s);
  } else if (s < lv->nv + lv->ne) { /* edge point */
    uint32_t e = s - lv->nv, a = lv->edgeVerts[2 * e], b = lv->edgeVerts[2 * e + 1];
    ns = add_row(S, ns, &lv->vertEdges, a, first, s, s);
    ns = add_row(S, ns, &lv->vertEdges, b, first, s, s);
    if (a >= baseVerts) PUSH(C, nc, a);
    if (b >= baseVerts) PUSH(C, nc, b);
  } else { /* face point */
    uint32_t f = s - lv->nv - lv->ne;
    for (uint32_t k = lv->faceEdges.start[f]; k < lv->faceEdges.start[f + 1]; k++) PUSH(S, ns, lv->faceEdges.idx[k]);
  }
#undef PUSH
  *nSame = ns;
  *nCoarse = nc;
  return ns + nc;
}

int sl_buildLevelCtx(sl_LevelCtx *c, const lift_Level *lv, uint32_t baseVerts) {
  memset(c, 0, sizeof *c);
  uint32_t first = lv->nv, end = lv->nFine, n = end - first;
  c->first = first;
  c->end = end;
  c->typeSplit = lv->topo == LIFT_TOPO_QUAD ? lv->nv + lv->ne : end;
  uint32_t *cornerVert = NULL;
  if (lv->topo == LIFT_TOPO_DUAL) { /* which V-face each detail slot belongs to */
    cornerVert = malloc((size_t)n * sizeof *cornerVert + 1);
    if (!cornerVert) goto oom;
    for (uint32_t v = 0; v < lv->vertCorners.rows; v++)
      for (uint32_t k = lv->vertCorners.start[v]; k < lv->vertCorners.start[v + 1]; k++)
        if (lv->vertCorners.idx[k] >= first) cornerVert[lv->vertCorners.idx[k] - first] = v;
  }
  c->sameStart = malloc(((size_t)n + 1) * sizeof(uint32_t));
  c->coarseStart = malloc(((size_t)n + 1) * sizeof(uint32_t));
  if (!c->sameStart || !c->coarseStart) goto oom;
  size_t totS = 0, totC = 0;
  for (uint32_t s = first; s < end; s++) {
    uint32_t ns, nc;
    level_nbrs(lv, baseVerts, s, NULL, &ns, NULL, &nc, cornerVert);
    c->sameStart[s - first] = (uint32_t)totS;
    c->coarseStart[s - first] = (uint32_t)totC;
    totS += ns;
    totC += nc;
  }
  c->sameStart[n] = (uint32_t)totS;
  c->coarseStart[n] = (uint32_t)totC;
  c->same = malloc(totS * sizeof(uint32_t) + 1);
  c->coarse = malloc(totC * sizeof(uint32_t) + 1);
  if (!c->same || !c->coarse) goto oom;
  for (uint32_t s = first; s < end; s++) {
    uint32_t ns, nc;
    level_nbrs(lv, baseVerts, s, c->same + c->sameStart[s - first], &ns, c->coarse + c->coarseStart[s - first], &nc,
               cornerVert);
  }
  free(cornerVert);
  return SL_OK;
oom:
  free(cornerVert);
  sl_freeLevelCtx(c);
  return SL_ERR_MEMORY;
}

/* ---- normal shear (FORMAT.md#normal-shear) ------------------------------------------------------------ */
/* The frames are lift_shear.c's (binary64 operations in a fixed order), so encoder and decoder get the same bits
 * whichever thread and however many ranges compute them. */
int sl_shearBegin(sl_Shear *sh, lift_ShearState *st, const lift_Plan *plan, const mesh_Hier *h, int j,
                  const int32_t *xyz) {
  const lift_Level *lv = &h->lev[j - 1];
  const uint32_t n = lv->nFine - lv->nv;
  double *pos = lift_poolAlloc(sh->pool, 3 * (size_t)lv->nv, sizeof *pos);
  sh->n = n;
  sh->lead = lift_poolAlloc(sh->pool, n, 1);
  sh->ratio = lift_poolAlloc(sh->pool, 2 * (size_t)n, sizeof *sh->ratio);
  st->pool = sh->pool;
  int rc = pos && sh->lead && sh->ratio ? LIFT_OK : LIFT_ERR_MEMORY;
  if (rc == LIFT_OK) {
    lift_preview(plan, j - 1, xyz, pos);
    rc = lift_shearBegin(st, lv, mesh_hierFaces(h, j - 1), pos);
  }
  lift_poolRelease(sh->pool, pos, 3 * (size_t)lv->nv, sizeof *pos);
  if (rc != LIFT_OK) {
    sl_freeShear(sh);
    return SL_ERR_MEMORY;
  }
  return SL_OK;
}

int sl_buildShear(sl_Shear *sh, const lift_Plan *plan, const mesh_Hier *h, int j, const int32_t *xyz) {
  lift_ShearState st = {NULL, NULL, 0, 0, NULL};
  if (sl_shearBegin(sh, &st, plan, h, j, xyz) != SL_OK) return SL_ERR_MEMORY;
  const lift_Level *lv = &h->lev[j - 1];
  lift_shearRange(&st, lv, 0, lv->nFine - lv->nv, sh->lead, sh->ratio);
  lift_shearEnd(&st);
  return SL_OK;
}

void sl_freeShear(sl_Shear *sh) {
  lift_poolRelease(sh->pool, sh->lead, sh->n, 1);
  lift_poolRelease(sh->pool, sh->ratio, 2 * (size_t)sh->n, sizeof *sh->ratio);
  sh->lead = NULL;
  sh->ratio = NULL;
}

/* ---- rounding offsets (FORMAT.md#rounding-offsets) ------------------------------------------------------- */
int sl_fracEdges(sl_Frac *fr, const lift_Plan *plan, const mesh_Hier *h, int j, const int32_t *xyz) {
  const lift_Level *lv = &h->lev[j - 1];
  const size_t nd = (size_t)(lv->nFine - lv->nv);
  fr->frac = NULL;
  fr->pred = NULL;
  if (lift_predictRange(plan, j - 1, xyz, lv->nv, lv->nv, NULL, NULL) != LIFT_OK) return SL_OK; /* not predict-only */
  fr->nd = nd;
  fr->frac = lift_poolAlloc(fr->pool, 3 * nd, sizeof *fr->frac);
  fr->pred = lift_poolAlloc(fr->pool, 3 * nd, sizeof *fr->pred); /* edge points, then scratch for the face points */
  if (!fr->frac || !fr->pred) {
    sl_freeFrac(fr);
    return SL_ERR_MEMORY;
  }
  const uint32_t end = lv->topo == LIFT_TOPO_DUAL ? lv->nFine : lv->nv + lv->ne; /* dual: one group */
  if (lift_predictRange(plan, j - 1, xyz, lv->nv, end, fr->pred, fr->frac) != LIFT_OK) /* cannot happen */
    sl_freeFrac(fr);
  return SL_OK;
}

void sl_fracFaces(sl_Frac *fr, const lift_Plan *plan, const mesh_Hier *h, int j, int32_t *xyz, const int32_t *coef) {
  const lift_Level *lv = &h->lev[j - 1];
  const uint32_t e0 = lv->nv, e1 = lv->nv + lv->ne;
  const size_t ne3 = 3 * (size_t)lv->ne;
  if (!fr->frac || lv->topo != LIFT_TOPO_QUAD) return;
  for (size_t i = 0; i < ne3; i++) /* what synthesis stores (wrapping like lift_store) */
    xyz[3 * (size_t)e0 + i] = (int32_t)(uint32_t)(uint64_t)(coef[3 * (size_t)e0 + i] + fr->pred[i]);
  if (lift_predictRange(plan, j - 1, xyz, e1, lv->nFine, fr->pred + ne3, fr->frac + ne3) != LIFT_OK)
    memset(fr->frac + ne3, 0, 3 * (size_t)lv->nf * sizeof *fr->frac); /* cannot happen; defined anyway */
}

void sl_freeFrac(sl_Frac *fr) {
  lift_poolRelease(fr->pool, fr->frac, 3 * fr->nd, sizeof *fr->frac);
  lift_poolRelease(fr->pool, fr->pred, 3 * fr->nd, sizeof *fr->pred);
  fr->frac = NULL;
  fr->pred = NULL;
}
