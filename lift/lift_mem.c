/* lift_mem.c -- zeroed allocation and the block pool shared by the library's modules (lift.h, "Memory"). */
#include <stdlib.h>
#include <string.h>

#include "lift.h"

/* Bytes of n elements of `size`, one more (malloc(0) may be NULL); 0 on overflow. */
static size_t pool_bytes(size_t n, size_t size) {
  if (size && n > (SIZE_MAX - 1) / size) return 0;
  return n * size + 1;
}

/* Adds an entry for a block malloc just returned; 0 if the table cannot grow. An entry of a block handed over
 * (still out) whose owner has freed it may carry the same address: it is that block's entry now. */
static int pool_add(lift_Pool *pool, void *p, size_t bytes, unsigned out) {
  for (size_t i = 0; i < pool->count; i++)
    if (pool->blk[i].p == p) {
      pool->blk[i] = (struct lift_PoolBlock){p, bytes, pool->gen, out};
      return 1;
    }
  if (pool->count == pool->cap) {
    const size_t cap = pool->cap ? 2 * pool->cap : 64;
    struct lift_PoolBlock *b = realloc(pool->blk, cap * sizeof *b);
    if (!b) return 0;
    pool->blk = b;
    pool->cap = cap;
  }
  pool->blk[pool->count++] = (struct lift_PoolBlock){p, bytes, pool->gen, out};
  return 1;
}

/* A block stays in the table while it is out, with its true size: one taken for a smaller request keeps its
 * capacity when it comes back. */
void *lift_poolAlloc(lift_Pool *pool, size_t n, size_t size) {
  const size_t bytes = pool_bytes(n, size);
  if (!bytes) return NULL;
  if (!pool || bytes < LIFT_POOL_MIN) return malloc(bytes);
  size_t best = pool->count;
  for (size_t i = 0; i < pool->count; i++) {
    const struct lift_PoolBlock *b = &pool->blk[i];
    if (!b->out && b->bytes >= bytes && b->bytes / 2 <= bytes && (best == pool->count || b->bytes < pool->blk[best].bytes))
      best = i;
  }
  pool->active = 1;
  if (best < pool->count) {
    pool->blk[best].out = 1;
    return pool->blk[best].p;
  }
  void *p = malloc(bytes);
  if (p) (void)pool_add(pool, p, bytes, 1); /* if untracked, its release frees it (not found) */
  return p;
}

void *lift_poolAllocZero(lift_Pool *pool, size_t n, size_t size) {
  void *p = lift_poolAlloc(pool, n, size);
  if (p) memset(p, 0, n * size);
  return p;
}

void *lift_allocZero(size_t n, size_t size) { return lift_poolAllocZero(NULL, n, size); }

void lift_poolRelease(lift_Pool *pool, void *p, size_t n, size_t size) {
  if (!p) return;
  if (pool && pool_bytes(n, size) >= LIFT_POOL_MIN)
    for (size_t i = 0; i < pool->count; i++)
      if (pool->blk[i].p == p && pool->blk[i].out) {
        pool->active = 1;
        pool->blk[i].out = 0;
        pool->blk[i].gen = pool->gen;
        return;
      }
  free(p);
}

void lift_poolTrim(lift_Pool *pool) {
  if (!pool || !pool->active) return;
  size_t k = 0;
  for (size_t i = 0; i < pool->count; i++) {
    if (pool->blk[i].out) continue; /* handed over: the new owner frees it */
    if (pool->blk[i].gen == pool->gen) pool->blk[k++] = pool->blk[i];
    else free(pool->blk[i].p);
  }
  pool->count = k;
  pool->gen++;
  pool->active = 0;
}

void lift_poolFree(lift_Pool *pool) {
  if (!pool) return;
  for (size_t i = 0; i < pool->count; i++)
    if (!pool->blk[i].out) free(pool->blk[i].p);
  free(pool->blk);
  memset(pool, 0, sizeof *pool);
}
