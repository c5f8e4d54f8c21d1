/* fuzz_util.h -- shared by the fuzz targets (tests/fuzz/fuzz_*.c), static functions only.
 * FZ_REQUIRE aborts with a message: a fuzz target's way to report a broken property (libFuzzer and the
 * replay driver both treat an abort as a finding). Under AddressSanitizer, an allocation hook records the
 * largest single allocation made between fz_allocBegin and fz_allocEnd, so a target can check that no
 * input makes the library allocate more than its limits allow. */
#ifndef FUZZ_UTIL_H
#define FUZZ_UTIL_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sl_internal.h"

/* The decoder's one fixed-size allocation: its coefficient models (about 430 KB), the same for any input. */
#define FZ_DECODER_TABLES sizeof(sl_CoefModels)

#define FZ_REQUIRE(cond, ...) do { \
    if (!(cond)) { fprintf(stderr, "%s:%d: property failed: %s: ", __FILE__, __LINE__, #cond); \
                   fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); abort(); } \
  } while (0)

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FZ_HAVE_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) && !defined(FZ_HAVE_ASAN)
#define FZ_HAVE_ASAN 1
#endif

/* The hook state is process-wide by nature (the allocator is); fuzz targets run one input at a time. */
static size_t fz_allocMax;
static int fz_allocOn;

#ifdef FZ_HAVE_ASAN
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void *, size_t),
                                              void (*free_hook)(const volatile void *));
static inline void fz_mallocHook(const volatile void *p, size_t size) {
  (void)p;
  if (fz_allocOn && size > fz_allocMax) fz_allocMax = size;
}
static inline void fz_freeHook(const volatile void *p) { (void)p; }
#endif

/* Start recording; returns 1 if allocations can be observed in this build. */
static inline int fz_allocBegin(void) {
#ifdef FZ_HAVE_ASAN
  static int installed;
  if (!installed) installed = 1, __sanitizer_install_malloc_and_free_hooks(fz_mallocHook, fz_freeHook);
  fz_allocMax = 0;
  fz_allocOn = 1;
  return 1;
#else
  return 0;
#endif
}
static inline size_t fz_allocEnd(void) {
  fz_allocOn = 0;
  return fz_allocMax;
}

/* ---- order-independent mesh comparison ------------------------------------------------------------------
 * Two meshes equal up to a vertex and face permutation (faces as oriented cycles) have equal sorted lists of
 * vertex positions and equal sorted lists of face keys, where a face key hashes the face's cycle of corner
 * positions from its lexicographically smallest rotation. Exact for distinct positions; with repeated
 * positions it is still a necessary condition, so a mismatch is always a real difference. */
static inline uint64_t fz_mix(uint64_t h, uint64_t v) {
  h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  return h * 0xff51afd7ed558ccdULL;
}
static inline int fz_cmp64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}
/* Compare rotations r and s of a face's corner positions (deg corners starting at idx). */
static inline int fz_cmpRot(const int32_t *pos, const uint32_t *idx, uint32_t deg, uint32_t r, uint32_t s) {
  for (uint32_t t = 0; t < deg; t++) {
    int c = memcmp(pos + 3 * (size_t)idx[(r + t) % deg], pos + 3 * (size_t)idx[(s + t) % deg], 12);
    if (c) return c;
  }
  return 0;
}
static inline uint64_t *fz_faceKeys(const int32_t *pos, uint32_t nf, const uint32_t *fs, const uint32_t *fx) {
  uint64_t *k = malloc((size_t)nf * 8 + 8);
  if (!k) abort();
  for (uint32_t j = 0; j < nf; j++) {
    const uint32_t *idx = fx + fs[j];
    uint32_t deg = fs[j + 1] - fs[j], best = 0;
    for (uint32_t r = 1; r < deg; r++)
      if (fz_cmpRot(pos, idx, deg, r, best) < 0) best = r;
    uint64_t h = deg;
    for (uint32_t t = 0; t < deg; t++)
      for (int c = 0; c < 3; c++) h = fz_mix(h, (uint32_t)pos[3 * (size_t)idx[(best + t) % deg] + c]);
    k[j] = h;
  }
  qsort(k, nf, 8, fz_cmp64);
  return k;
}
static inline uint64_t *fz_vertKeys(const int32_t *pos, uint32_t nv) {
  uint64_t *k = malloc((size_t)nv * 8 + 8);
  if (!k) abort();
  for (uint32_t i = 0; i < nv; i++) {
    uint64_t h = 7;
    for (int c = 0; c < 3; c++) h = fz_mix(h, (uint32_t)pos[3 * (size_t)i + c]);
    k[i] = h;
  }
  qsort(k, nv, 8, fz_cmp64);
  return k;
}
static inline int fz_sameUpToOrder(uint32_t nva, const int32_t *pa, uint32_t nfa, const uint32_t *fsa, const uint32_t *fxa,
                            uint32_t nvb, const int32_t *pb, uint32_t nfb, const uint32_t *fsb, const uint32_t *fxb) {
  if (nva != nvb || nfa != nfb) return 0;
  uint64_t *a = fz_vertKeys(pa, nva), *b = fz_vertKeys(pb, nvb);
  int ok = !memcmp(a, b, 8 * (size_t)nva);
  free(a);
  free(b);
  a = fz_faceKeys(pa, nfa, fsa, fxa);
  b = fz_faceKeys(pb, nfb, fsb, fxb);
  ok = ok && !memcmp(a, b, 8 * (size_t)nfa);
  free(a);
  free(b);
  return ok;
}

/* CRC-32 (ISO-HDLC), bitwise: independent of the codec's table. */
static inline uint32_t fz_crc32(const uint8_t *p, size_t n) {
  uint32_t c = 0xffffffffu;
  for (size_t i = 0; i < n; i++) {
    c ^= p[i];
    for (int b = 0; b < 8; b++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1)));
  }
  return c ^ 0xffffffffu;
}
static inline void fz_put32(uint8_t *p, uint32_t v) {
  for (int b = 0; b < 4; b++) p[b] = (uint8_t)(v >> (8 * b));
}
/* Lenient LEB128 (<= 5 bytes); returns bytes used or 0 if it runs past n. */
static inline size_t fz_varint(const uint8_t *p, size_t n, uint32_t *v) {
  uint32_t x = 0;
  for (size_t i = 0; i < 5 && i < n; i++) {
    x |= (uint32_t)(p[i] & 0x7f) << (7 * i);
    if (!(p[i] & 0x80)) {
      *v = x;
      return i + 1;
    }
  }
  return 0;
}
/* Rewrite the header CRC and every complete block's CRC of a (mutated) stream so that mutations reach the
 * parsers behind the CRC checks (FORMAT.md#header, #blocks). Best effort: stops where the layout breaks. */
static inline void fz_fixCrcs(uint8_t *s, size_t n) {
  if (n < 8) return;
  uint32_t levels = s[7], v;
  if (levels > 12) return;
  size_t at = 8 + levels;
  for (uint32_t k = 0; k < 3 * (levels + 1); k++) {
    if (at > n) return;
    size_t r = fz_varint(s + at, n - at, &v);
    if (!r) return;
    at += r;
  }
  if (s[5] & 1) at += 32;
  if (at > n || n - at < 4) return;
  fz_put32(s + at, fz_crc32(s, at));
  at += 4;
  while (at < n) {
    size_t r = fz_varint(s + at, n - at, &v);
    if (!r || n - at - r < 5 || n - at - r - 5 < v) return;
    uint8_t *b = s + at + r;
    fz_put32(b + 1 + v, fz_crc32(b, (size_t)v + 1));
    at += r + 1 + (size_t)v + 4;
  }
}

/* Faces in CSR form are well formed: starts increase from 0 by 3..64 and every index is < nv. */
static inline int fz_facesOk(uint32_t nv, uint32_t nf, const uint32_t *fs, const uint32_t *fx) {
  if (fs[0] != 0) return 0;
  for (uint32_t j = 0; j < nf; j++) {
    if (fs[j + 1] < fs[j] + 3 || fs[j + 1] > fs[j] + 64) return 0;
    for (uint32_t k = fs[j]; k < fs[j + 1]; k++)
      if (fx[k] >= nv) return 0;
  }
  return 1;
}

#endif
