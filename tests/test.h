/* test.h -- minimal test harness: CHECK counts, TEST_MAIN prints "name: N passed, N failed". */
#ifndef TEST_H
#define TEST_H

#include <stdio.h>
#include <stdlib.h>

typedef struct { int passed, failed; } t_Counts;

#define CHECK(tc, cond) do { \
    if (cond) (tc)->passed++; \
    else { (tc)->failed++; fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); } \
  } while (0)

#define CHECKF(tc, cond, ...) do { \
    if (cond) (tc)->passed++; \
    else { (tc)->failed++; fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
           fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); } \
  } while (0)

/* Report and exit: the runner sums the last line of every test program. */
static inline int t_report(const char *name, const t_Counts *tc) {
  printf("%s: %d passed, %d failed\n", name, tc->passed, tc->failed);
  return tc->failed ? 1 : 0;
}

/* Deterministic PRNG for tests (splitmix64). */
static inline unsigned long long t_rand(unsigned long long *s) {
  unsigned long long z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

#endif
