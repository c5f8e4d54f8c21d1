/* fuzz_frameinfo.c -- libFuzzer target: the header parser (sl_getFrameInfo) on arbitrary bytes.
 * Properties: no crash or UB; a parsed header obeys FORMAT.md's rules (levels <= 12, schemes run on the
 * topology, counts positive and increasing, corners within 3..64 per face, a refined level's faces and corners
 * within 3 and 8 per vertex, finite quantization); the result
 * depends only on the header bytes (parsing exactly headerSize bytes gives the same info) and every shorter
 * prefix of a valid header asks for more input. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "fuzz_util.h"
#include "sublift.h"

static const int k_fzfTopo[] = {0, SL_TOPO_QUAD, SL_TOPO_QUAD, SL_TOPO_QUAD, SL_TOPO_TRI, SL_TOPO_QUAD, SL_TOPO_DUAL,
                                SL_TOPO_QUAD, SL_TOPO_TRI, SL_TOPO_DUAL};
#define FZF_SCHEMES ((int)(sizeof k_fzfTopo / sizeof k_fzfTopo[0]))

static int fzf_same(const sl_frameInfo *a, const sl_frameInfo *b) { /* field by field: the struct has padding */
  return a->formatVersion == b->formatVersion && a->topology == b->topology && a->levels == b->levels &&
         a->flags == b->flags && !memcmp(a->scheme, b->scheme, sizeof a->scheme) &&
         !memcmp(a->vertexCount, b->vertexCount, sizeof a->vertexCount) &&
         !memcmp(a->faceCount, b->faceCount, sizeof a->faceCount) &&
         !memcmp(a->cornerCount, b->cornerCount, sizeof a->cornerCount) && a->hasQuant == b->hasQuant &&
         a->keepOrder == b->keepOrder && !memcmp(a->origin, b->origin, sizeof a->origin) &&
         !memcmp(&a->step, &b->step, sizeof a->step) && a->headerSize == b->headerSize;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  sl_frameInfo fi;
  int rc = sl_getFrameInfo(&fi, data, size);
  FZ_REQUIRE(rc == SL_OK || rc == SL_AGAIN || rc == SL_ERR_CORRUPT || rc == SL_ERR_VERSION || rc == SL_ERR_LIMIT,
             "frame info returned %d", rc);
  FZ_REQUIRE(sl_errorName(rc) != NULL, "error name");
  if (rc != SL_OK) return 0;
  FZ_REQUIRE(fi.headerSize >= 12 && fi.headerSize <= size, "header size %zu of %zu", fi.headerSize, size);
  FZ_REQUIRE(fi.formatVersion == SL_FORMAT_VERSION && fi.levels <= SL_MAX_LEVELS, "version/levels");
  FZ_REQUIRE(fi.topology >= SL_TOPO_QUAD && fi.topology <= SL_TOPO_DUAL, "topology %u", fi.topology);
  for (uint32_t k = 0; k < fi.levels; k++) {
    int sc = fi.scheme[k];
    FZ_REQUIRE(sc >= 1 && sc < FZF_SCHEMES && k_fzfTopo[sc] == (int)fi.topology, "scheme %d on topology %u", sc, fi.topology);
    FZ_REQUIRE(sl_schemeName(sc) != NULL, "scheme name");
  }
  for (uint32_t k = 0; k <= fi.levels; k++) {
    FZ_REQUIRE(fi.vertexCount[k] > 0 && fi.faceCount[k] > 0, "level %u: zero count", k);
    FZ_REQUIRE(fi.cornerCount[k] >= 3 * (uint64_t)fi.faceCount[k] && fi.cornerCount[k] <= 64 * (uint64_t)fi.faceCount[k],
               "level %u: %u corners for %u faces", k, fi.cornerCount[k], fi.faceCount[k]);
    FZ_REQUIRE(k == 0 || fi.vertexCount[k] > fi.vertexCount[k - 1], "level %u: vertices do not increase", k);
    FZ_REQUIRE(k == 0 || (fi.faceCount[k] <= 3 * (uint64_t)fi.vertexCount[k] &&
                          fi.cornerCount[k] <= 8 * (uint64_t)fi.vertexCount[k]),
               "level %u: %u faces, %u corners for %u vertices", k, fi.faceCount[k], fi.cornerCount[k], fi.vertexCount[k]);
  }
  FZ_REQUIRE(fi.hasQuant == ((fi.flags & 1) != 0) && fi.keepOrder == ((fi.flags & 2) != 0) && fi.flags < 4, "flags");
  if (fi.hasQuant)
    FZ_REQUIRE(isfinite(fi.origin[0]) && isfinite(fi.origin[1]) && isfinite(fi.origin[2]) && isfinite(fi.step) &&
                   fi.step > 0,
               "quantization");
  /* only the header's bytes matter: an exact-size copy parses the same */
  uint8_t *h = malloc(fi.headerSize);
  FZ_REQUIRE(h != NULL, "malloc");
  memcpy(h, data, fi.headerSize);
  sl_frameInfo fj;
  FZ_REQUIRE(sl_getFrameInfo(&fj, h, fi.headerSize) == SL_OK && fzf_same(&fi, &fj),
             "exact-size header parses differently");
  /* every proper prefix needs more input (exact-size buffers: ASan sees any over-read) */
  for (size_t len = 0; len < fi.headerSize; len++) {
    uint8_t *p = malloc(len ? len : 1);
    FZ_REQUIRE(p != NULL, "malloc");
    memcpy(p, data, len);
    int r = sl_getFrameInfo(&fj, p, len);
    free(p);
    FZ_REQUIRE(r == SL_AGAIN, "prefix %zu of a %zu-byte header: %s", len, fi.headerSize, sl_errorName(r));
  }
  free(h);
  return 0;
}
