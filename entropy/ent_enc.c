/* ent_enc.c -- range encoder: carry handling, bypass bits, integer binarization (see READ ME FIRST in ent.h). */
#include "ent.h"

static void put(ent_Enc *e, uint32_t byte) {
  if (e->pos < e->cap) e->buf[e->pos] = (uint8_t)byte;
  e->pos++; /* counted even past cap, so finish can report the size needed */
}

void ent_encInit(ent_Enc *e, uint8_t *buf, size_t cap) {
  e->low = 0;
  e->range = 0xFFFFFFFFu;
  e->cache = 0;
  e->started = 0;
  e->pending = 0;
  e->buf = buf;
  e->cap = buf ? cap : 0;
  e->pos = 0;
}

/* Bits 24..31 of low become the next output byte, bit 32 is a carry into the bytes held back. A byte of 0xFF
 * without carry might still be incremented later, so it only extends the pending run. */
void ent_encShiftLow(ent_Enc *e) {
  if ((uint32_t)e->low < 0xFF000000u || (e->low >> 32) != 0) {
    uint32_t carry = (uint32_t)(e->low >> 32);
    if (e->started) put(e, e->cache + carry); /* else: the leading byte, always 0, is not stored */
    for (; e->pending; e->pending--) put(e, 0xFFu + carry);
    e->started = 1;
    e->cache = (uint8_t)(e->low >> 24);
  } else {
    e->pending++;
  }
  e->low = (e->low & 0x00FFFFFFu) << 8;
}

/* k <= 16 bits per step keeps range >= 2^8 before renormalization. */
void ent_encBypass(ent_Enc *e, uint32_t value, int nbits) {
  if (nbits > 32) nbits = 32; /* caller error; keeps the shifts defined */
  while (nbits > 0) {
    int k = nbits > 16 ? 16 : nbits;
    nbits -= k;
    uint32_t chunk = (uint32_t)((value >> nbits) & ((1u << k) - 1));
    e->range >>= k;
    e->low += (uint64_t)chunk * e->range;
    ent_encNorm_(e);
  }
}

static int bitLength(uint32_t m) { /* m >= 1 */
  int n = 0;
  while (m) {
    m >>= 1;
    n++;
  }
  return n;
}

/* Magnitude m >= 1: unary class with escape, then mantissa. */
ENT_INLINE void encMag(ent_Enc *e, ent_IntModel *md, uint32_t m) {
  int k = bitLength(m) - 1;
  int i;
  for (i = 0; i < k && i < ENT_INT_NCLASS; i++) ent_encBit(e, &md->cls[i], 1);
  if (k < ENT_INT_NCLASS) {
    ent_encBit(e, &md->cls[k], 0);
  } else {
    ent_encBypass(e, (uint32_t)(k - ENT_INT_NCLASS), ENT_INT_ESCBITS);
    ent_encBypass(e, m, k); /* escaped: whole mantissa bypass (bits above k are masked off) */
    return;
  }
  if (k == 0) return;
  int b1 = (int)((m >> (k - 1)) & 1);
  ent_encBit(e, &md->mant[k][0], b1);
  if (k == 1) return;
  ent_encBit(e, &md->mant[k][1 + b1], (int)((m >> (k - 2)) & 1));
  ent_encBypass(e, m, k - 2);
}

void ent_encUInt(ent_Enc *e, ent_IntModel *m, uint32_t value) {
  ent_encBit(e, &m->zero, value != 0);
  if (value) encMag(e, m, value);
}

void ent_encSInt(ent_Enc *e, ent_IntModel *m, int32_t value) { ent_encSIntS(e, m, &m->sign, value); }

void ent_encSIntS(ent_Enc *e, ent_IntModel *m, ent_Bit *sign, int32_t value) {
  ent_encBit(e, &m->zero, value != 0);
  if (value) ent_encSIntNonzeroS(e, m, sign, value);
}

void ent_encSIntNonzeroS(ent_Enc *e, ent_IntModel *m, ent_Bit *sign, int32_t value) {
  ent_encBit(e, sign, value < 0);
  uint32_t mag = value < 0 ? 0u - (uint32_t)value : (uint32_t)value; /* INT32_MIN -> 2^31 */
  encMag(e, m, mag);
}

int ent_encFinish(ent_Enc *e, size_t *size) {
  for (int i = 0; i < 5; i++) ent_encShiftLow(e);
  if (size) *size = e->pos;
  return e->pos <= e->cap ? ENT_OK : ENT_ERR_OVERFLOW;
}
