/* lift_mem.c -- zeroed allocation shared by the library's modules (lift.h, "Memory"). */
#include <stdlib.h>
#include <string.h>

#include "lift.h"

void *lift_allocZero(size_t n, size_t size) {
  if (size && n > (SIZE_MAX - 1) / size) return NULL;
  void *p = malloc(n * size + 1);
  if (p) memset(p, 0, n * size);
  return p;
}
