/* ent.h -- adaptive binary range coder and integer binarization for sublift.
 *
 * READ ME FIRST -- invariants of the coder
 *  - Encoder state: low (64-bit, only the low 33 bits are ever live), range (32-bit). Decoder state: range, code
 *    (both 32-bit). After every coded symbol the coder renormalizes so that 2^24 <= range <= 2^32 - 1.
 *  - Probabilities are 16-bit: p = P(bit == 0) * 65536, always in [1, 65535] (ENT_P_MIN..ENT_P_MAX), so both
 *    sub-intervals are non-empty: bound = floor(range * p / 2^16) (64-bit product: no truncation loss, which
 *    matters for skewed models) is in [256, range - 256].
 *    Bit 0 takes [low, low + bound), bit 1 takes [low + bound, low + range).
 *  - Carries: low may exceed 2^32 after "low += bound". Output is delayed LZMA-style: the last byte that a carry
 *    could still change is held in `cache`, followed by a run of `pending` 0xFF bytes; a carry turns them into
 *    cache + 1 and 0x00s. Carry resolution is exact, no bits are lost.
 *  - The very first byte a byte-wise range coder produces is always 0 (the interval never leaves
 *    [0, 2^32)), so it is not stored; the decoder starts from the next 4 bytes.
 *  - Flush writes the 4 bytes of low. Hence the decoder consumes EXACTLY as many bytes as the encoder wrote,
 *    provided it decodes the same symbol sequence: 4 at init plus one per renormalization shift, mirrored by
 *    the encoder. ent_encSize() before ent_encFinish() is already the final size.
 *  - The decoder stays in sync because it computes the same bound from the same model state and applies the
 *    same model update. It keeps code = V - low (V: the encoder's final value, seen through the same 32-bit
 *    window), so the bit is code >= bound, and 0 <= code < range holds throughout for any stream an encoder
 *    produced (code >= range at init is reported as corrupt input; later it cannot arise).
 *  - End of buffer: the decoder never reads past ptr + size. Beyond it, it feeds zero bytes and counts them;
 *    ent_decOverrun() is true as soon as more bytes were consumed than the buffer holds, which for a complete
 *    stream never happens (truncation detection). Garbage input decodes to garbage symbols, never a crash:
 *    every loop is bounded by the binarization (at most 20 adaptive decisions and 35 bypass bits per integer).
 *  - Encoder output goes into a caller buffer with capacity cap; bytes past cap are counted, not written, and
 *    ent_encFinish() returns ENT_ERR_OVERFLOW with the size that would have been needed.
 *  - Determinism: integer arithmetic only, no global state; the same symbols and models give the same bytes on
 *    every platform.
 *  - Model adaptation (ent_Bit): count-based. The n-th update (n = 0, 1, ...) moves p towards the coded bit by
 *    1/(n+2) (the Krichevsky-Trofimov estimator while the model is young), until the rate reaches
 *    2^-rate (rate = ENT_RATE by default, per model in [4, 7]), then stays there (exponential forgetting).
 *    Updates are floor-rounded on unsigned values and provably keep p in [1, 65535] (tests check every p and
 *    every rate). Saturated models cost -log2(1 - (2^rate - 1)/65536) bits per likely bit (0.0014 at rate 6).
 *  - Bypass bits are coded as range >>= k, k <= 16 at a time, and cost k bits (within 2^-8 relative).
 */
#ifndef ENT_H
#define ENT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__) || defined(__clang__)
#define ENT_INLINE static inline __attribute__((always_inline))
#else
#define ENT_INLINE static inline
#endif

enum {
  ENT_OK = 0,
  ENT_ERR_OVERFLOW = -1, /* encoder: output did not fit in the caller's buffer */
  ENT_ERR_OVERRUN = -2,  /* decoder: consumed bytes past the end of the input (truncated stream) */
  ENT_ERR_CORRUPT = -3   /* decoder: state impossible for any encoder output */
};

#define ENT_TOP   (1u << 24)
#define ENT_PBITS 16
#define ENT_P_MIN 1u
#define ENT_P_MAX 65535u
#define ENT_RATE_MIN 4
#define ENT_RATE_MAX 7
/* Default final adaptation shift. bench/b_entropy.c's study: rate 6 beats rate 5 on stationary, drifting and
 * 512-symbol sources, rate 7 loses on switching sources and at extremes, and a two-rate (4+7) mix loses to it
 * almost everywhere at twice the state. Contexts may pick their own rate (ent_bitInitRate). */
#ifndef ENT_RATE
#define ENT_RATE     6 /* -DENT_RATE=r overrides, for experiments only: it changes the stream */
#endif

#define ENT_DEFLIM   ((1 << ENT_RATE) - 2)

/* Adaptive bit model. Stored so that an all-zero struct is a fresh model with the default rate (calloc'd model
 * arrays are ready to use): P(0) * 65536 == px ^ 0x8000; n = updates so far, saturating at
 * lim = limx ^ ENT_DEFLIM = 2^rate - 2. Use ent_bitP() to read the probability. */
typedef struct {
  uint16_t px;
  uint8_t n;
  uint8_t limx;
} ent_Bit;

#define ENT_BIT_INIT {0, 0, 0}

static inline uint32_t ent_bitP(const ent_Bit *b) { return (uint32_t)b->px ^ 0x8000u; }

/* 65536 / (n + 2) for n = 0 .. 2^ENT_RATE_MAX - 2; entry 2^r - 2 is exactly 65536 >> r. */
static const uint16_t ent_k_rate[(1 << ENT_RATE_MAX) - 1] = {
  32768, 21845, 16384, 13107, 10922, 9362, 8192, 7281, 6553, 5957, 5461, 5041, 4681, 4369, 4096, 3855,
  3640, 3449, 3276, 3120, 2978, 2849, 2730, 2621, 2520, 2427, 2340, 2259, 2184, 2114, 2048, 1985,
  1927, 1872, 1820, 1771, 1724, 1680, 1638, 1598, 1560, 1524, 1489, 1456, 1424, 1394, 1365, 1337,
  1310, 1285, 1260, 1236, 1213, 1191, 1170, 1149, 1129, 1110, 1092, 1074, 1057, 1040, 1024, 1008,
  992, 978, 963, 949, 936, 923, 910, 897, 885, 873, 862, 851, 840, 829, 819, 809,
  799, 789, 780, 771, 762, 753, 744, 736, 728, 720, 712, 704, 697, 689, 682, 675,
  668, 661, 655, 648, 642, 636, 630, 624, 618, 612, 606, 601, 595, 590, 585, 579,
  574, 569, 564, 560, 555, 550, 546, 541, 537, 532, 528, 524, 520, 516, 512,
};

/* Update after coding `bit`. With m <= 32768: p - floor(p*m/2^16) >= 1 and likewise for 65536 - p, so p stays
 * in [1, 65535] without an explicit clamp (checked exhaustively in tests/t_entropy.c). */
ENT_INLINE void ent_bitUpdate(ent_Bit *b, int bit) {
  uint32_t m = ent_k_rate[b->n];
  uint32_t p = ent_bitP(b);
  uint32_t mask = 0u - (uint32_t)(bit != 0); /* branchless: coded bits are unpredictable */
  b->n = (uint8_t)(b->n + (b->n < (b->limx ^ ENT_DEFLIM)));
  p = p + ((((65536u - p) * m) >> 16) & ~mask) - (((p * m) >> 16) & mask);
  b->px = (uint16_t)(p ^ 0x8000u);
}

void ent_bitInit(ent_Bit *b);                /* p = 1/2, default rate (same as zeroing) */
void ent_bitInitRate(ent_Bit *b, int rate);  /* rate clamped to [ENT_RATE_MIN, ENT_RATE_MAX] */

/* ---- integer binarization ----------------------------------------------------------------------------
 * value 0:        zero flag = 0.
 * value v != 0:   zero flag = 1; (signed only) sign bit, 1 = negative; then the magnitude m = |v| >= 1:
 *   class k = bitlength(m) - 1 in [0, 31], in unary: k ones then a zero, one adaptive bit per position; after
 *   ENT_INT_NCLASS ones the unary stops and k - ENT_INT_NCLASS follows as ENT_INT_ESCBITS bypass bits (escape);
 *   then the k mantissa bits below the leading one, most significant first: the first two adaptive (context:
 *   class, and the first bit for the second), the rest bypass. Escaped classes: all mantissa bits bypass.
 * The caller picks one ent_IntModel per context; models are independent; zeroed memory is a fresh model. */
#define ENT_INT_NCLASS  16
#define ENT_INT_ESCBITS 4 /* 32 - ENT_INT_NCLASS classes after the escape fit in 4 bits */

typedef struct {
  ent_Bit zero;                       /* P(value == 0) */
  ent_Bit sign;                       /* signed values only */
  ent_Bit cls[ENT_INT_NCLASS];        /* unary class bits */
  ent_Bit mant[ENT_INT_NCLASS][3];    /* [k][0]: first mantissa bit, [k][1 + first]: second */
} ent_IntModel;

void ent_intInit(ent_IntModel *m);               /* default rate */
void ent_intInitRate(ent_IntModel *m, int rate);

/* ---- encoder ------------------------------------------------------------------------------------------ */
typedef struct {
  uint64_t low;
  uint32_t range;
  uint8_t cache;    /* the byte a carry may still increment */
  int started;      /* 0 until the (always-zero) first byte has been dropped */
  uint64_t pending; /* number of 0xFF bytes after cache waiting for a carry decision */
  uint8_t *buf;
  size_t cap;
  size_t pos;       /* bytes produced; only those below cap are written */
} ent_Enc;

void ent_encInit(ent_Enc *e, uint8_t *buf, size_t cap);
void ent_encShiftLow(ent_Enc *e); /* internal: move the top byte of low out (carry-aware) */

/* Exact size the stream will have after ent_encFinish() (flush included). */
static inline size_t ent_encSize(const ent_Enc *e) {
  return e->pos + (size_t)e->pending + (size_t)e->started + 4;
}

ENT_INLINE void ent_encNorm_(ent_Enc *e) {
  while (e->range < ENT_TOP) {
    e->range <<= 8;
    ent_encShiftLow(e);
  }
}

/* Code `bit` with a fixed probability p0 = P(0) * 65536, clamped to [1, 65535]. */
ENT_INLINE void ent_encBitP(ent_Enc *e, uint32_t p0, int bit) {
  p0 = p0 < ENT_P_MIN ? ENT_P_MIN : p0 > ENT_P_MAX ? ENT_P_MAX : p0;
  uint32_t bound = (uint32_t)(((uint64_t)e->range * p0) >> ENT_PBITS);
  if (bit) {
    e->low += bound;
    e->range -= bound;
  } else {
    e->range = bound;
  }
  ent_encNorm_(e);
}

/* Code `bit` (0 or non-zero) with an adaptive model. Branchless: range = bit ? range - bound : bound. */
ENT_INLINE void ent_encBit(ent_Enc *e, ent_Bit *b, int bit) {
  uint32_t bound = (uint32_t)(((uint64_t)e->range * ent_bitP(b)) >> ENT_PBITS);
  uint32_t mask = 0u - (uint32_t)(bit != 0);
  e->low += bound & mask;
  e->range = bound + ((e->range - 2 * bound) & mask); /* mod 2^32 */
  ent_bitUpdate(b, bit);
  ent_encNorm_(e);
}

void ent_encBypass(ent_Enc *e, uint32_t value, int nbits); /* low nbits of value, nbits in [0, 32] */
void ent_encUInt(ent_Enc *e, ent_IntModel *m, uint32_t value);
void ent_encSInt(ent_Enc *e, ent_IntModel *m, int32_t value);
/* Like ent_encSInt, with the sign coded by `sign` instead of m->sign (sign contexts chosen by the caller). */
void ent_encSIntS(ent_Enc *e, ent_IntModel *m, ent_Bit *sign, int32_t value);
/* Like ent_encSIntS for a value the decoder knows is not zero: no zero flag (m->zero is left as it is). */
void ent_encSIntNonzeroS(ent_Enc *e, ent_IntModel *m, ent_Bit *sign, int32_t value);
/* Flush. *size (may be NULL) gets the stream size; returns ENT_OK or ENT_ERR_OVERFLOW (size > cap). */
int ent_encFinish(ent_Enc *e, size_t *size);

/* ---- decoder ------------------------------------------------------------------------------------------ */
typedef struct {
  uint32_t range;
  uint32_t code;
  const uint8_t *ptr;
  const uint8_t *end;
  size_t over;      /* zero bytes fed past the end */
  size_t size;
  int corrupt;
} ent_Dec;

void ent_decInit(ent_Dec *d, const uint8_t *buf, size_t size);

ENT_INLINE void ent_decNorm_(ent_Dec *d) {
  while (d->range < ENT_TOP) {
    uint32_t byte = 0;
    if (d->ptr < d->end) byte = *d->ptr++;
    else d->over++;
    d->code = (d->code << 8) | byte;
    d->range <<= 8;
  }
}

ENT_INLINE int ent_decBitP(ent_Dec *d, uint32_t p0) {
  p0 = p0 < ENT_P_MIN ? ENT_P_MIN : p0 > ENT_P_MAX ? ENT_P_MAX : p0;
  uint32_t bound = (uint32_t)(((uint64_t)d->range * p0) >> ENT_PBITS);
  int bit = d->code >= bound;
  if (bit) {
    d->code -= bound;
    d->range -= bound;
  } else {
    d->range = bound;
  }
  ent_decNorm_(d);
  return bit;
}

ENT_INLINE int ent_decBit(ent_Dec *d, ent_Bit *b) {
  uint32_t bound = (uint32_t)(((uint64_t)d->range * ent_bitP(b)) >> ENT_PBITS);
  int bit = d->code >= bound;
  uint32_t mask = 0u - (uint32_t)bit;
  d->code -= bound & mask;
  d->range = bound + ((d->range - 2 * bound) & mask);
  ent_bitUpdate(b, bit);
  ent_decNorm_(d);
  return bit;
}

uint32_t ent_decBypass(ent_Dec *d, int nbits); /* nbits in [0, 32] */
uint32_t ent_decUInt(ent_Dec *d, ent_IntModel *m);
int32_t ent_decSInt(ent_Dec *d, ent_IntModel *m); /* impossible magnitudes set the corrupt flag, return 0 */
/* A value known to be non-zero (ent_encSIntNonzeroS): ent_decSIntS's sign and magnitude without its zero flag. */
int32_t ent_decSIntNonzeroS(ent_Dec *d, ent_IntModel *m, ent_Bit *sign);
/* Like ent_decSInt, with the sign decoded by `sign`. Inline zero flag: most coefficients are zero. */
ENT_INLINE int32_t ent_decSIntS(ent_Dec *d, ent_IntModel *m, ent_Bit *sign) {
  return ent_decBit(d, &m->zero) ? ent_decSIntNonzeroS(d, m, sign) : 0;
}

/* Bytes consumed so far, zero bytes fed past the end included. A complete decode of a complete stream
 * consumes exactly the encoder's size. */
static inline size_t ent_decConsumed(const ent_Dec *d) {
  return d->size - (size_t)(d->end - d->ptr) + d->over;
}
static inline int ent_decOverrun(const ent_Dec *d) { return d->over != 0; }
/* ENT_OK, ENT_ERR_CORRUPT (checked first) or ENT_ERR_OVERRUN. */
static inline int ent_decStatus(const ent_Dec *d) {
  return d->corrupt ? ENT_ERR_CORRUPT : d->over ? ENT_ERR_OVERRUN : ENT_OK;
}

#ifdef __cplusplus
}
#endif

#endif
