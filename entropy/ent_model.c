/* ent_model.c -- model initialization, shared by encoder and decoder (a decoder-only build drops ent_enc.c). */
#include "ent.h"

/* The escape payload must cover every class above the unary part; the decoder relies on it. */
_Static_assert(32 - ENT_INT_NCLASS <= (1 << ENT_INT_ESCBITS), "ENT_INT_ESCBITS too small");
_Static_assert(ENT_RATE >= ENT_RATE_MIN && ENT_RATE <= ENT_RATE_MAX, "ENT_RATE out of range");

void ent_bitInitRate(ent_Bit *b, int rate) {
  if (rate < ENT_RATE_MIN) rate = ENT_RATE_MIN;
  if (rate > ENT_RATE_MAX) rate = ENT_RATE_MAX;
  b->px = 0; /* p = 1/2 */
  b->n = 0;
  b->limx = (uint8_t)(((1 << rate) - 2) ^ ENT_DEFLIM);
}

void ent_bitInit(ent_Bit *b) { ent_bitInitRate(b, ENT_RATE); }

void ent_intInitRate(ent_IntModel *m, int rate) {
  ent_bitInitRate(&m->zero, rate);
  ent_bitInitRate(&m->sign, rate);
  for (int i = 0; i < ENT_INT_NCLASS; i++) {
    ent_bitInitRate(&m->cls[i], rate);
    for (int j = 0; j < 3; j++) ent_bitInitRate(&m->mant[i][j], rate);
  }
}

void ent_intInit(ent_IntModel *m) { ent_intInitRate(m, ENT_RATE); }
