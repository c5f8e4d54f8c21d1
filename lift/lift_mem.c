/* lift_mem.c -- allocation for the library's large arrays (lift.h, "Memory"). */
#define _DEFAULT_SOURCE /* madvise, posix_memalign */
#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "lift.h"

/* The size of a transparent huge page on x86-64 and arm64 (4 KB base pages). */
#define LIFT_HUGE ((size_t)2 << 20)

void *lift_alloc(size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= LIFT_HUGE) {
    void *p = NULL;
    if (posix_memalign(&p, LIFT_HUGE, bytes)) return NULL;
    (void)madvise(p, bytes, MADV_HUGEPAGE); /* advice: where it is not taken, the pages are just small */
    return p;
  }
#endif
  return malloc(bytes ? bytes : 1);
}

void *lift_allocZero(size_t n, size_t size) {
  if (size && n > (SIZE_MAX - 1) / size) return NULL;
  void *p = lift_alloc(n * size + 1);
  if (p) memset(p, 0, n * size);
  return p;
}
