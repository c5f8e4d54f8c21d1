/* sl_enc.c -- the encoder: detect the hierarchy, run the lifting analysis, write the frame
 * (docs/FORMAT.md). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "sl_internal.h"

typedef struct {
  uint8_t *p;
  size_t cap, pos;
  int overflow;
} enc_Out;

static void out_bytes(enc_Out *o, const void *src, size_t n) {
  if (o->overflow || n > o->cap - o->pos) {
    o->overflow = 1;
    return;
  }
  memcpy(o->p + o->pos, src, n);
  o->pos += n;
}
static void out_varint(enc_Out *o, uint32_t v) {
  uint8_t b[5];
  out_bytes(o, b, sl_writeVarint(b, v));
}

/* Everything the encoder derives from the input before writing. */
typedef struct {
  mesh_Hier h;
  lift_Plan *plan;           /* the plan of the last transform (st->scheme), kept for write_frame */
  int scheme[SL_MAX_LEVELS];
  int32_t *coef;            /* 3 * finest vertices: base coefficients then level details      */
  uint32_t *vertSlot;       /* input vertex -> finest slot (canonical base numbering)          */
  uint32_t *faceSlot;       /* input face -> finest face                                       */
  uint8_t *faceRot;
  uint32_t inputNv, inputNf;
  int codedLevels;           /* write_frame codes levels 1..codedLevels (trials: fewer), then stops */
  int quickPred;             /* write_frame picks predictor bytes by estimate only (trial frames)   */
} enc_State;

static void enc_free(enc_State *st) {
  mesh_freeHier(&st->h);
  lift_planFree(st->plan);
  free(st->coef);
  free(st->vertSlot);
  free(st->faceSlot);
  free(st->faceRot);
}

size_t sl_compressBound(const sl_Mesh *m) {
  if (!m) return 0;
  uint64_t nv = m->vertexCount, nf = m->faceCount, nh = m->faceStart ? m->faceStart[m->faceCount] : 0;
  /* header + every block stored raw (FORMAT.md#blocks) */
  uint64_t b = SL_HEADER_MAX + 64 + (SL_MAX_LEVELS + 3) * 16ull + nf + 4 * nh + 12 * nv /* base */
               + 12 * nv /* details */ + 4 * (nv + nf) + nf /* order */;
  return b > SIZE_MAX ? SIZE_MAX : (size_t)b;
}

/* ---- payloads --------------------------------------------------------------------------------------- */
/* Coded payload of the details of one level into buf: the predictor byte, then the range-coded shear flag (and
 * with it the form bit) and residuals, in shear frames of sh->form (an off bit per slot) if sh is not NULL, else
 * with rounding-offset models if frac is not NULL (3 per detail slot). Returns its size, or 0 if it did not fit
 * (it stops as soon as it cannot) or a residual left the SInt range. */
static size_t code_level(const sl_LevelCtx *c, int levelClass, const int32_t *coef, sl_CoefModels *cm,
                         int pred, const sl_Shear *sh, const int32_t *frac, uint8_t *buf, size_t cap) {
  if (cap < 1) return 0;
  buf[0] = (uint8_t)pred;
  ent_Enc e;
  ent_encInit(&e, buf + 1, cap - 1);
  ent_encBypass(&e, sh != NULL, 1);
  if (sh) ent_encBypass(&e, sh->form == SL_FORM_DETAIL, 1);
  for (uint32_t s = c->first; s < c->end; s++) {
    int ctx[3], sctx[3];
    int32_t p[3];
    if (((s - c->first) & 1023) == 1023 && ent_encSize(&e) > cap - 1) return 0;
    sl_slotModel(c, levelClass, s, coef, sl_predAlpha(pred, s, c), ctx, sctx, p);
    const int32_t *x = coef + 3 * (size_t)s;
    const uint32_t i = s - c->first;
    if (!sh) {
      for (int a = 0; a < 3; a++) {
        int64_t v = (int64_t)x[a] - p[a];
        int m = ctx[a], sc = sctx[a];
        if (frac) {
          const int32_t f = frac[3 * (size_t)i + a];
          m = sl_fracModel(ctx[a], sctx[a], f, &sc);
          if (f < 0) v = -v;
        }
        if (v > INT32_MAX || v < -INT32_MAX) return 0;
        ent_encSIntS(&e, &cm->m[m], &cm->sign[m][sc], (int32_t)v);
      }
      continue;
    }
    const int k = sh->lead[i], detail = sh->form == SL_FORM_DETAIL;
    const int64_t lead = (int64_t)x[k] - p[k];
    if (lead > INT32_MAX || lead < -INT32_MAX) return 0;
    ent_encSIntS(&e, &cm->m[ctx[k]], &cm->sign[ctx[k]][sctx[k]], (int32_t)lead);
    int64_t v[2];
    int ax[2];
    for (int a = 0, t = 0; a < 3; a++) {
      if (a == k) continue;
      const int r = sh->ratio[2 * (size_t)i + t];
      v[t] = detail ? (int64_t)x[a] - lift_shearTerm(r, x[k]) : (int64_t)x[a] - p[a] - lift_shearTerm(r, lead);
      if (v[t] > INT32_MAX || v[t] < -INT32_MAX) return 0;
      ax[t++] = a;
    }
    const int off = v[0] != 0 || v[1] != 0; /* 0: the slot lies on its frame's line (both others zero) */
    ent_encBit(&e, &cm->off[sl_ctxClassType(ctx[k])], off);
    for (int t = 0; t < 2 && off; t++) { /* the second is not zero if the first is */
      const int m = SL_CTX_SHEARED + ctx[ax[t]];
      if (t == 1 && v[0] == 0) ent_encSIntNonzeroS(&e, &cm->m[m], &cm->sign[m][sctx[ax[t]]], (int32_t)v[t]);
      else ent_encSIntS(&e, &cm->m[m], &cm->sign[m][sctx[ax[t]]], (int32_t)v[t]);
    }
  }
  size_t n;
  return ent_encFinish(&e, &n) == ENT_OK ? n + 1 : 0;
}

/* Copies the model sets that code_level with (sh, frac) reads and writes, the only ones a trial needs (the
 * tables are 432 KB, and the encoder copies them for every trial). */
static void copy_sets(sl_CoefModels *dst, const sl_CoefModels *src, const sl_Shear *sh, const int32_t *frac) {
  const size_t first = sh || !frac ? 0 : SL_CTX_FRAC(0), end = sh ? 2 * SL_CTX_COUNT : frac ? SL_CTX_FRAC(SL_FRAC_BINS) : SL_CTX_COUNT;
  memcpy(&dst->m[first], &src->m[first], (end - first) * sizeof dst->m[0]);
  memcpy(&dst->sign[first], &src->sign[first], (end - first) * sizeof dst->sign[0]);
  if (sh) memcpy(dst->off, src->off, sizeof dst->off);
}

/* Sum of |residual| of the slots of one type for every prediction weight q/8: a cheap stand-in for the
 * coded size, used to narrow the trial coding. lead: NULL for all three axes, else each slot's lead axis only
 * (shear frames of the details, where the weight predicts nothing else). */
static void residual_l1(const sl_LevelCtx *c, const int32_t *coef, const uint8_t *lead, int type,
                        double l1[SL_PRED_MAX + 1]) {
  for (int q = 0; q <= SL_PRED_MAX; q++) l1[q] = 0;
  uint32_t s0 = type ? c->typeSplit : c->first, s1 = type ? c->end : c->typeSplit;
  for (uint32_t s = s0; s < s1; s++) {
    uint32_t i = s - c->first, k0 = c->sameStart[i], k1 = c->sameStart[i + 1];
    if (k1 == k0) continue;
    for (int a = lead ? lead[i] : 0; a < (lead ? lead[i] + 1 : 3); a++) {
      int64_t sum = 0, x = coef[3 * (size_t)s + a], d = 8 * (int64_t)(k1 - k0);
      for (uint32_t k = k0; k < k1; k++) sum += coef[3 * (size_t)c->same[k] + a];
      for (int q = 0; q <= SL_PRED_MAX; q++) {
        int64_t t = sum * q + d / 2, p = t / d - ((t % d != 0) & (t < 0)), r = x - p;
        l1[q] += (double)(r < 0 ? -r : r);
      }
    }
  }
}

/* Choose the predictor byte: per type, the L1-best weight and its two neighbours are trial coded (type 0
 * first, then type 1 with type 0 fixed), in the frames sh (NULL: plain, with the offsets frac); the smallest
 * coding wins, its size goes to *size. In frames of the details the L1 is the lead axis's, the only one the
 * weight predicts. cm is left as it was. quick: take the L1-best weights without trial coding (the scheme
 * search's estimate frames). */
static int choose_pred(const sl_LevelCtx *c, int levelClass, const int32_t *coef, const sl_CoefModels *cm,
                       sl_CoefModels *trial, const sl_Shear *sh, const int32_t *frac, uint8_t *buf, size_t cap,
                       int quick, size_t *size) {
  int best = 0;
  size_t bestN = SIZE_MAX;
  int types = c->typeSplit < c->end ? 2 : 1;
  for (int t = 0; t < types; t++) {
    double l1[SL_PRED_MAX + 1];
    residual_l1(c, coef, sh && sh->form == SL_FORM_DETAIL ? sh->lead : NULL, t, l1);
    int qBest = 0;
    for (int q = 1; q <= SL_PRED_MAX; q++)
      if (l1[q] < l1[qBest]) qBest = q;
    int base = best;
    if (quick) {
      best = (base & ~(15 << (4 * t))) | (qBest << (4 * t));
      continue;
    }
    for (int q = qBest - 1; q <= qBest + 1; q++) {
      if (q < 0 || q > SL_PRED_MAX) continue;
      int pred = (base & ~(15 << (4 * t))) | (q << (4 * t));
      copy_sets(trial, cm, sh, frac);
      size_t n = code_level(c, levelClass, coef, trial, pred, sh, frac, buf, cap);
      if (n && n < bestN) {
        bestN = n;
        best = pred;
      }
    }
  }
  *size = bestN; /* the size of the coding with the weights chosen (SIZE_MAX: not trial coded) */
  return best;
}

/* plan: the plan that made coef (NULL without levels): the base coefficients are predicted in its base slots'
 * scales. Returns 0 on failure (memory): the raw block is written instead. */
static size_t code_base(const mesh_Hier *h, const int32_t *coef, const lift_Plan *plan, uint8_t *buf, size_t cap) {
  sl_BaseModels bm;
  sl_initBaseModels(&bm);
  ent_Enc e;
  ent_encInit(&e, buf, cap);
  const lift_Csr *f = &h->baseFaces;
  sl_PredLists pl;
  if (sl_predInit(&pl, h->nVerts[0]) != SL_OK) return 0; /* 0: the raw block is written instead */
  uint32_t next = 0;
  int lastNew = 0; /* the previous face's last corner was new */
  for (uint32_t i = 0; i < f->rows; i++) {
    uint32_t b = f->start[i], n = f->start[i + 1] - b;
    ent_encUInt(&e, &bm.degree, n - 3);
    uint32_t j = 0;
    int gate1 = 0; /* the gate is edge 1 of the previous face (the strip went straight on) */
    if (i > 0) { /* gate: corners 0, 1 are edge u (corner u -> u + 1) of the previous face, reversed */
      uint32_t pb = f->start[i - 1], pn = b - pb;
      int u = -1;
      for (uint32_t k = 0; k < pn && u < 0; k++)
        if (f->idx[pb + k] == f->idx[b + 1] && f->idx[pb + (k + 1) % pn] == f->idx[b]) u = (int)k;
      ent_encBit(&e, &bm.inPrev[lastNew], u >= 0);
      if (u >= 0) {
        ent_encUInt(&e, &bm.prevIndex[lastNew], (uint32_t)u);
        j = 2;
      }
      gate1 = u == 1;
    }
    lastNew = 0;
    for (; j < n; j++) { /* first appearance numbering: a vertex not seen yet is `next` */
      uint32_t v = f->idx[b + j];
      ent_encBit(&e, &bm.isNew[j == 0 ? 0 : 1 + gate1], v == next);
      lastNew = v == next;
      if (v == next) {
        next++;
        continue;
      }
      int u = -1;
      if (j > 0) { /* along the boundary after corner j - 1 ... */
        u = sl_openFind(&pl, 0, f->idx[b + j - 1], v);
        ent_encBit(&e, &bm.inPred, u >= 0);
        if (u >= 0) ent_encUInt(&e, &bm.predIndex, (uint32_t)u);
      }
      if (u < 0 && j == n - 1) { /* ... or, for the last corner, before corner 0 */
        u = sl_openFind(&pl, 1, f->idx[b], v);
        ent_encBit(&e, &bm.inSucc, u >= 0);
        if (u >= 0) ent_encUInt(&e, &bm.succIndex, (uint32_t)u);
      }
      if (u < 0) ent_encUInt(&e, &bm.oldIndex, next - 1 - v);
    }
    if (sl_predAddFace(&pl, f->idx + b, n) != SL_OK) {
      sl_predFree(&pl);
      return 0;
    }
  }
  sl_predFree(&pl);
  double *scale = plan ? malloc(((size_t)h->nVerts[0] + 1) * sizeof *scale) : NULL;
  if (plan && !scale) return 0;
  if (plan) lift_levelScale(plan, 0, scale);
  sl_BasePred bp;
  if (sl_buildBasePred(&bp, h->nVerts[0], f->rows, f->start, f->idx) != SL_OK) {
    free(scale);
    return 0;
  }
  for (uint32_t s = 0; s < h->nVerts[0]; s++) {
    int32_t pred[3];
    sl_basePredict(&bp, s, coef, scale, pred);
    for (int a = 0; a < 3; a++) /* |coef|, |pred| <= 2^30: no overflow */
      ent_encSInt(&e, &bm.coord[a], (int32_t)((int64_t)coef[3 * (size_t)s + a] - pred[a]));
  }
  sl_freeBasePred(&bp);
  free(scale);
  size_t n;
  return ent_encFinish(&e, &n) == ENT_OK ? n : 0;
}

static size_t raw_base(const mesh_Hier *h, const int32_t *coef, uint8_t *buf, size_t cap) {
  const lift_Csr *f = &h->baseFaces;
  size_t need = f->rows + 4 * (size_t)f->start[f->rows] + 12 * (size_t)h->nVerts[0], n = 0;
  if (need > cap) return 0;
  for (uint32_t i = 0; i < f->rows; i++) {
    buf[n++] = (uint8_t)(f->start[i + 1] - f->start[i]);
    for (uint32_t k = f->start[i]; k < f->start[i + 1]; k++, n += 4) sl_put32(buf + n, f->idx[k]);
  }
  for (size_t i = 0; i < 3 * (size_t)h->nVerts[0]; i++, n += 4) sl_put32(buf + n, (uint32_t)coef[i]);
  return n;
}

/* FORMAT.md#blocks: varint payload size, mode byte, payload, CRC-32 of mode byte and payload. */
static void write_block(enc_Out *o, int mode, const uint8_t *payload, size_t n) {
  uint8_t m = (uint8_t)mode;
  out_varint(o, (uint32_t)n);
  size_t at = o->pos;
  out_bytes(o, &m, 1);
  out_bytes(o, payload, n);
  uint8_t c[4];
  if (!o->overflow) sl_put32(c, sl_crc32(o->p + at, n + 1));
  else memset(c, 0, 4);
  out_bytes(o, c, 4);
}

/* ---- scheme selection and analysis -------------------------------------------------------------------- */
static int candidates(int topo, int out[8]) {
  int n = 0;
  if (topo == LIFT_TOPO_QUAD) {
    static const int q[] = {SL_SCHEME_INTERP_QUAD, SL_SCHEME_CUBIC, SL_SCHEME_CATMULL_CLARK, SL_SCHEME_QUINTIC,
                            SL_SCHEME_LINEAR};
    for (size_t i = 0; i < sizeof q / sizeof q[0]; i++) out[n++] = q[i];
  } else if (topo == LIFT_TOPO_TRI) {
    out[n++] = SL_SCHEME_INTERP_TRI;
    out[n++] = SL_SCHEME_LOOP;
  } else {
    out[n++] = SL_SCHEME_INTERP_DUAL;
    out[n++] = SL_SCHEME_DOO_SABIN;
  }
  return n;
}

/* A plan over steps 0..steps-1 of h with the given schemes. */
static int make_plan(lift_Plan **plan, const mesh_Hier *h, int steps, const int *scheme) {
  lift_Scheme s[SL_MAX_LEVELS];
  for (int k = 0; k < steps; k++) s[k] = (lift_Scheme)scheme[k];
  return lift_planCreate(plan, h->lev, steps, s);
}

/* The final analysis: st->coef = the transform of pos (slot order) with st->scheme at every level. */
static int transform(enc_State *st, const int32_t *pos, char *why, size_t whyCap) {
  const mesh_Hier *h = &st->h;
  memcpy(st->coef, pos, 3 * (size_t)h->nVerts[h->levels] * sizeof *pos);
  lift_Plan *pl = NULL;
  int rc = make_plan(&pl, h, h->levels, st->scheme);
  if (rc != LIFT_OK) {
    sl_setWhy(why, whyCap, "cannot plan the transform (%s)", rc == LIFT_ERR_MEMORY ? "out of memory" : "unsupported mesh");
    return rc == LIFT_ERR_MEMORY ? SL_ERR_MEMORY : SL_ERR_TOPOLOGY;
  }
  rc = lift_analyze(pl, st->coef);
  lift_planFree(st->plan);
  st->plan = pl; /* write_frame synthesizes with it */
  /* int32 is the transform's limit, +-2^30 the format's (quintic at L >= 2 can land in between) */
  for (size_t i = 0; rc == LIFT_OK && i < 3 * (size_t)h->nVerts[h->levels]; i++)
    if (st->coef[i] > SL_MAX_COEF || st->coef[i] < -SL_MAX_COEF) rc = LIFT_ERR_RANGE;
  if (rc != LIFT_OK) {
    sl_setWhy(why, whyCap, "the lifting transform left the coefficient range of the format (coordinates too large)");
    return SL_ERR_RANGE;
  }
  return SL_OK;
}

/* Scheme per level. A fixed scheme, or with SL_SCHEME_AUTO greedily from the finest level down: each
 * step takes the candidate whose details code smallest with fresh models. The estimate runs each step
 * with a plan over the coarser steps only (scale-tracked schemes then see unit scales at that level);
 * the final transform uses the exact plan. */
static int choose_schemes(enc_State *st, const sl_cParams *p, const int32_t *pos, char *why, size_t whyCap) {
  mesh_Hier *h = &st->h;
  int L = h->levels;
  int cand[8], nc = 0;
  if (p->scheme != SL_SCHEME_AUTO) {
    if (sl_topologyOfScheme(p->scheme) != (int)h->topo) {
      sl_setWhy(why, whyCap, "scheme %s does not run on the detected %s hierarchy", sl_schemeName(p->scheme),
                h->topo == LIFT_TOPO_QUAD ? "quad" : h->topo == LIFT_TOPO_TRI ? "triangle" : "dual");
      return SL_ERR_PARAM;
    }
    for (int k = 0; k < L; k++) st->scheme[k] = p->scheme;
    return SL_OK;
  }
  nc = candidates(h->topo, cand);
  size_t n3 = 3 * (size_t)h->nVerts[L], scratchCap = 16 + 12 * (size_t)h->nVerts[L];
  int32_t *work = malloc(n3 * sizeof *work), *trial = malloc(n3 * sizeof *trial);
  uint8_t *scratch = malloc(scratchCap);
  sl_CoefModels *cm = malloc(sizeof *cm);
  int rc = SL_OK, usable[8] = {0};
  for (int i = 0; i < nc; i++) usable[i] = 1;
  if (!work || !trial || !scratch || !cm) { rc = SL_ERR_MEMORY; goto done; }
  memcpy(work, pos, n3 * sizeof *work);
  for (int k = L - 1; k >= 0; k--) {
    size_t bestSize = SIZE_MAX;
    int best = -1;
    lift_Plan *bestPlan = NULL;
    sl_LevelCtx c;
    if (sl_buildLevelCtx(&c, &h->lev[k], h->nVerts[0]) != SL_OK) { rc = SL_ERR_MEMORY; goto done; }
    for (int i = 0; i < nc; i++) {
      if (!usable[i]) continue;
      int sc[SL_MAX_LEVELS];
      for (int j = 0; j <= k; j++) sc[j] = cand[i];
      lift_Plan *pl = NULL;
      int prc = make_plan(&pl, h, k + 1, sc);
      if (prc == LIFT_ERR_MEMORY) { sl_freeLevelCtx(&c); rc = SL_ERR_MEMORY; goto done; }
      if (prc != LIFT_OK) { usable[i] = 0; continue; } /* e.g. not built, or a valence it refuses */
      memcpy(trial, work, 3 * (size_t)h->nVerts[k + 1] * sizeof *trial);
      size_t size = SIZE_MAX - 1;
      if (lift_analyzeStep(pl, k, trial) == LIFT_OK) {
        /* without and with full-weight neighbour prediction: approximating schemes need the latter */
        /* rounding offsets as the decoder gets them: trial's coarse slots hold level k's values; work's edge
         * points already are the final ones, which sl_fracFaces stores there again */
        sl_Frac fr = {NULL, NULL, NULL, 0};
        if (sl_fracEdges(&fr, pl, h, k + 1, trial) != SL_OK) { lift_planFree(pl); sl_freeLevelCtx(&c); rc = SL_ERR_MEMORY; goto done; }
        sl_fracFaces(&fr, pl, h, k + 1, work, trial);
        for (int pred = 0; pred <= 0x88; pred += 0x88) {
          sl_initCoefModels(cm);
          size_t n = code_level(&c, sl_levelClass(k + 1, L), trial, cm, pred, NULL, fr.frac, scratch, scratchCap);
          if (n && n < size) size = n;
        }
        sl_freeFrac(&fr);
        if (k == 0) { /* the coarsest step also makes the base coefficients: count their block too */
          size_t nb = code_base(h, trial, pl, scratch, scratchCap); /* in this estimate's base scales */
          size = nb && size < SIZE_MAX / 2 ? size + nb : SIZE_MAX - 1;
        }
      }
      if (size < bestSize) {
        bestSize = size;
        best = i;
        lift_planFree(bestPlan);
        bestPlan = pl;
      } else {
        lift_planFree(pl);
      }
    }
    sl_freeLevelCtx(&c);
    if (best < 0) {
      sl_setWhy(why, whyCap, "no wavelet scheme available for this hierarchy");
      rc = SL_ERR_TOPOLOGY;
      goto done;
    }
    st->scheme[k] = cand[best];
    lift_analyzeStep(bestPlan, k, work);
    lift_planFree(bestPlan);
  }
done:
  free(work);
  free(trial);
  free(scratch);
  free(cm);
  return rc;
}

/* ---- detection and canonical numbering ------------------------------------------------------------- */
static int mesh_rc(int rc) {
  switch (rc) {
    case MESH_ERR_MEMORY: return SL_ERR_MEMORY;
    case MESH_ERR_LIMIT: return SL_ERR_LIMIT;
    case MESH_ERR_INVALID: return SL_ERR_INVALID_MESH;
    case MESH_ERR_NOSTRUCT: return SL_ERR_TOPOLOGY;
    default: return SL_ERR_PARAM;
  }
}

static int prepare(enc_State *st, const sl_Mesh *m, const sl_cParams *p, char *why, size_t whyCap) {
  mesh_Mesh view;
  memset(&view, 0, sizeof view);
  view.nv = m->vertexCount;
  view.nf = m->faceCount;
  view.ipos = m->pos;
  view.faceStart = m->faceStart;
  view.faceIdx = m->faceIndex;
  mesh_Err err = {{0}};
  int rc = mesh_validate(&view, 0, &err);
  if (rc < 0) {
    sl_setWhy(why, whyCap, "invalid mesh: %s", err.msg);
    return SL_ERR_INVALID_MESH;
  }
  mesh_Detect d;
  memset(&d, 0, sizeof d);
  int maxL = p->maxLevels < SL_MAX_LEVELS ? p->maxLevels : SL_MAX_LEVELS;
  int topo = p->topology;
  if (topo == SL_TOPO_ANY && p->scheme != SL_SCHEME_AUTO) topo = sl_topologyOfScheme(p->scheme);
  rc = mesh_detect(&d, &view, topo, maxL, &err);
  if (rc < 0) {
    sl_setWhy(why, whyCap, "%s", err.msg);
    mesh_freeDetect(&d);
    return mesh_rc(rc);
  }
  if (d.levels == 0) {
    sl_setWhy(why, whyCap, "no subdivision connectivity: %s", err.msg[0] ? err.msg : "no level found");
    mesh_freeDetect(&d);
    return SL_ERR_TOPOLOGY;
  }
  /* canonical base numbering: vertices by first appearance in the base faces (FORMAT.md#base-block) */
  uint32_t bnv = d.baseNv, *ren = malloc((size_t)bnv * sizeof *ren);
  uint32_t nh = d.baseFaceStart[d.baseNf];
  uint32_t *idx = malloc((size_t)nh * sizeof *idx + 1);
  if (!ren || !idx) {
    free(ren);
    free(idx);
    mesh_freeDetect(&d);
    return SL_ERR_MEMORY;
  }
  for (uint32_t v = 0; v < bnv; v++) ren[v] = LIFT_NONE;
  uint32_t next = 0;
  for (uint32_t k = 0; k < nh; k++) {
    uint32_t v = d.baseFaceIdx[k];
    if (ren[v] == LIFT_NONE) ren[v] = next++;
    idx[k] = ren[v];
  }
  rc = mesh_buildHier(&st->h, d.topo, d.levels, bnv, d.baseNf, d.baseFaceStart, idx, 0, &err);
  free(idx);
  if (rc < 0 || next != bnv) {
    sl_setWhy(why, whyCap, "cannot rebuild the detected hierarchy: %s", err.msg);
    free(ren);
    mesh_freeDetect(&d);
    return rc < 0 ? mesh_rc(rc) : SL_ERR_TOPOLOGY;
  }
  st->vertSlot = d.vertSlot;
  st->faceSlot = d.faceSlot;
  st->faceRot = d.faceRot;
  d.vertSlot = NULL;
  d.faceSlot = NULL;
  d.faceRot = NULL;
  mesh_freeDetect(&d);
  st->inputNv = m->vertexCount;
  st->inputNf = m->faceCount;
  for (uint32_t i = 0; i < m->vertexCount; i++)
    if (st->vertSlot[i] < bnv) st->vertSlot[i] = ren[st->vertSlot[i]];
  free(ren);
  int L = st->h.levels;
  if (st->h.nVerts[L] != m->vertexCount || st->h.nFaces[L] != m->faceCount) {
    sl_setWhy(why, whyCap, "internal error: detected hierarchy does not cover the mesh");
    return SL_ERR_TOPOLOGY;
  }
  size_t n3 = 3 * (size_t)m->vertexCount;
  st->coef = malloc(n3 * sizeof *st->coef);
  if (!st->coef) return SL_ERR_MEMORY;
  for (uint32_t i = 0; i < m->vertexCount; i++)
    memcpy(st->coef + 3 * (size_t)st->vertSlot[i], m->pos + 3 * (size_t)i, 3 * sizeof(int32_t));
  return SL_OK;
}

/* Order-0 entropy in bytes of n values, one histogram (sorting a copy). */
static int cmp_i32(const void *a, const void *b) {
  int32_t x = *(const int32_t *)a, y = *(const int32_t *)b;
  return (x > y) - (x < y);
}
/* Order-0 entropy of v in bytes (the paper's measure, for sl_encodeInfo). Values in [-2^15, 2^15) are counted
 * in a table, the rare others sorted; the counts are summed in value order either way. */
static double order0_bytes(const int32_t *v, size_t n) {
  enum { H = 1 << 15 };
  uint32_t *hist = calloc(2 * H, sizeof *hist);
  int32_t *far = malloc(n * sizeof *far + 1);
  if (!hist || !far) {
    free(hist), free(far);
    return 0;
  }
  size_t nf = 0;
  for (size_t i = 0; i < n; i++) {
    if (v[i] >= -H && v[i] < H) hist[v[i] + H]++;
    else far[nf++] = v[i];
  }
  qsort(far, nf, sizeof *far, cmp_i32);
  double bits = 0;
  size_t i = 0, j;
  for (; i < nf && far[i] < 0; i = j) { /* below -2^15 */
    for (j = i; j < nf && far[j] == far[i]; j++) {}
    bits -= (double)(j - i) * log2((double)(j - i) / (double)n);
  }
  for (size_t k = 0; k < 2 * H; k++)
    if (hist[k]) bits -= (double)hist[k] * log2((double)hist[k] / (double)n);
  for (; i < nf; i = j) { /* 2^15 and above */
    for (j = i; j < nf && far[j] == far[i]; j++) {}
    bits -= (double)(j - i) * log2((double)(j - i) / (double)n);
  }
  free(hist), free(far);
  return bits / 8;
}

/* ---- frame ------------------------------------------------------------------------------------------- */
static int write_frame(enc_State *st, const sl_Mesh *m, const sl_cParams *p, enc_Out *o, sl_encodeInfo *info) {
  const mesh_Hier *h = &st->h;
  int L = h->levels;
  uint8_t hdr[SL_HEADER_MAX];
  enc_Out ho = {hdr, sizeof hdr, 0, 0};
  out_bytes(&ho, SL_MAGIC, 4);
  uint8_t fixed[4] = {SL_FORMAT_VERSION, (uint8_t)((m->hasQuant ? SL_FLAG_QUANT : 0) | (p->keepOrder ? SL_FLAG_ORDER : 0)),
                      (uint8_t)h->topo, (uint8_t)L};
  out_bytes(&ho, fixed, 4);
  for (int k = 0; k < L; k++) {
    uint8_t s = (uint8_t)st->scheme[k];
    out_bytes(&ho, &s, 1);
  }
  for (int k = 0; k <= L; k++) {
    const lift_Csr *f = mesh_hierFaces(h, k);
    out_varint(&ho, h->nVerts[k]);
    out_varint(&ho, h->nFaces[k]);
    out_varint(&ho, f->start[f->rows]);
  }
  if (m->hasQuant) {
    uint8_t q[32];
    for (int c = 0; c < 3; c++) sl_putF64(q + 8 * c, m->origin[c]);
    sl_putF64(q + 24, m->step);
    out_bytes(&ho, q, 32);
  }
  uint8_t crc[4];
  sl_put32(crc, sl_crc32(hdr, ho.pos));
  out_bytes(&ho, crc, 4);
  out_bytes(o, hdr, ho.pos);
  size_t mark = o->pos;

  size_t cap = 64 + 12 * (size_t)h->nVerts[L] + 5 * (size_t)h->baseFaces.start[h->baseFaces.rows] +
               h->baseFaces.rows + 8 * ((size_t)st->inputNv + st->inputNf);
  uint8_t *buf = malloc(cap);
  sl_CoefModels *cm = malloc(sizeof *cm), *saved = malloc(sizeof *saved);
  /* shear frames and rounding offsets need each coarser level's values: synthesize a copy level by level, as
   * the decoder does */
  const lift_Plan *plan = st->plan; /* the transform's */
  int32_t *synth = NULL;
  int rc = SL_OK;
  if (!buf || !cm || !saved) { rc = SL_ERR_MEMORY; goto done; }
  if (L > 0) {
    size_t n3 = 3 * (size_t)h->nVerts[L];
    if (!(synth = malloc(n3 * sizeof *synth))) { rc = SL_ERR_MEMORY; goto done; }
    memcpy(synth, st->coef, n3 * sizeof *synth);
  }

  /* base block: coded unless the raw form is smaller */
  size_t rawN = raw_base(h, st->coef, buf, cap);
  size_t codedN = code_base(h, st->coef, L ? plan : NULL, buf + rawN, cap - rawN);
  if (codedN && codedN < rawN) write_block(o, SL_BLOCK_CODED, buf + rawN, codedN);
  else write_block(o, SL_BLOCK_RAW, buf, rawN);
  if (info) info->baseBytes = o->pos - mark;

  sl_initCoefModels(cm);
  for (int j = 1; j <= st->codedLevels && !o->overflow; j++) {
    mark = o->pos;
    sl_LevelCtx c;
    if (sl_buildLevelCtx(&c, &h->lev[j - 1], h->nVerts[0]) != SL_OK) { rc = SL_ERR_MEMORY; goto done; }
    size_t raw = 12 * (size_t)(c.end - c.first), tcap = raw < cap ? raw : cap;
    /* The predictor trials get the whole scratch: they try one type's weight with the other's not chosen
     * yet, which may code larger than the final payload, so a limit there would change the choice. The final
     * payload cannot be larger than what is left of o: trial frames (o->cap = the best size so far) give up
     * there, and a frame that fits (an exact-size destination) comes out the same. */
    size_t lcap = tcap;
    if (lcap > o->cap - o->pos) lcap = o->cap - o->pos;
    /* rounding offsets of predict-only levels, from level j-1's values as the decoder has them */
    sl_Frac fr = {NULL, NULL, NULL, 0};
    if (sl_fracEdges(&fr, plan, h, j, synth) != SL_OK) { sl_freeLevelCtx(&c); rc = SL_ERR_MEMORY; goto done; }
    sl_fracFaces(&fr, plan, h, j, synth, st->coef);
    const int32_t *frac = fr.frac;
    const int lc = sl_levelClass(j, L);
    size_t plain;
    int pred = choose_pred(&c, lc, st->coef, cm, saved, NULL, frac, buf, tcap, st->quickPred, &plain);
    /* shear frames where they code smaller than plain: of the residuals with the weights above, or of the
     * details with weights of their own (they predict the lead axis only) */
    sl_Shear shear = {NULL, NULL, SL_FORM_RESIDUAL, NULL, 0}, *sh = NULL;
    if (p->shear != SL_SHEAR_OFF) {
      if (sl_buildShear(&shear, plan, h, j, synth) != SL_OK) {
        sl_freeFrac(&fr);
        sl_freeLevelCtx(&c);
        rc = SL_ERR_MEMORY;
        goto done;
      }
      sh = &shear;
      const int forced = p->shear != SL_SHEAR_AUTO;
      if (!forced && plain == SIZE_MAX) { /* not trial coded (or no trial fitted) */
        copy_sets(saved, cm, NULL, frac);
        plain = code_level(&c, lc, st->coef, saved, pred, NULL, frac, buf, tcap);
      }
      /* the forms' sizes, where the choice needs them (0: did not fit) */
      const int tryResidual = p->shear == SL_SHEAR_AUTO || p->shear == SL_SHEAR_ON;
      const int tryDetail = tryResidual || p->shear == SL_SHEAR_DETAIL;
      size_t ofResidual = 0, ofDetail = 0;
      int predD = pred;
      if (tryDetail) {
        shear.form = SL_FORM_DETAIL;
        predD = choose_pred(&c, lc, st->coef, cm, saved, sh, NULL, buf, tcap, st->quickPred, &ofDetail);
        if (ofDetail == SIZE_MAX) {
          copy_sets(saved, cm, sh, NULL);
          ofDetail = code_level(&c, lc, st->coef, saved, predD, sh, NULL, buf, tcap);
        }
        if (predD != pred && !st->quickPred) { /* the weights of the plain coding may still do better */
          copy_sets(saved, cm, sh, NULL);
          const size_t n = code_level(&c, lc, st->coef, saved, pred, sh, NULL, buf, tcap);
          if (n && (!ofDetail || n <= ofDetail)) ofDetail = n, predD = pred;
        }
      }
      if (tryResidual) {
        if (pred == 0 && predD == 0) { /* no neighbour prediction: both forms code the same bits but the form bit */
          ofResidual = ofDetail;
        } else {
          shear.form = SL_FORM_RESIDUAL;
          copy_sets(saved, cm, sh, NULL);
          ofResidual = code_level(&c, lc, st->coef, saved, pred, sh, NULL, buf, tcap);
        }
      }
      const int detail = p->shear == SL_SHEAR_DETAIL ||
                         (tryResidual && ofDetail && (!ofResidual || ofDetail <= ofResidual)); /* ties: details */
      const size_t sheared = detail ? ofDetail : ofResidual;
      if (!forced && (!sheared || (plain && plain <= sheared))) {
        sh = NULL; /* plain, with the plain coding's weights */
      } else {
        shear.form = detail ? SL_FORM_DETAIL : SL_FORM_RESIDUAL;
        if (detail) pred = predD;
      }
    }
    copy_sets(saved, cm, sh, frac); /* to undo the coding if the block goes raw */
    size_t n = code_level(&c, lc, st->coef, cm, pred, sh, frac, buf, lcap);
    memcpy(synth + 3 * (size_t)c.first, st->coef + 3 * (size_t)c.first, 12 * (size_t)(c.end - c.first));
    lift_synthesizeStep(plan, j - 1, synth); /* level j's values, for the next level's frames and offsets */
    if (info) info->levelShear[j - 1] = n && n < raw && sh ? sh->form : 0;
    if (n && n < raw) {
      write_block(o, SL_BLOCK_CODED, buf, n);
    } else { /* stored: the decoder's models do not see this level, so neither may ours */
      copy_sets(cm, saved, sh, frac);
      for (size_t i = 0; i < 3 * (size_t)(c.end - c.first); i++)
        sl_put32(buf + 4 * i, (uint32_t)st->coef[3 * (size_t)c.first + i]);
      write_block(o, SL_BLOCK_RAW, buf, raw);
    }
    sl_freeShear(&shear);
    sl_freeFrac(&fr);
    sl_freeLevelCtx(&c);
    if (info) info->levelBytes[j - 1] = o->pos - mark;
  }

  if (p->keepOrder && st->codedLevels == L && !o->overflow) { /* FORMAT.md#order-block: delta-coded permutations, raw if that is not smaller */
    mark = o->pos;
    const lift_Csr *ff = mesh_hierFaces(h, L);
    size_t raw = 4 * (size_t)st->inputNv + 5 * (size_t)st->inputNf;
    ent_Enc e;
    ent_encInit(&e, buf, raw < cap ? raw : cap);
    ent_IntModel mv, mf, mr;
    ent_intInit(&mv);
    ent_intInit(&mf);
    ent_intInit(&mr);
    int64_t prev = -1;
    for (uint32_t i = 0; i < st->inputNv; i++) {
      ent_encSInt(&e, &mv, (int32_t)((int64_t)st->vertSlot[i] - prev - 1));
      prev = st->vertSlot[i];
    }
    prev = -1;
    for (uint32_t j = 0; j < st->inputNf; j++) {
      ent_encSInt(&e, &mf, (int32_t)((int64_t)st->faceSlot[j] - prev - 1));
      prev = st->faceSlot[j];
      ent_encUInt(&e, &mr, st->faceRot[j]);
    }
    size_t n;
    if (ent_encFinish(&e, &n) == ENT_OK && n < raw) {
      write_block(o, SL_BLOCK_CODED, buf, n);
    } else {
      size_t at = 0;
      for (uint32_t i = 0; i < st->inputNv; i++, at += 4) sl_put32(buf + at, st->vertSlot[i]);
      for (uint32_t j = 0; j < st->inputNf; j++, at += 5) {
        sl_put32(buf + at, st->faceSlot[j]);
        buf[at + 4] = st->faceRot[j];
      }
      write_block(o, SL_BLOCK_RAW, buf, raw);
    }
    (void)ff;
    if (info) info->orderBytes = o->pos - mark;
  }
  if (info) {
    info->topology = (int)h->topo;
    info->levels = L;
    for (int k = 0; k < L; k++) info->scheme[k] = st->scheme[k];
    for (int k = 0; k <= L; k++) {
      info->vertexCount[k] = h->nVerts[k];
      info->faceCount[k] = h->nFaces[k];
    }
    info->headerBytes = ho.pos;
    info->totalBytes = o->pos;
    info->order0Bytes = order0_bytes(st->coef, 3 * (size_t)h->nVerts[L]);
    info->order0DetailBytes = order0_bytes(st->coef + 3 * (size_t)h->nVerts[0], 3 * (size_t)(h->nVerts[L] - h->nVerts[0]));
  }
done:
  free(buf);
  free(cm);
  free(saved);
  free(synth);
  return rc;
}

/* Frame size with st->scheme (st->coef already transformed), written into buf. */
static int frame_size(enc_State *st, const sl_Mesh *m, const sl_cParams *p, uint8_t *buf, size_t cap, size_t *n) {
  enc_Out o = {buf, cap, 0, 0};
  int rc = write_frame(st, m, p, &o, NULL);
  *n = o.overflow ? SIZE_MAX : o.pos;
  return rc;
}

/* With SL_SCHEME_AUTO the greedy choice is also measured against every single scheme for all levels, so
 * auto is never larger than the best of them; --best adds every two-scheme split (scheme A up to some
 * level, B above it). The smallest frame wins; ties keep the earlier candidate. */
/* The frame of schemes trial, if they run on this hierarchy, measured up to *bestSize (a larger frame loses:
 * measuring stops there); if smaller it becomes the best (*bestSize, best[]). 1 if it did; *rc: frame_size's. */
static int keep_smaller(enc_State *st, const sl_Mesh *m, const sl_cParams *p, const int32_t *pos, const int *trial,
                        uint8_t *buf, size_t cap, size_t *bestSize, int *best, int *rc) {
  memcpy(st->scheme, trial, sizeof st->scheme);
  if (transform(st, pos, NULL, 0) != SL_OK) return 0; /* not available here */
  size_t n;
  if ((*rc = frame_size(st, m, p, buf, *bestSize < cap ? *bestSize : cap, &n)) != SL_OK || n >= *bestSize) return 0;
  *bestSize = n;
  memcpy(best, trial, sizeof st->scheme);
  return 1;
}

static int refine_choice(enc_State *st, const sl_Mesh *m, const sl_cParams *p, const int32_t *pos, char *why,
                         size_t whyCap) {
  int L = st->h.levels, cand[8], nc = candidates(st->h.topo, cand);
  size_t cap = sl_compressBound(m), bestSize;
  uint8_t *buf = malloc(cap);
  if (!buf) return SL_ERR_MEMORY;
  int best[SL_MAX_LEVELS], trial[SL_MAX_LEVELS];
  memcpy(best, st->scheme, sizeof best);
  int rc = frame_size(st, m, p, buf, cap, &bestSize);
  for (int a = 0; a < nc && rc == SL_OK; a++)
    for (int b = 0; b < nc && rc == SL_OK; b++) {
      if (b != a && !p->best) continue;
      for (int split = a == b ? L : 1; split <= L && rc == SL_OK; split++) { /* levels < split use a, the rest b */
        for (int k = 0; k < L; k++) trial[k] = k < split ? cand[a] : cand[b];
        keep_smaller(st, m, p, pos, trial, buf, cap, &bestSize, best, &rc);
      }
    }
  /* auto: the greedy step sees only its own level's cost, while a scheme also changes the coarser levels it
   * leaves (an approximating scheme smooths them, an interpolating one does not). So, from the finest split
   * down: the steps below k0 take each scheme in turn, the others keep the choice so far. The details, shear
   * frames and rounding offsets of the levels above k0 do not depend on the steps below k0 (they come from the
   * finer analysis); only their models' history does. So the trials are ranked coding levels 1..k0 + 1 with
   * estimated predictor bytes, a heuristic: a winner that changes the choice is measured whole and kept only if
   * the frame is smaller. */
  if (rc == SL_OK && !p->best && L >= 2) {
    int cur[SL_MAX_LEVELS];
    memcpy(cur, best, sizeof cur);
    for (int k0 = L - 1; k0 >= 1 && rc == SL_OK; k0--) {
      size_t rankBest = SIZE_MAX;
      int pick[SL_MAX_LEVELS];
      memcpy(pick, cur, sizeof pick);
      st->codedLevels = k0 + 1;
      st->quickPred = 1;
      for (int a = -1; a < nc && rc == SL_OK; a++) { /* a = -1: the choice so far */
        for (int k = 0; k < L; k++) trial[k] = a < 0 || k >= k0 ? cur[k] : cand[a];
        if (a >= 0 && !memcmp(trial, cur, (size_t)L * sizeof *trial)) continue;
        keep_smaller(st, m, p, pos, trial, buf, cap, &rankBest, pick, &rc);
      }
      st->codedLevels = L;
      st->quickPred = 0;
      if (rc != SL_OK || !memcmp(pick, cur, (size_t)L * sizeof *pick)) continue;
      if (keep_smaller(st, m, p, pos, pick, buf, cap, &bestSize, best, &rc)) memcpy(cur, pick, sizeof cur);
    }
  }
  /* auto: the finest step, by far the largest, once more with each scheme over the coarser choice made since
   * (the greedy step measured it before that choice; liver quad 12 bits: cc, cc, cc -> cc, cc, interp-quad) */
  for (int a = 0; rc == SL_OK && !p->best && L >= 2 && a < nc; a++) { /* L = 1: the single schemes above */
    memcpy(trial, best, sizeof trial);
    if (trial[L - 1] == cand[a]) continue;
    trial[L - 1] = cand[a];
    keep_smaller(st, m, p, pos, trial, buf, cap, &bestSize, best, &rc);
  }
  free(buf);
  if (rc != SL_OK) return rc;
  memcpy(st->scheme, best, sizeof best);
  return transform(st, pos, why, whyCap);
}

int sl_compress(void *dst, size_t dstCap, size_t *dstSize, const sl_Mesh *m, const sl_cParams *p,
                sl_encodeInfo *info, char *why, size_t whyCap) {
  sl_cParams def;
  if (!p) {
    sl_defaultCParams(&def);
    p = &def;
  }
  if (why && whyCap) why[0] = 0;
  if (info) memset(info, 0, sizeof *info);
  if (!dst || !dstSize || !m || !m->pos || !m->faceStart || !m->faceIndex || m->vertexCount == 0 ||
      m->faceCount == 0) {
    sl_setWhy(why, whyCap, "empty mesh or missing buffers");
    return SL_ERR_PARAM;
  }
  if (p->scheme < 0 || (p->scheme != SL_SCHEME_AUTO && !sl_topologyOfScheme(p->scheme)) || p->topology < 0 ||
      p->topology > SL_TOPO_DUAL || p->maxLevels < 1 || p->shear < SL_SHEAR_AUTO || p->shear > SL_SHEAR_DETAIL) {
    sl_setWhy(why, whyCap, "invalid parameters");
    return SL_ERR_PARAM;
  }
  if (lift_checkRange(m->pos, m->vertexCount) != LIFT_OK) {
    sl_setWhy(why, whyCap, "coordinates must lie within +-%d", SL_MAX_COORD);
    return SL_ERR_RANGE;
  }
  enc_State st;
  memset(&st, 0, sizeof st);
  int32_t *pos = NULL;
  enc_Out o = {dst, dstCap, 0, 0};
  int rc = prepare(&st, m, p, why, whyCap);
  if (rc == SL_OK) {
    size_t n3 = 3 * (size_t)st.h.nVerts[st.h.levels];
    pos = malloc(n3 * sizeof *pos);
    if (!pos) rc = SL_ERR_MEMORY;
    else memcpy(pos, st.coef, n3 * sizeof *pos);
  }
  st.codedLevels = st.h.levels;
  if (rc == SL_OK) rc = choose_schemes(&st, p, pos, why, whyCap);
  if (rc == SL_OK) rc = transform(&st, pos, why, whyCap);
  if (rc == SL_OK && p->scheme == SL_SCHEME_AUTO) rc = refine_choice(&st, m, p, pos, why, whyCap);
  if (rc == SL_OK) rc = write_frame(&st, m, p, &o, info);
  if (rc == SL_OK && o.overflow) {
    sl_setWhy(why, whyCap, "destination buffer too small (%zu bytes)", dstCap);
    rc = SL_ERR_DST_SMALL;
  }
  free(pos);
  if (rc == SL_OK) *dstSize = o.pos;
  else if (why && whyCap && !why[0]) sl_setWhy(why, whyCap, "%s", sl_errorName(rc));
  enc_free(&st);
  return rc;
}

int sl_compressAlloc(void **dst, size_t *dstSize, const sl_Mesh *m, const sl_cParams *p, sl_encodeInfo *info,
                     char *why, size_t whyCap) {
  if (!dst || !dstSize) return SL_ERR_PARAM;
  *dst = NULL;
  size_t cap = sl_compressBound(m);
  uint8_t *buf = cap ? malloc(cap) : NULL;
  if (!buf) {
    sl_setWhy(why, whyCap, cap ? "out of memory" : "empty mesh");
    return cap ? SL_ERR_MEMORY : SL_ERR_PARAM;
  }
  int rc = sl_compress(buf, cap, dstSize, m, p, info, why, whyCap);
  if (rc != SL_OK) {
    free(buf);
    return rc;
  }
  uint8_t *shrunk = realloc(buf, *dstSize ? *dstSize : 1);
  *dst = shrunk ? shrunk : buf;
  return SL_OK;
}
