/* b_entropy.c -- range coder throughput (Msymbols/s, MB/s) and the bit-model adaptation study that chose
 * ent_Bit's scheme (count-based 1/(n+2) start, final shift ENT_RATE, 16-bit state).
 * Usage: b_entropy [-q]   (-q: throughput only) */
#define _GNU_SOURCE
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_util.h"
#include "ent.h"

static uint64_t rnd(uint64_t *s) { /* splitmix64 */
  uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
static double unif(uint64_t *s) { return (double)(rnd(s) >> 11) * (1.0 / 9007199254740992.0); }

/* ---- adaptation study: ideal code length (sum of -log2 p at 16-bit coding precision) per model variant ---- */
typedef struct {
  const char *name;
  int stateBits; /* precision of the stored probability (coding always uses its top 16 bits) */
  int shift;     /* final rate 2^-shift */
  int shift2;    /* non-zero: two-rate mix, p = (p_shift + p_shift2) / 2 */
  int counted;   /* 1/(n+2) start until the final rate is reached */
} bv_Variant;

typedef struct { uint64_t p, q; uint32_t n; } bv_State;

static uint64_t bvUpdate(uint64_t p, int stateBits, uint32_t n, int shift, int counted, int bit) {
  uint64_t one = (uint64_t)1 << stateBits;
  uint32_t m = 65536u >> shift;
  if (counted && 65536u / (n + 2) > m) m = 65536u / (n + 2);
  if (bit) p -= (p * m) >> 16;
  else p += ((one - p) * m) >> 16;
  return p < 1 ? 1 : p > one - 1 ? one - 1 : p;
}

static double bvCost(const bv_Variant *v, bv_State *st, int bit) {
  uint64_t pc = v->shift2 ? (st->p + st->q) >> 1 : st->p;
  uint64_t p16 = pc >> (v->stateBits - 16);
  p16 = p16 < 1 ? 1 : p16 > 65535 ? 65535 : p16;
  double c = -log2(bit ? 1 - (double)p16 / 65536 : (double)p16 / 65536);
  st->p = bvUpdate(st->p, v->stateBits, st->n, v->shift, v->counted, bit);
  if (v->shift2) st->q = bvUpdate(st->q, v->stateBits, st->n, v->shift2, v->counted, bit);
  st->n += st->n < 1000000;
  return c;
}

static void bvInit(const bv_Variant *v, bv_State *st) {
  st->p = st->q = (uint64_t)1 << (v->stateBits - 1);
  st->n = 0;
}

enum { BV_STAT, BV_SHORT, BV_SWITCH, BV_DRIFT };
typedef struct { const char *name; int kind; double param; } bv_Source;

/* Cost in bits of variant v (or the real coder when v is NULL: bytes * 8) on a source; *ref gets the entropy
 * reference (empirical order-0 entropy for stationary sources, the cost under the true p otherwise). */
static double bvRun(const bv_Variant *v, const bv_Source *src, double *ref) {
  uint64_t s = 1234;
  double cost = 0, oracle = 0;
  size_t n = 0, ones = 0;
  size_t cap = 1 << 22;
  uint8_t *buf = v ? NULL : malloc(cap);
  ent_Enc e;
  ent_encInit(&e, buf, cap);
  int nseq = src->kind == BV_SHORT ? 20000 : 1;
  int len = src->kind == BV_SHORT ? (int)src->param : 1000000;
  double logit = -2;
  for (int q = 0; q < nseq; q++) {
    bv_State st = {0, 0, 0};
    ent_Bit b = ENT_BIT_INIT;
    if (v) bvInit(v, &st);
    double p = src->kind == BV_STAT ? src->param : exp(log(1e-3) * unif(&s));
    for (int t = 0; t < len; t++) {
      if (src->kind == BV_SWITCH && t % (int)src->param == 0) p = exp(log(1e-3) * unif(&s));
      if (src->kind == BV_DRIFT) {
        logit += (unif(&s) - 0.5) * src->param;
        logit = logit < -7 ? -7 : logit > 0 ? 0 : logit;
        p = 1 / (1 + exp(-logit));
      }
      int bit = unif(&s) < p;
      ones += bit;
      n++;
      oracle -= log2(bit ? p : 1 - p);
      if (v) cost += bvCost(v, &st, bit);
      else ent_encBit(&e, &b, bit);
    }
  }
  if (!v) {
    size_t size;
    ent_encFinish(&e, &size);
    cost = 8.0 * (double)size;
    free(buf);
  }
  double pe = (double)ones / (double)n;
  double H = ones == 0 || ones == n ? 0 : -(double)n * (pe * log2(pe) + (1 - pe) * log2(1 - pe));
  *ref = src->kind == BV_STAT ? H : oracle;
  return cost;
}

static void adaptationStudy(void) {
  static const bv_Variant vs[] = {
    {"fix16 s5", 16, 5, 0, 0},  {"cnt16 s4", 16, 4, 0, 1},  {"cnt16 s5", 16, 5, 0, 1}, {"cnt16 s6", 16, 6, 0, 1},
    {"cnt16 s7", 16, 7, 0, 1},  {"cnt28 s6", 28, 6, 0, 1},  {"cnt28 s7", 28, 7, 0, 1}, {"mix16 4+7", 16, 4, 7, 1},
    {"mix28 4+7", 28, 4, 7, 1}, {"mix28 5+8", 28, 5, 8, 1}};
  static const bv_Source src[] = {
    {"stationary p=1/65536", BV_STAT, 1.0 / 65536}, {"stationary p=1/4096", BV_STAT, 1.0 / 4096},
    {"stationary p=1/256", BV_STAT, 1.0 / 256},     {"stationary p=1/16", BV_STAT, 1.0 / 16},
    {"stationary p=0.3", BV_STAT, 0.3},             {"stationary p=0.5", BV_STAT, 0.5},
    {"short runs of 16", BV_SHORT, 16},             {"short runs of 64", BV_SHORT, 64},
    {"short runs of 512", BV_SHORT, 512},           {"p switches /256", BV_SWITCH, 256},
    {"p switches /4096", BV_SWITCH, 4096},          {"p drifts (logit walk)", BV_DRIFT, 0.05}};
  int nv = (int)(sizeof vs / sizeof vs[0]);
  printf("adaptation study: excess code length over the reference, %%\n"
         "  (stationary: vs empirical entropy; others: vs cost under the true p; 1M symbols per source;\n"
         "   fix = fixed shift from p=1/2, cnt = 1/(n+2) start then shift s, mix = mean of two rates;\n"
         "   16/28 = bits of model state; 'ent_Bit' = the library model through the real coder)\n");
  printf("%-22s", "source");
  for (int i = 0; i < nv; i++) printf(" %9s", vs[i].name);
  printf(" %9s\n", "ent_Bit");
  for (size_t k = 0; k < sizeof src / sizeof src[0]; k++) {
    printf("%-22s", src[k].name);
    double ref;
    for (int i = 0; i < nv; i++) {
      double c = bvRun(&vs[i], &src[k], &ref);
      printf(" %9.2f", 100 * (c / ref - 1));
    }
    double c = bvRun(NULL, &src[k], &ref);
    printf(" %9.2f\n", 100 * (c / ref - 1));
  }
}

/* ---- throughput ---- */
/* Best-of-N in thread CPU time: the figures stay meaningful when other jobs share the cores. */
static double cpuNow(void) {
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double bestCpuMs(int (*fn)(void *), void *ctx, int runs) {
  double best = 1e300;
  if (fn(ctx)) return -1;
  for (int i = 0; i < runs; i++) {
    double t0 = cpuNow();
    if (fn(ctx)) return -1;
    double dt = cpuNow() - t0;
    best = dt < best ? dt : best;
  }
  return best * 1e3;
}

typedef struct {
  int kind; /* 0: adaptive bits, 1: bypass 16-bit words, 2: signed ints with 8 contexts */
  size_t n;
  uint8_t *bits;
  uint32_t *words;
  int32_t *ints;
  uint8_t *buf;
  size_t cap, size;
  int bad;
} bt_Job;

static int btEncode(void *ctx) {
  bt_Job *j = ctx;
  ent_Enc e;
  ent_encInit(&e, j->buf, j->cap);
  if (j->kind == 0) {
    ent_Bit b[4] = {ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT};
    for (size_t i = 0; i < j->n; i++) ent_encBit(&e, &b[i & 3], j->bits[i]);
  } else if (j->kind == 1) {
    for (size_t i = 0; i < j->n; i++) ent_encBypass(&e, j->words[i], 16);
  } else {
    ent_IntModel m[8];
    memset(m, 0, sizeof m);
    for (size_t i = 0; i < j->n; i++) ent_encSInt(&e, &m[i & 7], j->ints[i]);
  }
  return ent_encFinish(&e, &j->size) != ENT_OK;
}

static int btDecode(void *ctx) {
  bt_Job *j = ctx;
  ent_Dec d;
  int bad = 0;
  ent_decInit(&d, j->buf, j->size);
  if (j->kind == 0) {
    ent_Bit b[4] = {ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT};
    for (size_t i = 0; i < j->n; i++) bad += ent_decBit(&d, &b[i & 3]) != j->bits[i];
  } else if (j->kind == 1) {
    for (size_t i = 0; i < j->n; i++) bad += ent_decBypass(&d, 16) != j->words[i];
  } else {
    ent_IntModel m[8];
    memset(m, 0, sizeof m);
    for (size_t i = 0; i < j->n; i++) bad += ent_decSInt(&d, &m[i & 7]) != j->ints[i];
  }
  j->bad = bad;
  return bad != 0 || ent_decStatus(&d) != ENT_OK;
}

static void throughput(void) {
  enum { N = 4000000 };
  uint64_t s = 77;
  bt_Job j = {0};
  j.n = N;
  j.bits = malloc(N);
  j.words = malloc(N * sizeof *j.words);
  j.ints = malloc(N * sizeof *j.ints);
  j.cap = (size_t)N * 8;
  j.buf = malloc(j.cap);
  for (size_t i = 0; i < N; i++) {
    j.bits[i] = unif(&s) < ((i & 3) == 0 ? 0.5 : (i & 3) == 1 ? 0.1 : (i & 3) == 2 ? 0.02 : 0.3);
    j.words[i] = (uint32_t)rnd(&s) & 0xFFFF;
    double scale = (double)(1 << (i & 7)) * 0.5; /* context i&7 sees Laplacian values of scale 0.5 .. 64 */
    double m = floor(-log(1 - unif(&s)) * scale);
    j.ints[i] = (int32_t)((rnd(&s) & 1) ? -m : m);
  }
  static const char *names[] = {"adaptive bits (4 ctx)", "bypass 16-bit words", "signed ints (8 ctx)"};
  static const double symBytes[] = {0.125, 2, 4}; /* raw input bytes per symbol */
  printf("throughput, best of 7 (thread CPU time), %d symbols each\n", N);
  printf("%-22s %10s %8s %9s %9s %9s %9s %9s\n", "case", "bytes", "bits/sym", "enc Ms/s", "dec Ms/s",
         "enc MB/s", "dec MB/s", "dec cMB/s");
  for (int k = 0; k < 3; k++) {
    j.kind = k;
    double te = bestCpuMs(btEncode, &j, 7);
    double td = bestCpuMs(btDecode, &j, 7);
    if (te < 0 || td < 0) {
      printf("%-22s FAILED (round trip mismatch %d)\n", names[k], j.bad);
      continue;
    }
    double raw = symBytes[k] * N;
    printf("%-22s %10zu %8.3f %9.1f %9.1f %9.1f %9.1f %9.1f\n", names[k], j.size, 8.0 * (double)j.size / N,
           N / te / 1e3, N / td / 1e3, raw / te / 1e3, raw / td / 1e3, (double)j.size / td / 1e3);
  }
  printf("  (MB/s = raw input: 1 bit, 16 bits or an int32 per symbol; cMB/s = compressed bytes read)\n");
  free(j.bits);
  free(j.words);
  free(j.ints);
  free(j.buf);
}

int main(int argc, char **argv) {
  int quick = argc > 1 && !strcmp(argv[1], "-q");
  throughput();
  if (!quick) adaptationStudy();
  return 0;
}
