/* t_entropy.c -- unit tests of the range coder, bit models and integer binarization (entropy/ent.h). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "ent.h"
#include "test.h"

static double unif(unsigned long long *s) { return (double)(t_rand(s) >> 11) * (1.0 / 9007199254740992.0); }

/* Empirical order-0 entropy in bits of n binary symbols with k ones. */
static double binEntropy(size_t n, size_t k) {
  if (k == 0 || k == n) return 0;
  double p = (double)k / (double)n;
  return -(double)n * (p * log2(p) + (1 - p) * log2(1 - p));
}

/* Shared state of a bit-sequence test: one adaptive model, the ideal cost of that model (sum of -log2 p). */
static size_t encodeBits(const uint8_t *bits, size_t n, uint8_t *buf, size_t cap, double *ideal, int *rc) {
  ent_Enc e;
  ent_Bit b = ENT_BIT_INIT;
  double cost = 0;
  ent_encInit(&e, buf, cap);
  for (size_t i = 0; i < n; i++) {
    double p0 = ent_bitP(&b) / 65536.0;
    cost -= log2(bits[i] ? 1 - p0 : p0);
    ent_encBit(&e, &b, bits[i]);
  }
  size_t predicted = ent_encSize(&e), size = 0;
  *rc = ent_encFinish(&e, &size);
  if (ideal) *ideal = cost;
  return predicted == size ? size : (size_t)-1;
}

/* Decodes n bits from an exact-size copy (so ASan sees any overread); counts mismatches. */
static size_t decodeBits(t_Counts *tc, const uint8_t *bits, size_t n, const uint8_t *stream, size_t size) {
  uint8_t *copy = malloc(size ? size : 1);
  memcpy(copy, stream, size);
  ent_Dec d;
  ent_Bit b = ENT_BIT_INIT;
  size_t bad = 0;
  ent_decInit(&d, copy, size);
  for (size_t i = 0; i < n; i++) bad += ent_decBit(&d, &b) != bits[i];
  CHECKF(tc, ent_decConsumed(&d) == size, "consumed %zu of %zu", ent_decConsumed(&d), size);
  CHECK(tc, ent_decStatus(&d) == ENT_OK);
  free(copy);
  return bad;
}

static void testRateTable(t_Counts *tc) {
  int ok = 1;
  for (int n = 0; n < (1 << ENT_RATE_MAX) - 1; n++) ok &= ent_k_rate[n] == 65536 / (n + 2);
  CHECK(tc, ok);
  for (int r = ENT_RATE_MIN; r <= ENT_RATE_MAX; r++) CHECK(tc, ent_k_rate[(1 << r) - 2] == 65536 >> r);
  ent_Bit z, a, c;
  memset(&z, 0, sizeof z);
  ent_bitInit(&a);
  CHECK(tc, memcmp(&z, &a, sizeof z) == 0); /* zeroed memory is a default model */
  CHECK(tc, ent_bitP(&a) == 32768);
  ent_bitInitRate(&c, 99); /* clamped to ENT_RATE_MAX */
  for (int i = 0; i < 1000; i++) ent_bitUpdate(&c, 0);
  CHECK(tc, c.n == (1 << ENT_RATE_MAX) - 2);
  ent_bitInitRate(&c, -3); /* clamped to ENT_RATE_MIN */
  for (int i = 0; i < 1000; i++) ent_bitUpdate(&c, 1);
  CHECK(tc, c.n == (1 << ENT_RATE_MIN) - 2);
}

/* Every probability, every rate step, both bits: p stays in [1, 65535]. */
static void testUpdateBounds(t_Counts *tc) {
  long bad = 0;
  for (uint32_t p = 1; p <= 65535; p++) {
    for (int n = 0; n < (1 << ENT_RATE_MAX) - 1; n++) {
      for (int bit = 0; bit < 2; bit++) {
        ent_Bit b;
        ent_bitInitRate(&b, ENT_RATE_MAX);
        b.px = (uint16_t)(p ^ 0x8000u);
        b.n = (uint8_t)n;
        ent_bitUpdate(&b, bit);
        uint32_t q = ent_bitP(&b);
        bad += q < ENT_P_MIN || q > ENT_P_MAX || (bit ? q > p : q < p);
      }
    }
  }
  CHECKF(tc, bad == 0, "%ld out-of-range or wrong-direction updates", bad);
  /* Saturation at each rate: long runs reach the extreme but not 0 or 65536, and the unlikely bit still codes. */
  for (int r = ENT_RATE_MIN; r <= ENT_RATE_MAX; r++) {
    ent_Bit b;
    ent_bitInitRate(&b, r);
    for (int i = 0; i < 100000; i++) ent_bitUpdate(&b, 0);
    CHECKF(tc, ent_bitP(&b) < 65536 && 65536 - ent_bitP(&b) < (1u << r), "rate %d: p %u", r, ent_bitP(&b));
    for (int i = 0; i < 100000; i++) ent_bitUpdate(&b, 1);
    CHECKF(tc, ent_bitP(&b) >= 1 && ent_bitP(&b) < (1u << r), "rate %d: p %u", r, ent_bitP(&b));
  }
}

/* Fixed probabilities at and beyond the extremes (out-of-range values are clamped), random and adversarial bits. */
static void testFixedExtremes(t_Counts *tc) {
  static const uint32_t ps[] = {0, 1, 2, 3, 255, 4096, 32768, 61440, 65280, 65533, 65534, 65535, 65536, 1u << 31};
  enum { N = 20000 };
  uint8_t *bits = malloc(N), *buf = malloc(4 * N + 64);
  unsigned long long s = 11;
  for (size_t k = 0; k < sizeof ps / sizeof ps[0]; k++) {
    for (int mode = 0; mode < 3; mode++) { /* 0: random with P(0) = p, 1: always the unlikely bit, 2: 50/50 */
      uint32_t pc = ps[k] < 1 ? 1 : ps[k] > 65535 ? 65535 : ps[k];
      double ideal = 0;
      for (int i = 0; i < N; i++) {
        double p0 = pc / 65536.0;
        bits[i] = mode == 0 ? unif(&s) >= p0 : mode == 1 ? (pc >= 32768) : (t_rand(&s) & 1);
        ideal -= log2(bits[i] ? 1 - p0 : p0);
      }
      ent_Enc e;
      ent_encInit(&e, buf, 4 * N + 64);
      for (int i = 0; i < N; i++) ent_encBitP(&e, ps[k], bits[i]);
      size_t size;
      CHECK(tc, ent_encFinish(&e, &size) == ENT_OK);
      /* Exact 64-bit bound: only the final flush (4 bytes) and rounding of floor(range * p) remain. */
      CHECKF(tc, size * 8.0 <= ideal * 1.0005 + 40, "p=%u mode %d: %zu bytes, ideal %.0f bits", ps[k], mode,
             size, ideal);
      ent_Dec d;
      ent_decInit(&d, buf, size);
      int bad = 0;
      for (int i = 0; i < N; i++) bad += ent_decBitP(&d, ps[k]) != bits[i];
      CHECKF(tc, bad == 0 && ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == size, "p=%u mode %d: %d bad",
             ps[k], mode, bad);
    }
  }
  free(bits);
  free(buf);
}

/* Stationary Bernoulli sources with the adaptive model, from p1 = 1/65536 to 1 - 1/65536. */
static void testAdaptiveSources(t_Counts *tc) {
  static const double p1s[] = {1.0 / 65536, 1.0 / 4096, 1.0 / 256, 1.0 / 16, 0.3, 0.5, 0.7, 15.0 / 16,
                               1 - 1.0 / 256, 1 - 1.0 / 65536};
  enum { N = 1000000 };
  uint8_t *bits = malloc(N), *buf = malloc(N / 4 + 1024);
  unsigned long long s = 5;
  for (size_t k = 0; k < sizeof p1s / sizeof p1s[0]; k++) {
    size_t ones = 0;
    for (int i = 0; i < N; i++) ones += bits[i] = unif(&s) < p1s[k];
    double H = binEntropy(N, ones), ideal;
    int rc;
    size_t size = encodeBits(bits, N, buf, N / 4 + 1024, &ideal, &rc);
    CHECK(tc, rc == ENT_OK && size != (size_t)-1);
    CHECKF(tc, decodeBits(tc, bits, N, buf, size) == 0, "p1=%g: mismatch", p1s[k]);
    /* The coder adds < 0.1% to the model's own ideal cost, plus the flush. */
    CHECKF(tc, size * 8.0 <= ideal * 1.001 + 40, "p1=%g: %zu bytes vs model cost %.0f bits", p1s[k], size, ideal);
    /* Against the empirical entropy: within 2% where the model's estimation noise (about 1/(2^(rate+2) ln 2)
     * bits per symbol) is small relative to H; for skewed sources, within the model's floor cost: the likely
     * symbol costs at least -log2(1 - 2^rate/65536) per occurrence once saturated. */
    double pmin = fmin(p1s[k], 1 - p1s[k]);
    double floorCost = N * -log2(1 - (double)(1 << ENT_RATE) / 65536) + (double)fmin(ones, N - ones) * 17;
    double bound = pmin >= 1.0 / 16 ? H * 1.02 + 64 : H * 1.15 + floorCost + 64;
    CHECKF(tc, size * 8.0 <= bound, "p1=%g: %zu bytes, entropy %.0f bits, bound %.0f", p1s[k], size, H, bound);
    printf("  p1=%-10.6g H=%10.0f bits  coded=%8zu bytes  (%+.2f%% vs H, %+.3f%% vs model)\n", p1s[k], H, size,
           100 * (size * 8.0 / H - 1), 100 * (size * 8.0 / ideal - 1));
  }
  free(bits);
  free(buf);
}

/* Long runs of one bit, then the other, then alternation. */
static void testLongRuns(t_Counts *tc) {
  enum { R = 2000000, N = 3 * R };
  uint8_t *bits = malloc(N), *buf = malloc(N / 8 + 1024);
  for (int i = 0; i < N; i++) bits[i] = i < R ? 0 : i < 2 * R ? 1 : (i & 1);
  int rc;
  size_t size = encodeBits(bits, 2 * R, buf, N / 8 + 1024, NULL, &rc);
  CHECK(tc, rc == ENT_OK);
  /* Saturated model: each run symbol costs at most -log2(1 - 2^rate/65536). */
  double runCost = 2.0 * R * -log2(1 - (double)(1 << ENT_RATE) / 65536);
  CHECKF(tc, size * 8.0 <= runCost + 200, "runs: %zu bytes, bound %.0f bits", size, runCost + 200);
  CHECK(tc, decodeBits(tc, bits, 2 * R, buf, size) == 0);
  size = encodeBits(bits, N, buf, N / 8 + 1024, NULL, &rc);
  CHECK(tc, rc == ENT_OK && decodeBits(tc, bits, N, buf, size) == 0);
  /* An all-zero run of 1M symbols followed by a single one: the one still decodes. */
  memset(bits, 0, 1000001);
  bits[1000000] = 1;
  size = encodeBits(bits, 1000001, buf, N / 8 + 1024, NULL, &rc);
  CHECK(tc, rc == ENT_OK && decodeBits(tc, bits, 1000001, buf, size) == 0);
  free(bits);
  free(buf);
}

/* Carry propagation: steer the coder's interval to straddle the carry point (2^32 in low's coordinates) for
 * thousands of bits, so the pending 0xFF run grows long, then resolve it with and without a carry. */
static void testCarryRuns(t_Counts *tc) {
  enum { SEG = 12, TRACK = 3000, NB = SEG * (TRACK + 2000) };
  uint8_t *bits = malloc(NB);
  size_t cap = NB / 4 + 64, n = 0;
  uint8_t *buf = malloc(cap);
  unsigned long long s = 47;
  const uint64_t X = (uint64_t)1 << 32;
  uint64_t maxPending = 0;
  ent_Enc e;
  ent_encInit(&e, buf, cap);
  for (int seg = 0; seg < SEG; seg++) {
    int tracked = 0;
    for (int i = 0; i < 2000 || tracked < TRACK; i++) {
      uint32_t bound = (uint32_t)(((uint64_t)e.range * 40000) >> 16); /* not dyadic */
      int straddle = e.low <= X && X < e.low + e.range;
      int bit;
      if (i >= 50 && straddle && tracked < TRACK) { /* keep the sub-interval holding X */
        bit = e.low + bound <= X;
        tracked++;
      } else if (tracked == TRACK && straddle) { /* resolve: above X (carry) on even segments */
        bit = (seg & 1) == 0;
        tracked++;
      } else {
        bit = (int)(t_rand(&s) & 1);
      }
      if (n < (size_t)NB) bits[n++] = (uint8_t)bit;
      else break;
      ent_encBitP(&e, 40000, bit);
      if (e.pending > maxPending) maxPending = e.pending;
    }
  }
  size_t size;
  CHECK(tc, ent_encFinish(&e, &size) == ENT_OK);
  size_t run00 = 0, runFF = 0, c00 = 0, cFF = 0;
  for (size_t i = 0; i < size; i++) {
    c00 = buf[i] == 0 ? c00 + 1 : 0;
    cFF = buf[i] == 0xFF ? cFF + 1 : 0;
    run00 = c00 > run00 ? c00 : run00;
    runFF = cFF > runFF ? cFF : runFF;
  }
  /* Tracking X halves the interval each bit: about TRACK / 8 pending bytes per segment. */
  printf("  carry test: longest pending run %llu bytes, 00 run %zu, FF run %zu\n", (unsigned long long)maxPending,
         run00, runFF);
  CHECKF(tc, maxPending >= TRACK / 10 && run00 >= TRACK / 10 && runFF >= TRACK / 10,
         "pending %llu, longest 00 run %zu, FF run %zu", (unsigned long long)maxPending, run00, runFF);
  ent_Dec d;
  ent_decInit(&d, buf, size);
  int bad = 0;
  for (size_t i = 0; i < n; i++) bad += ent_decBitP(&d, 40000) != bits[i];
  CHECKF(tc, bad == 0, "%d mismatches after carries", bad);
  CHECK(tc, ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == size);
  free(bits);
  free(buf);
}

/* Bypass bits of every width 0..32 mixed with adaptive bits. */
static void testBypassMixed(t_Counts *tc) {
  enum { N = 300000 };
  uint32_t *val = malloc(N * sizeof *val);
  uint8_t *nb = malloc(N), *bit = malloc(N);
  size_t cap = (size_t)N * 5 + 64;
  uint8_t *buf = malloc(cap);
  unsigned long long s = 17;
  double bypassBits = 0;
  size_t ones = 0;
  for (int i = 0; i < N; i++) {
    nb[i] = (uint8_t)(t_rand(&s) % 33);
    uint64_t r = t_rand(&s);
    val[i] = nb[i] == 32 ? (uint32_t)r : (uint32_t)(r & ((1ull << nb[i]) - 1));
    if (i % 97 == 0) val[i] = nb[i] == 32 ? 0xFFFFFFFFu : (uint32_t)((1ull << nb[i]) - 1); /* all ones */
    ones += bit[i] = unif(&s) < 0.1;
    bypassBits += nb[i];
  }
  ent_Enc e;
  ent_Bit bm[4] = {ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT};
  ent_encInit(&e, buf, cap);
  for (int i = 0; i < N; i++) {
    ent_encBit(&e, &bm[i & 3], bit[i]);
    ent_encBypass(&e, val[i] | (nb[i] < 32 ? ~0u << nb[i] : 0), nb[i]); /* bits above nbits are ignored */
  }
  size_t size;
  CHECK(tc, ent_encFinish(&e, &size) == ENT_OK);
  double adaptive = binEntropy(N, ones) * 1.05; /* 4 models sharing one stationary source */
  CHECKF(tc, size * 8.0 <= bypassBits * 1.001 + adaptive + 64, "%zu bytes for %.0f bypass + %.0f bits", size,
         bypassBits, adaptive);
  CHECK(tc, size * 8.0 >= bypassBits); /* bypass bits are incompressible */
  ent_Dec d;
  ent_Bit dm[4] = {ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT, ENT_BIT_INIT};
  ent_decInit(&d, buf, size);
  int bad = 0;
  for (int i = 0; i < N; i++) {
    bad += ent_decBit(&d, &dm[i & 3]) != bit[i];
    bad += ent_decBypass(&d, nb[i]) != val[i];
  }
  CHECKF(tc, bad == 0, "%d mismatches", bad);
  CHECK(tc, ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == size);
  free(val);
  free(nb);
  free(bit);
  free(buf);
}

/* Signed values: edge cases over the whole int32 range plus random values of every magnitude class. */
static size_t makeInts(int32_t *v, size_t n, unsigned long long *s) {
  size_t k = 0;
  v[k++] = INT32_MIN;
  v[k++] = INT32_MAX;
  v[k++] = INT32_MIN + 1;
  v[k++] = INT32_MAX - 1;
  v[k++] = 0;
  for (int b = 0; b < 31; b++) {
    int64_t p = (int64_t)1 << b;
    int64_t c[6] = {p, -p, p - 1, -(p - 1), p + 1, -(p + 1)};
    for (int j = 0; j < 6; j++) v[k++] = (int32_t)c[j];
  }
  while (k < n) {
    uint64_t r = t_rand(s);
    switch (r & 3) {
    case 0: v[k++] = (int32_t)(uint32_t)(r >> 32); break;           /* uniform int32 */
    case 1: v[k++] = (int32_t)((int64_t)((r >> 8) % 21) - 10); break; /* small */
    default: {                                                        /* log-uniform magnitude */
      int bits = (int)((r >> 8) % 32);
      int64_t m = (int64_t)((r >> 16) & ((1ull << bits) - 1)) | ((int64_t)1 << bits) >> 1;
      v[k++] = (int32_t)((r >> 60) & 1 ? -m : m);
    }
    }
  }
  return k;
}

static void testIntegers(t_Counts *tc) {
  enum { N = 400000, NM = 7 };
  int32_t *v = malloc(N * sizeof *v);
  uint32_t *u = malloc(N * sizeof *u);
  unsigned long long s = 23;
  makeInts(v, N, &s);
  for (int i = 0; i < N; i++) u[i] = (uint32_t)t_rand(&s) >> (t_rand(&s) % 33 & 31);
  u[0] = 0;
  u[1] = UINT32_MAX;
  u[2] = 1u << 31;
  u[3] = 1;
  size_t cap = (size_t)N * 12 + 64;
  uint8_t *buf = malloc(cap);
  ent_IntModel *me = calloc(NM, sizeof *me), *md = malloc(NM * sizeof *md); /* calloc == fresh models */
  ent_Enc e;
  ent_encInit(&e, buf, cap);
  for (int i = 0; i < N; i++) {
    ent_encSInt(&e, &me[i % NM], v[i]);
    ent_encUInt(&e, &me[(i * 3) % NM], u[i]);
  }
  size_t size;
  CHECK(tc, ent_encFinish(&e, &size) == ENT_OK);
  for (int m = 0; m < NM; m++) ent_intInit(&md[m]);
  ent_Dec d;
  ent_decInit(&d, buf, size);
  int bad = 0;
  for (int i = 0; i < N; i++) {
    bad += ent_decSInt(&d, &md[i % NM]) != v[i];
    bad += ent_decUInt(&d, &md[(i * 3) % NM]) != u[i];
  }
  CHECKF(tc, bad == 0, "%d integer mismatches", bad);
  CHECK(tc, ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == size);
  CHECK(tc, memcmp(me, md, NM * sizeof *me) == 0); /* encoder and decoder models evolved identically */
  free(v);
  free(u);
  free(buf);
  free(me);
  free(md);
}

/* Caller-chosen sign models (ent_encSIntS): round trip, the int model's own sign bit untouched, and a sign that
 * its context predicts costs almost nothing (one model per sign, P(negative) 0.95 against 0.05). */
static void testSignModels(t_Counts *tc) {
  enum { N = 200000 };
  int32_t *v = malloc(N * sizeof *v);
  uint8_t *buf = malloc((size_t)N * 12 + 64), *ctx = malloc(N);
  unsigned long long s = 31;
  makeInts(v, N, &s);
  for (int i = 0; i < N; i++) {
    ctx[i] = (uint8_t)(t_rand(&s) & 1);
    int neg = unif(&s) < (ctx[i] ? 0.95 : 0.05);
    if (v[i] == INT32_MIN) v[i] = INT32_MIN + 1;
    if ((v[i] < 0) != neg) v[i] = -v[i];
  }
  size_t sizes[2];
  for (int withCtx = 0; withCtx < 2; withCtx++) {
    ent_IntModel me, md;
    ent_Bit se[2], sd[2];
    ent_intInit(&me);
    ent_intInit(&md);
    for (int k = 0; k < 2; k++) ent_bitInit(&se[k]), ent_bitInit(&sd[k]);
    ent_Enc e;
    ent_encInit(&e, buf, (size_t)N * 12 + 64);
    for (int i = 0; i < N; i++) {
      if (withCtx) ent_encSIntS(&e, &me, &se[ctx[i]], v[i]);
      else ent_encSInt(&e, &me, v[i]);
    }
    CHECK(tc, ent_encFinish(&e, &sizes[withCtx]) == ENT_OK);
    ent_Dec d;
    ent_decInit(&d, buf, sizes[withCtx]);
    int bad = 0;
    for (int i = 0; i < N; i++) bad += (withCtx ? ent_decSIntS(&d, &md, &sd[ctx[i]]) : ent_decSInt(&d, &md)) != v[i];
    CHECKF(tc, bad == 0 && ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == sizes[withCtx], "%d mismatches", bad);
    CHECK(tc, memcmp(&me, &md, sizeof me) == 0 && memcmp(se, sd, sizeof se) == 0);
    if (withCtx) CHECK(tc, ent_bitP(&me.sign) == 32768 && me.sign.n == 0); /* never used */
  }
  /* a sign bit of entropy H(0.05) = 0.286 bits instead of 1 bit, for the nonzero values */
  size_t nz = 0;
  for (int i = 0; i < N; i++) nz += v[i] != 0;
  double saved = (double)sizes[0] - (double)sizes[1], expect = nz * (1 - 0.286) / 8;
  CHECKF(tc, saved > 0.9 * expect && saved < 1.1 * expect, "sign contexts saved %.0f bytes, expected about %.0f",
         saved, expect);
  free(v);
  free(buf);
  free(ctx);
}

/* Values known to be non-zero (ent_encSIntNonzeroS), interleaved with ordinary ones on the same model: the
 * round trip holds, the zero flag is neither coded nor adapted for them, and so they cost less than the
 * same values through ent_encSIntS (every extreme magnitude included). */
static void testNonzero(t_Counts *tc) {
  enum { N = 100000 };
  int32_t *v = malloc(N * sizeof *v);
  uint8_t *buf = malloc((size_t)N * 12 + 64), *known = malloc(N);
  unsigned long long s = 77;
  makeInts(v, N, &s);
  v[0] = INT32_MIN, v[1] = INT32_MAX, v[2] = 1, v[3] = -1;
  for (int i = 0; i < N; i++) known[i] = v[i] != 0 && (i < 4 || (t_rand(&s) & 1));
  size_t sizes[2];
  for (int useKnown = 0; useKnown < 2; useKnown++) {
    ent_IntModel me, md;
    ent_Bit se, sd;
    ent_intInit(&me), ent_intInit(&md), ent_bitInit(&se), ent_bitInit(&sd);
    ent_Enc e;
    ent_encInit(&e, buf, (size_t)N * 12 + 64);
    for (int i = 0; i < N; i++) {
      if (useKnown && known[i]) ent_encSIntNonzeroS(&e, &me, &se, v[i]);
      else ent_encSIntS(&e, &me, &se, v[i]);
    }
    CHECK(tc, ent_encFinish(&e, &sizes[useKnown]) == ENT_OK);
    ent_Dec d;
    ent_decInit(&d, buf, sizes[useKnown]);
    int bad = 0;
    for (int i = 0; i < N; i++)
      bad += (useKnown && known[i] ? ent_decSIntNonzeroS(&d, &md, &sd) : ent_decSIntS(&d, &md, &sd)) != v[i];
    CHECKF(tc, bad == 0 && ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == sizes[useKnown], "%d mismatches", bad);
    CHECK(tc, memcmp(&me, &md, sizeof me) == 0 && memcmp(&se, &sd, sizeof se) == 0);
  }
  CHECKF(tc, sizes[1] < sizes[0], "known non-zero values: %zu bytes, coded with their zero flags %zu", sizes[1],
         sizes[0]);
  free(v);
  free(buf);
  free(known);
}

/* Two-sided geometric (Laplacian-like) integers: close to their order-0 empirical entropy. */
static void testIntEfficiency(t_Counts *tc) {
  static const double scales[] = {0.3, 2.0, 40.0, 3000.0};
  enum { N = 500000 };
  int32_t *v = malloc(N * sizeof *v);
  uint8_t *buf = malloc((size_t)N * 8);
  unsigned long long s = 29;
  for (size_t k = 0; k < sizeof scales / sizeof scales[0]; k++) {
    for (int i = 0; i < N; i++) {
      double m = floor(-log(1 - unif(&s)) * scales[k]);
      v[i] = (int32_t)((t_rand(&s) & 1) ? -m : m);
    }
    /* Empirical entropy over the histogram (values are bounded by ~20 scales). */
    int32_t lo = v[0], hi = v[0];
    for (int i = 1; i < N; i++) lo = v[i] < lo ? v[i] : lo, hi = v[i] > hi ? v[i] : hi;
    size_t span = (size_t)((int64_t)hi - lo + 1);
    size_t *hist = calloc(span, sizeof *hist);
    for (int i = 0; i < N; i++) hist[v[i] - lo]++;
    double H = 0;
    for (size_t j = 0; j < span; j++)
      if (hist[j]) H -= (double)hist[j] * log2((double)hist[j] / N);
    /* Bypassed low mantissa bits lose the slope of the density inside wide classes, and the zero flag's estimation
     * noise dominates at small scales: 3% covers both (measured 0.6 .. 2.6%). */
    ent_IntModel me, md;
    ent_intInit(&me);
    ent_Enc e;
    ent_encInit(&e, buf, (size_t)N * 8);
    for (int i = 0; i < N; i++) ent_encSInt(&e, &me, v[i]);
    size_t size;
    CHECK(tc, ent_encFinish(&e, &size) == ENT_OK);
    CHECKF(tc, size * 8.0 <= H * 1.03 + 64, "scale %g: %zu bytes, entropy %.0f bits", scales[k], size, H);
    printf("  laplace scale=%-6g H=%10.0f bits  coded=%8zu bytes  (%+.2f%%)\n", scales[k], H, size,
           100 * (size * 8.0 / H - 1));
    ent_intInit(&md);
    ent_Dec d;
    ent_decInit(&d, buf, size);
    int bad = 0;
    for (int i = 0; i < N; i++) bad += ent_decSInt(&d, &md) != v[i];
    CHECK(tc, bad == 0 && ent_decStatus(&d) == ENT_OK);
    free(hist);
  }
  free(v);
  free(buf);
}

/* Output buffer too small: error at finish, needed size reported, nothing written past cap. */
static void testOverflow(t_Counts *tc) {
  enum { N = 5000, GUARD = 64 };
  int32_t v[N];
  unsigned long long s = 31;
  makeInts(v, N, &s);
  size_t full = 0;
  {
    uint8_t *buf = malloc(N * 8);
    ent_Enc e;
    ent_IntModel m = {0};
    ent_encInit(&e, buf, N * 8);
    for (int i = 0; i < N; i++) ent_encSInt(&e, &m, v[i]);
    CHECK(tc, ent_encFinish(&e, &full) == ENT_OK);
    free(buf);
  }
  static const size_t caps[] = {0, 1, 3, 4, 100};
  for (size_t c = 0; c < sizeof caps / sizeof caps[0] + 2; c++) {
    size_t cap = c < 5 ? caps[c] : c == 5 ? full - 1 : full;
    uint8_t *buf = malloc(cap + GUARD);
    memset(buf, 0xA5, cap + GUARD);
    ent_Enc e;
    ent_IntModel m = {0};
    ent_encInit(&e, buf, cap);
    for (int i = 0; i < N; i++) ent_encSInt(&e, &m, v[i]);
    size_t size = 0;
    int rc = ent_encFinish(&e, &size);
    CHECKF(tc, rc == (cap < full ? ENT_ERR_OVERFLOW : ENT_OK), "cap %zu: rc %d", cap, rc);
    CHECKF(tc, size == full, "cap %zu: size %zu, full %zu", cap, size, full);
    int guardOk = 1;
    for (size_t i = cap; i < cap + GUARD; i++) guardOk &= buf[i] == 0xA5;
    CHECKF(tc, guardOk, "cap %zu: wrote past capacity", cap);
    free(buf);
  }
  /* NULL buffer: pure size measurement. */
  ent_Enc e;
  ent_IntModel m = {0};
  ent_encInit(&e, NULL, 1000);
  for (int i = 0; i < N; i++) ent_encSInt(&e, &m, v[i]);
  size_t size;
  CHECK(tc, ent_encFinish(&e, &size) == ENT_ERR_OVERFLOW && size == full);
  /* Empty stream: the 4 flush bytes, decoded with no symbols consumes exactly those. */
  uint8_t b4[4];
  ent_encInit(&e, b4, 4);
  CHECK(tc, ent_encSize(&e) == 4);
  CHECK(tc, ent_encFinish(&e, &size) == ENT_OK && size == 4);
  ent_Dec d;
  ent_decInit(&d, b4, 4);
  CHECK(tc, ent_decStatus(&d) == ENT_OK && ent_decConsumed(&d) == 4);
}

/* Every prefix of a valid stream in an exact-size buffer: overrun flagged for all but the full length. */
static void testTruncation(t_Counts *tc) {
  enum { N = 3000 };
  int32_t v[N];
  unsigned long long s = 37;
  makeInts(v, N, &s);
  uint8_t *buf = malloc(N * 8);
  ent_Enc e;
  ent_IntModel m = {0};
  ent_Bit b = ENT_BIT_INIT;
  ent_encInit(&e, buf, N * 8);
  for (int i = 0; i < N; i++) {
    ent_encSInt(&e, &m, v[i]);
    ent_encBit(&e, &b, v[i] & 1);
    ent_encBypass(&e, (uint32_t)v[i], i % 33);
  }
  size_t size;
  CHECK(tc, ent_encFinish(&e, &size) == ENT_OK);
  int wrong = 0;
  for (size_t len = 0; len <= size; len++) {
    uint8_t *p = malloc(len ? len : 1);
    memcpy(p, buf, len);
    ent_Dec d;
    ent_IntModel dm = {0};
    ent_Bit db = ENT_BIT_INIT;
    ent_decInit(&d, len ? p : NULL, len);
    int match = 1;
    for (int i = 0; i < N; i++) {
      match &= ent_decSInt(&d, &dm) == v[i];
      match &= ent_decBit(&d, &db) == (v[i] & 1);
      match &= ent_decBypass(&d, i % 33) == ((uint32_t)v[i] & (i % 33 == 32 ? ~0u : (1u << (i % 33)) - 1));
    }
    int expectOk = len == size;
    wrong += (ent_decOverrun(&d) == expectOk) || (expectOk && (!match || ent_decConsumed(&d) != size)) ||
             (!expectOk && ent_decStatus(&d) == ENT_OK);
    free(p);
  }
  CHECKF(tc, wrong == 0, "%d prefixes misreported (stream %zu bytes)", wrong, size);
  free(buf);
}

/* Garbage input: bounded work, no crash (ASan/UBSan), flags where detectable. */
static void testGarbage(t_Counts *tc) {
  unsigned long long s = 41;
  int anyCorrupt = 0, anyOverrun = 0, sane = 1;
  for (int trial = 0; trial < 300; trial++) {
    size_t len = (size_t)(t_rand(&s) % 600);
    uint8_t *p = malloc(len ? len : 1);
    int fill = trial % 5;
    for (size_t i = 0; i < len; i++) p[i] = fill == 0 ? 0xFF : fill == 1 ? 0 : (uint8_t)t_rand(&s);
    ent_Dec d;
    ent_IntModel m[3];
    memset(m, 0, sizeof m);
    ent_Bit b = ENT_BIT_INIT;
    ent_decInit(&d, p, len);
    for (int i = 0; i < 2000; i++) {
      (void)ent_decSInt(&d, &m[i % 3]); /* any int32 / uint32 is a possible result */
      (void)ent_decUInt(&d, &m[(i + 1) % 3]);
      ent_decBit(&d, &b);
      sane &= ent_decBypass(&d, i % 33) <= (i % 33 == 32 ? UINT32_MAX : (1u << (i % 33)) - 1);
    }
    sane &= ent_decConsumed(&d) >= 4 && d.range >= ENT_TOP;
    anyCorrupt |= ent_decStatus(&d) == ENT_ERR_CORRUPT;
    anyOverrun |= ent_decOverrun(&d);
    free(p);
  }
  CHECK(tc, sane);
  CHECK(tc, anyCorrupt); /* all-0xFF input is impossible for an encoder */
  CHECK(tc, anyOverrun);
  uint8_t ff[8];
  memset(ff, 0xFF, sizeof ff);
  ent_Dec d;
  ent_decInit(&d, ff, sizeof ff);
  CHECK(tc, ent_decStatus(&d) == ENT_ERR_CORRUPT);
}

/* Same symbols, same models -> same bytes, independent of the output capacity. */
static void testDeterminism(t_Counts *tc) {
  enum { N = 20000 };
  int32_t v[N];
  unsigned long long s = 43;
  makeInts(v, N, &s);
  uint8_t *a = malloc(N * 8), *b = malloc(N * 8);
  size_t sa = 0, sb = 0;
  for (int run = 0; run < 2; run++) {
    ent_Enc e;
    ent_IntModel m[2];
    ent_intInit(&m[0]);
    ent_intInitRate(&m[1], 4);
    ent_encInit(&e, run ? b : a, run ? 1000 : N * 8); /* second run overflows: its prefix must still match */
    for (int i = 0; i < N; i++) ent_encSInt(&e, &m[i & 1], v[i]);
    ent_encFinish(&e, run ? &sb : &sa);
  }
  CHECK(tc, sa == sb && sa > 1000);
  CHECK(tc, memcmp(a, b, 1000) == 0);
  free(a);
  free(b);
}

int main(void) {
  t_Counts tc = {0, 0};
  testRateTable(&tc);
  testUpdateBounds(&tc);
  testFixedExtremes(&tc);
  testAdaptiveSources(&tc);
  testLongRuns(&tc);
  testCarryRuns(&tc);
  testBypassMixed(&tc);
  testIntegers(&tc);
  testIntEfficiency(&tc);
  testSignModels(&tc);
  testNonzero(&tc);
  testOverflow(&tc);
  testTruncation(&tc);
  testGarbage(&tc);
  testDeterminism(&tc);
  return t_report("t_entropy", &tc);
}
