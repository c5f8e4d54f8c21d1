/* ent_dec.c -- range decoder: init, bypass bits, integer binarization (mirror of ent_enc.c). */
#include "ent.h"

void ent_decInit(ent_Dec *d, const uint8_t *buf, size_t size) {
  static const uint8_t k_empty[1] = {0};
  if (!buf) { /* no pointer arithmetic on NULL */
    buf = k_empty;
    size = 0;
  }
  d->ptr = buf;
  d->end = buf + size;
  d->size = size;
  d->over = 0;
  d->corrupt = 0;
  d->code = 0;
  d->range = 0xFFFFFFFFu;
  for (int i = 0; i < 4; i++) {
    uint32_t byte = 0;
    if (d->ptr < d->end) byte = *d->ptr++;
    else d->over++;
    d->code = (d->code << 8) | byte;
  }
  if (d->code >= d->range) d->corrupt = 1; /* an encoder's value is always below 2^32 - 1 */
}

uint32_t ent_decBypass(ent_Dec *d, int nbits) {
  if (nbits > 32) nbits = 32; /* caller error; keeps the shifts defined */
  uint32_t v = 0;
  while (nbits > 0) {
    int k = nbits > 16 ? 16 : nbits;
    nbits -= k;
    d->range >>= k;
    uint32_t c = d->code / d->range;
    if (c >> k) { /* only reachable from corrupt state: code beyond the last full step */
      c = (1u << k) - 1;
      d->corrupt = 1;
    }
    d->code -= c * d->range;
    ent_decNorm_(d);
    v = (uint32_t)(((uint64_t)v << k) | c);
  }
  return v;
}

ENT_INLINE uint32_t decMag(ent_Dec *d, ent_IntModel *md) {
  int k = 0;
  while (k < ENT_INT_NCLASS && ent_decBit(d, &md->cls[k])) k++;
  if (k == ENT_INT_NCLASS) {
    k += (int)ent_decBypass(d, ENT_INT_ESCBITS);
    if (k > 31) { /* no encoder writes this */
      d->corrupt = 1;
      k = 31;
    }
    return (uint32_t)(((uint64_t)1 << k) | ent_decBypass(d, k));
  }
  if (k == 0) return 1;
  uint32_t b1 = (uint32_t)ent_decBit(d, &md->mant[k][0]);
  if (k == 1) return 2 | b1;
  uint32_t b2 = (uint32_t)ent_decBit(d, &md->mant[k][1 + b1]);
  uint32_t top = 4 | (b1 << 1) | b2;
  return (top << (k - 2)) | ent_decBypass(d, k - 2);
}

uint32_t ent_decUInt(ent_Dec *d, ent_IntModel *m) {
  if (!ent_decBit(d, &m->zero)) return 0;
  return decMag(d, m);
}

int32_t ent_decSInt(ent_Dec *d, ent_IntModel *m) { return ent_decSIntS(d, m, &m->sign); }

int32_t ent_decSIntNonzeroS(ent_Dec *d, ent_IntModel *m, ent_Bit *sign) {
  int neg = ent_decBit(d, sign);
  uint32_t mag = decMag(d, m);
  if (neg) {
    if (mag > 0x80000000u) {
      d->corrupt = 1;
      return 0;
    }
    return (int32_t)(-(int64_t)mag);
  }
  if (mag > 0x7FFFFFFFu) {
    d->corrupt = 1;
    return 0;
  }
  return (int32_t)mag;
}
