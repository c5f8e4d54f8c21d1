/* fuzz_decode.c -- libFuzzer target: the one-shot and the progressive decoder on arbitrary bytes.
 * Input: byte 0: bit 7 set = rewrite the stream's CRCs to be valid (so mutations get past them); bit 6 set =
 * replace every level block by a raw block of extreme coefficients (within the +-2^30 the format allows)
 * made from its bytes, to stress the synthesis arithmetic; bits 0-5 pick sl_dParams.maxVertices (0: 2^20,
 * 1..31: that many, 32..63: (b - 31) * 1024; the default 2^26 would let a valid 200-byte stream ask for
 * gigabytes, by design, beyond -malloc_limit_mb); byte 1 picks where the progressive decoder's input is
 * split in two feeds; the rest is the stream.
 * Properties: no crash, leak, UB or hang; no single allocation beyond 64 * min(maxVertices, the larger of the
 * header's V_L and C_0) (+ the input size and the fixed model table);
 * one-shot and progressive decoding agree on success; a decoded mesh is well formed, within the limit,
 * matches its frame info, and the progressive decoder yields levels 0..L in order ending in the same mesh;
 * a decoded mesh re-encodes (keep-order) and decodes back to identical arrays; the progressive context, reused
 * for a one-shot decode (sl_decompressDCtx, into caller arrays), gives the one-shot result. */
#include <stdint.h>
#include <string.h>
#include "fuzz_util.h"
#include "sublift.h"

static int fzd_isError(int rc) { return rc >= SL_ERR_INVALID_MESH && rc <= SL_ERR_PARAM; }

/* Allocation bound: the decoder's tables are O(maxVertices) but for the fixed-size models; the frame buffer is
 * at most twice the input. */
static size_t fzd_allocBound(uint64_t maxV, size_t n) { return (size_t)(64 * maxV) + 2 * n + 65536 + FZ_DECODER_TABLES; }

static void fzd_reencode(const sl_Mesh *m) {
  for (size_t i = 0; i < 3 * (size_t)m->vertexCount; i++)
    if (m->pos[i] > SL_MAX_COORD || m->pos[i] < -SL_MAX_COORD) return;
  sl_cParams p;
  sl_defaultCParams(&p);
  p.keepOrder = 1;
  void *buf = NULL;
  size_t n = 0;
  char why[256] = "";
  int rc = sl_compressAlloc(&buf, &n, m, &p, NULL, why, sizeof why);
  /* a decoded mesh always has subdivision connectivity, but hostile coefficients may leave the range */
  FZ_REQUIRE(rc == SL_OK || rc == SL_ERR_RANGE, "re-encode: %s (%s)", sl_errorName(rc), why);
  if (rc == SL_OK) {
    FZ_REQUIRE(n <= sl_compressBound(m), "re-encode: %zu bytes > bound %zu", n, sl_compressBound(m));
    sl_Mesh d;
    rc = sl_decompress(&d, buf, n, NULL);
    FZ_REQUIRE(rc == SL_OK, "re-decode: %s", sl_errorName(rc));
    FZ_REQUIRE(d.vertexCount == m->vertexCount && d.faceCount == m->faceCount &&
                   !memcmp(d.pos, m->pos, 12 * (size_t)m->vertexCount) &&
                   !memcmp(d.faceStart, m->faceStart, 4 * ((size_t)m->faceCount + 1)) &&
                   !memcmp(d.faceIndex, m->faceIndex, 4 * (size_t)m->faceStart[m->faceCount]),
               "re-encoded mesh differs (%u vertices)", m->vertexCount);
    sl_freeMesh(&d);
  }
  free(buf);
}

/* Drain the progressive decoder; checks the order of levels. Returns SL_AGAIN, SL_DONE or an error. */
static int fzd_drain(sl_DCtx *d, int *next, const sl_Mesh *ref, int refKeepOrder, const sl_frameInfo *fi) {
  sl_Level lv;
  int rc;
  while ((rc = sl_nextLevel(d, &lv)) == SL_OK) {
    FZ_REQUIRE(lv.level == *next && lv.levels == (int)fi->levels, "level %d (expected %d of %u)", lv.level, *next,
               fi->levels);
    FZ_REQUIRE(lv.vertexCount == fi->vertexCount[lv.level] && lv.faceCount == fi->faceCount[lv.level],
               "level %d counts", lv.level);
    FZ_REQUIRE(fz_facesOk(lv.vertexCount, lv.faceCount, lv.faceStart, lv.faceIndex), "level %d faces", lv.level);
    FZ_REQUIRE(lv.preview && (lv.level == lv.levels) == (lv.pos != NULL), "level %d pointers", lv.level);
    if (ref && lv.level == lv.levels) {
      if (!refKeepOrder)
        FZ_REQUIRE(!memcmp(lv.pos, ref->pos, 12 * (size_t)lv.vertexCount) &&
                       !memcmp(lv.faceStart, ref->faceStart, 4 * ((size_t)lv.faceCount + 1)) &&
                       !memcmp(lv.faceIndex, ref->faceIndex, 4 * (size_t)lv.faceStart[lv.faceCount]),
                   "progressive and one-shot meshes differ");
      else
        FZ_REQUIRE(fz_sameUpToOrder(lv.vertexCount, lv.pos, lv.faceCount, lv.faceStart, lv.faceIndex,
                                    ref->vertexCount, ref->pos, ref->faceCount, ref->faceStart, ref->faceIndex),
                   "progressive and one-shot (keep-order) meshes differ");
    }
    (*next)++;
  }
  return rc;
}

/* The stream with each Level_Block replaced by a raw one: coefficient i of level j is made from payload bytes
 * 4i..4i+3 of the original block (cyclically) and mapped into [-2^30, 2^30]. NULL if the layout does not parse
 * or a level is too large. The result has an exact-size allocation. */
static uint8_t *fzd_rawify(const uint8_t *s, size_t n, size_t *outN) {
  if (n < 8 || s[7] > 12) return NULL;
  uint32_t L = s[7], cnt[3 * 13], v;
  size_t at = 8 + L;
  for (uint32_t k = 0; k < 3 * (L + 1); k++) {
    size_t r = at < n ? fz_varint(s + at, n - at, &cnt[k]) : 0;
    if (!r) return NULL;
    at += r;
  }
  if (s[5] & 1) at += 32;
  at += 4; /* header CRC */
  size_t total = at;
  size_t blk[14][2]; /* payload offset, length of blocks 0..L as found */
  for (uint32_t k = 0; k <= L; k++) {
    size_t r = at < n ? fz_varint(s + at, n - at, &v) : 0;
    if (!r || n - at - r < 5 || n - at - r - 5 < v) return NULL;
    blk[k][0] = at + r + 1;
    blk[k][1] = v;
    if (k > 0) {
      if (cnt[3 * k] <= cnt[3 * (k - 1)] || cnt[3 * k] - cnt[3 * (k - 1)] > 50000) return NULL;
      total += 5 + 1 + 12 * (size_t)(cnt[3 * k] - cnt[3 * (k - 1)]) + 4;
    } else {
      total += r + 1 + v + 4;
    }
    at += r + 1 + v + 4;
  }
  total += n - at; /* order block and anything after */
  uint8_t *o = malloc(total), *w = o;
  FZ_REQUIRE(o != NULL, "malloc");
  memcpy(w, s, blk[0][0] + blk[0][1] + 4); /* header and base block as they are */
  w += blk[0][0] + blk[0][1] + 4;
  for (uint32_t k = 1; k <= L; k++) {
    uint32_t len = 12 * (cnt[3 * k] - cnt[3 * (k - 1)]);
    uint32_t x = len;
    while (x >= 0x80) *w++ = (uint8_t)(x | 0x80), x >>= 7;
    *w++ = (uint8_t)x;
    uint8_t *mode = w;
    *w++ = 1;
    const uint8_t *src = s + blk[k][0];
    size_t sn = blk[k][1];
    for (uint32_t i = 0; i < len / 4; i++) {
      uint32_t u = 0;
      for (int b = 0; b < 4 && sn; b++) u = u << 8 | src[(4 * (size_t)i + (size_t)b) % sn];
      int64_t c = (int64_t)(u % ((1u << 31) + 1)) - (1 << 30);
      fz_put32(w, (uint32_t)(int32_t)c);
      w += 4;
    }
    fz_put32(w, fz_crc32(mode, (size_t)len + 1));
    w += 4;
  }
  memcpy(w, s + at, n - at);
  w += n - at;
  *outN = (size_t)(w - o);
  uint8_t *e = malloc(*outN ? *outN : 1); /* exact size: ASan sees any read past the end */
  FZ_REQUIRE(e != NULL, "malloc");
  memcpy(e, o, *outN);
  free(o);
  return e;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 2) return 0;
  sl_dParams dp;
  sl_defaultDParams(&dp);
  int lim = data[0] & 63;
  dp.maxVertices = !lim ? (uint64_t)1 << 20 : lim < 32 ? (uint64_t)lim : (uint64_t)(lim - 31) * 1024;
  size_t n = size - 2;
  uint8_t *s = (data[0] & 64) ? fzd_rawify(data + 2, n, &n) : NULL;
  if (!s) {
    n = size - 2;
    s = malloc(n ? n : 1); /* exact size */
    FZ_REQUIRE(s != NULL, "malloc");
    memcpy(s, data + 2, n);
  }
  if (data[0] & 128) fz_fixCrcs(s, n);
  size_t split = n * data[1] / 256;

  /* what the header promises bounds the allocations, below the limit: the finest level, and the base's corners
   * (a base of few vertices may have many faces: up to about V_0^2 corners), which are read before the hierarchy
   * is built; a base whose hierarchy disagrees with the header's counts is refused before that hierarchy is built */
  sl_frameInfo fi;
  int rf = sl_getFrameInfo(&fi, s, n);
  uint64_t promised = 0;
  if (rf == SL_OK) {
    promised = fi.vertexCount[fi.levels] > fi.cornerCount[0] ? fi.vertexCount[fi.levels] : fi.cornerCount[0];
    if (promised > dp.maxVertices) promised = dp.maxVertices;
  }
  int watch = fz_allocBegin();
  sl_Mesh m;
  int rc1 = sl_decompress(&m, s, n, &dp);
  size_t peak = fz_allocEnd();
  if (watch)
    FZ_REQUIRE(peak <= fzd_allocBound(promised, n), "one-shot allocated %zu bytes (header V_L %llu, maxVertices %llu)",
               peak, (unsigned long long)promised, (unsigned long long)dp.maxVertices);
  FZ_REQUIRE(rc1 == SL_OK || fzd_isError(rc1), "one-shot returned %d", rc1);
  if (rc1 == SL_OK) {
    FZ_REQUIRE(rf == SL_OK, "frame info %s on a decodable stream", sl_errorName(rf));
    FZ_REQUIRE(m.vertexCount <= dp.maxVertices, "%u vertices > limit", m.vertexCount);
    FZ_REQUIRE(m.vertexCount == fi.vertexCount[fi.levels] && m.faceCount == fi.faceCount[fi.levels] &&
                   m.faceStart[m.faceCount] == fi.cornerCount[fi.levels],
               "mesh counts differ from the header");
    FZ_REQUIRE(fz_facesOk(m.vertexCount, m.faceCount, m.faceStart, m.faceIndex), "decoded faces malformed");
    FZ_REQUIRE(m.hasQuant == fi.hasQuant, "quantization flag");
  }

  watch = fz_allocBegin();
  sl_DCtx *d = sl_createDCtx(&dp);
  FZ_REQUIRE(d != NULL, "context");
  int next = 0;
  const sl_Mesh *ref = rc1 == SL_OK ? &m : NULL;
  int rc = sl_feed(d, s, split);
  if (rc >= 0) rc = fzd_drain(d, &next, ref, fi.keepOrder, &fi);
  if (rc >= 0) rc = sl_feed(d, s + split, n - split);
  if (rc >= 0) rc = fzd_drain(d, &next, ref, fi.keepOrder, &fi);
  if (rc >= 0) {
    FZ_REQUIRE(rc == SL_AGAIN || rc == SL_DONE, "nextLevel returned %d", rc);
    rc = sl_endOfInput(d);
  }
  peak = fz_allocEnd();
  if (watch)
    FZ_REQUIRE(peak <= fzd_allocBound(promised, n), "progressive allocated %zu bytes", peak);
  /* the same context once more, one shot (sl_decompressDCtx resets it, keeping its arrays): the one-shot result,
   * into caller arrays of exactly the header's sizes when it parses */
  sl_Buffers dst = {NULL, 0, NULL, 0, NULL, 0};
  if (rf == SL_OK && fi.vertexCount[fi.levels] <= dp.maxVertices && fi.faceCount[fi.levels] <= 4 * dp.maxVertices &&
      fi.cornerCount[fi.levels] <= 8 * dp.maxVertices + 64) { /* what the decoder's limit lets through */
    dst = sl_buffersFor(&fi);
    dst.pos = malloc(dst.posCap * sizeof *dst.pos);
    dst.faceStart = malloc(dst.faceStartCap * sizeof *dst.faceStart);
    dst.faceIndex = malloc(dst.faceIndexCap * sizeof *dst.faceIndex);
    FZ_REQUIRE(dst.pos && dst.faceStart && dst.faceIndex, "malloc");
  }
  sl_Mesh mr;
  const int rcR = sl_decompressDCtx(d, &mr, dst.pos ? &dst : NULL, s, n);
  FZ_REQUIRE(rcR == rc1, "one shot %s, but %s with a reused context", sl_errorName(rc1), sl_errorName(rcR));
  if (rcR == SL_OK)
    FZ_REQUIRE(mr.vertexCount == m.vertexCount && mr.faceCount == m.faceCount &&
                   !memcmp(mr.pos, m.pos, 12 * (size_t)m.vertexCount) &&
                   !memcmp(mr.faceStart, m.faceStart, 4 * ((size_t)m.faceCount + 1)) &&
                   !memcmp(mr.faceIndex, m.faceIndex, 4 * (size_t)m.faceStart[m.faceCount]),
               "a reused context decodes a different mesh");
  if (!dst.pos) sl_freeMesh(&mr);
  free(dst.pos);
  free(dst.faceStart);
  free(dst.faceIndex);
  sl_freeDCtx(d);
  FZ_REQUIRE(rc == SL_OK || fzd_isError(rc), "progressive returned %d", rc);
  FZ_REQUIRE((rc == SL_OK) == (rc1 == SL_OK), "one-shot %s but progressive %s (split %zu of %zu)",
             sl_errorName(rc1), sl_errorName(rc), split, n);
  if (rc1 == SL_OK) {
    FZ_REQUIRE(next == (int)fi.levels + 1, "progressive gave %d levels of %u", next, fi.levels + 1);
    if (m.vertexCount <= 20000) fzd_reencode(&m);
    sl_freeMesh(&m);
  }
  free(s);
  return 0;
}
