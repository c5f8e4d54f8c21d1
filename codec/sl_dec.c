/* sl_dec.c -- the decoder: frame header, progressive level-by-level decoding, one-shot decoding.
 * Every count is checked before it sizes an allocation; every block is CRC-checked before it is
 * decoded; the range decoder never reads outside its block. docs/FORMAT.md is the specification. */
#define _GNU_SOURCE /* pthreads, sysconf; sched_getaffinity on Linux */
#include <math.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdatomic.h>
#include <time.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "sl_internal.h"

/* Coefficients beyond this cannot come from a valid encoder (inputs are within 2^24); rejecting them
 * keeps every synthesis intermediate far from int32/int64 limits. */

enum { ST_HEADER, ST_BASE, ST_LEVEL, ST_ORDER, ST_DONE, ST_ERROR };

struct sl_DCtx_s {
  sl_dParams dp;
  uint8_t *buf;          /* the bytes fed (progressive decoding)                                */
  const uint8_t *in;     /* what is parsed: buf, or the caller's buffer in one-shot decoding     */
  size_t len, cap, pos;  /* bytes fed, capacity, parse position                                 */
  size_t maxFrame;       /* no valid frame with this header is longer                           */
  int state, err;
  sl_frameInfo fi;
  mesh_Hier h;
  lift_Plan *plan;
  int32_t *coef, *xyz;   /* decoded coefficients (contexts read these) and the synthesis state   */
  size_t n3;             /* their length, 3 V_L (also the preview's): kept, since fi may be a rejected header's */
  double *preview;       /* allocated on first use; one-shot decoding needs none                */
  int noPreview;
  sl_CoefModels *cm;     /* zeroed (fresh) a level class of a set at a time, on first use: zero_models */
  uint8_t cmZeroed[SL_CTX_SETS][SL_CTX_LEVELS];
  int ready;             /* level whose mesh sl_nextLevel returns next, -1 if none              */
  int decoded;           /* levels fully decoded so far (0 = none, 1 = base, ...)               */
  uint32_t *vertSlot, *faceSlot;
  uint8_t *faceRot;
  struct dec_Finisher *fin; /* the thread finishing the plan's deferred steps, or NULL              */
  struct dec_Helper *help;  /* the thread computing shear frames and final values beside, or NULL   */
  int noHelper;             /* it could not start: do not try again                                */
  lift_Pool pool;           /* the large arrays of the previous stream, for the next (sl_resetDCtx)   */
};

/* ---- the plan's deferred steps ---------------------------------------------------------------------
 * The plan is created deferred (lift_planCreateDeferred): Loop's update weights, most of a Loop plan's
 * set-up, are only needed to synthesize their level. With a second thread, that thread builds them, coarse
 * level first, while this one decodes; a level's synthesis that finds its step unfinished joins in
 * (lift_planFinish shares a step's work between its callers). With one thread, each step is built just before
 * its synthesis. The tables, hence the output, are the same either way. */
typedef struct dec_Finisher {
  pthread_t thread;
  pthread_mutex_t mu;
  pthread_cond_t cv;       /* broadcast after each step the thread has worked on                  */
  lift_Plan *plan;
  int levels;
} dec_Finisher;

/* Once sl_freeDCtx cancels the plan, every remaining lift_planFinish returns at once. */
static void *finisher_main(void *arg) {
  dec_Finisher *f = arg;
  for (int k = 0; k < f->levels; k++) {
    (void)lift_planFinish(f->plan, k); /* the decoding thread sees the result through lift_planStatus */
    pthread_mutex_lock(&f->mu);
    pthread_cond_broadcast(&f->cv);
    pthread_mutex_unlock(&f->mu);
  }
  return NULL;
}

/* CPUs this thread may run on (its affinity mask, which cgroup and taskset limits narrow), else those online. */
static long usable_cpus(void) {
#if defined(__linux__) && defined(CPU_COUNT)
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return CPU_COUNT(&set);
#endif
  return sysconf(_SC_NPROCESSORS_ONLN);
}

/* Below this many edges in unfinished steps a thread costs more to start and join than it saves. */
enum { DEC_THREAD_MIN_EDGES = 4096 };

/* Start the thread if a step is unfinished and a thread is wanted: threads >= 2 asks for one; by default, one
 * when there are two CPUs to use and enough work (if it cannot start, need_step does the work on this thread).
 * Library threads take no signals: all are blocked in it. */
static void start_finisher(sl_DCtx *d) {
  int L = d->h.levels;
  uint64_t edges = 0, pending = 0;
  for (int k = 0; k < L; k++)
    if (lift_planStatus(d->plan, k) == LIFT_BUSY) edges += d->h.lev[k].ne, pending++;
  if (!pending || d->dp.threads == 1 || (d->dp.threads <= 0 && (edges < DEC_THREAD_MIN_EDGES || usable_cpus() < 2)))
    return;
  dec_Finisher *f = calloc(1, sizeof *f);
  if (!f) return;
  f->plan = d->plan;
  f->levels = L;
  if (pthread_mutex_init(&f->mu, NULL) != 0) { free(f); return; }
  if (pthread_cond_init(&f->cv, NULL) != 0) { pthread_mutex_destroy(&f->mu); free(f); return; }
  sigset_t all, old;
  sigfillset(&all);
  const int masked = pthread_sigmask(SIG_SETMASK, &all, &old) == 0; /* the new thread inherits the mask */
  const int started = pthread_create(&f->thread, NULL, finisher_main, f) == 0;
  if (masked) pthread_sigmask(SIG_SETMASK, &old, NULL);
  if (!started) {
    pthread_cond_destroy(&f->cv);
    pthread_mutex_destroy(&f->mu);
    free(f);
    return;
  }
  d->fin = f;
}

/* Join the finisher once it returns by itself (every step complete); stop_finisher cancels it first. */
static void join_finisher(sl_DCtx *d) {
  dec_Finisher *f = d->fin;
  if (!f) return;
  pthread_join(f->thread, NULL);
  pthread_cond_destroy(&f->cv);
  pthread_mutex_destroy(&f->mu);
  free(f);
  d->fin = NULL;
}

static void stop_finisher(sl_DCtx *d) {
  if (!d->fin) return;
  lift_planCancel(d->plan); /* the step in progress stops within a chunk, later ones do not start */
  join_finisher(d);
}

/* ---- the level helper --------------------------------------------------------------------------------
 * A level coded in shear frames (FORMAT.md#normal-shear) needs its slots' frames, computed from level j-1's
 * values, before their residuals can be decoded; on a predict-only level (interp-quad, interp-tri) each slot's
 * final value is its detail plus a prediction from level j-1 (edge points) or from the level's edge points (face
 * points). With a second thread, on such levels when they are large (help_worth), the helper computes the
 * frames ahead of the decoding thread, chunk by chunk, then the final values behind it, while this thread
 * range-decodes. Both run the same functions on the same values as the one-thread
 * path (lift_shearRange, lift_predictRange), so the output is the same.
 * Sharing: the decoding thread writes coef (detail slots, in order) and publishes how many are final in
 * `decoded` (release); the helper writes lead/ratio and publishes `frames` (release), and writes xyz's detail
 * slots of the level, which the decoding thread does not touch until the level is done (`done`, under mu). */
enum { DEC_HELP_CHUNK = 256 };

typedef struct dec_Helper {
  pthread_t thread;
  pthread_mutex_t mu;
  pthread_cond_t cv;
  int job, done, status;   /* under mu: 1 = a level posted, -1 = quit; the posted level is finished; its rc */
  /* the posted level: written by the decoding thread before posting */
  const lift_Plan *plan;
  const mesh_Hier *h;
  int k;                   /* the step: level k+1 from level k                                     */
  int32_t *xyz;
  const int32_t *coef;
  uint8_t *lead;
  int16_t *ratio;
  const lift_ShearState *st; /* the level's vertex normals (lift_shearBegin, on the decoding thread)        */
  int64_t *pred;             /* scratch for DEC_HELP_CHUNK predictions: the helper allocates nothing, so that */
  int32_t *frac;             /* no free() of its makes the kernel interrupt the decoding thread's CPU      */
  /* each counter on its own cache line: the helper writes `frames`, the decoding thread `decoded` and `stop` */
  char pad0[64];
  _Atomic uint32_t frames;  /* detail slots whose frames are written                                */
  char pad1[64];
  _Atomic uint32_t decoded; /* detail slots whose coefficients are final                            */
  _Atomic int stop;         /* the decoding thread gives up on the level (corrupt input)            */
  char pad2[64];
} dec_Helper;

/* Wait until the decoding thread has published `need` decoded slots; 0, or 1 if it gave up on the level. The
 * helper is rarely on the critical path here (it trails): it sleeps 20 us between looks. */
static int help_waitDecoded(dec_Helper *hp, uint32_t need) {
  for (unsigned spins = 0; atomic_load_explicit(&hp->decoded, memory_order_acquire) < need; spins++) {
    if (atomic_load_explicit(&hp->stop, memory_order_relaxed)) return 1;
    if (spins > 64) {
      const struct timespec ts = {0, 20000};
      nanosleep(&ts, NULL);
    }
  }
  return 0;
}

static int help_level(dec_Helper *hp) {
  const lift_Level *lv = &hp->h->lev[hp->k];
  const uint32_t nv = lv->nv, n = lv->nFine - nv;
  for (uint32_t i = 0; i < n && !atomic_load_explicit(&hp->stop, memory_order_relaxed);) {
    const uint32_t to = n - i > DEC_HELP_CHUNK ? i + DEC_HELP_CHUNK : n;
    lift_shearRange(hp->st, lv, i, to, hp->lead, hp->ratio);
    atomic_store_explicit(&hp->frames, to, memory_order_release);
    i = to;
  }
  /* final values, group by group (face points predict from the final edge points), behind the decoding */
  int rc = SL_OK;
  const uint32_t groups[3] = {nv, nv + lv->ne, lv->nFine};
  for (int g = 0; g < (lv->topo == LIFT_TOPO_QUAD ? 2 : 1) && rc == SL_OK; g++)
    for (uint32_t from = groups[g]; from < groups[g + 1] && rc == SL_OK;) {
      const uint32_t to = groups[g + 1] - from > DEC_HELP_CHUNK ? from + DEC_HELP_CHUNK : groups[g + 1];
      if (help_waitDecoded(hp, to - nv)) break;
      if (lift_predictRange(hp->plan, hp->k, hp->xyz, from, to, hp->pred, hp->frac) != LIFT_OK) {
        rc = SL_ERR_CORRUPT;
        break;
      }
      for (size_t i = 3 * (size_t)from; i < 3 * (size_t)to; i++) /* wrapping like lift_store */
        hp->xyz[i] = (int32_t)(uint32_t)(uint64_t)(hp->coef[i] + hp->pred[i - 3 * (size_t)from]);
      from = to;
    }
  return rc;
}

static void *helper_main(void *arg) {
  dec_Helper *hp = arg;
  pthread_mutex_lock(&hp->mu);
  for (;;) {
    while (hp->job == 0) pthread_cond_wait(&hp->cv, &hp->mu);
    if (hp->job < 0) break;
    pthread_mutex_unlock(&hp->mu);
    const int rc = help_level(hp);
    pthread_mutex_lock(&hp->mu);
    hp->status = rc;
    if (hp->job > 0) hp->job = 0; /* a quit posted meanwhile stays */
    hp->done = 1;
    pthread_cond_broadcast(&hp->cv);
  }
  pthread_mutex_unlock(&hp->mu);
  return NULL;
}

/* The helper, started on first use: NULL when one thread is asked for, when only one CPU is usable, or while the
 * finisher still builds weights (one thread beside the caller at most; once it is done it is joined). */
static dec_Helper *get_helper(sl_DCtx *d) {
  if (d->help || d->noHelper) return d->help;
  if (d->dp.threads == 1 || (d->dp.threads <= 0 && usable_cpus() < 2)) {
    d->noHelper = 1;
    return NULL;
  }
  if (d->fin) {
    for (int k = 0; k < d->h.levels; k++)
      if (lift_planStatus(d->plan, k) == LIFT_BUSY) return NULL;
    join_finisher(d); /* every step is finished: it returns without being cancelled */
  }
  dec_Helper *hp = calloc(1, sizeof *hp);
  d->noHelper = 1; /* unless it starts: then one try is enough */
  if (!hp) return NULL;
  atomic_init(&hp->frames, 0);
  atomic_init(&hp->decoded, 0);
  atomic_init(&hp->stop, 0);
  hp->pred = malloc(3 * DEC_HELP_CHUNK * sizeof *hp->pred);
  hp->frac = malloc(3 * DEC_HELP_CHUNK * sizeof *hp->frac);
  int ok = hp->pred && hp->frac && pthread_mutex_init(&hp->mu, NULL) == 0;
  if (ok && pthread_cond_init(&hp->cv, NULL) != 0) {
    pthread_mutex_destroy(&hp->mu);
    ok = 0;
  }
  if (ok) {
    sigset_t all, old;
    sigfillset(&all);
    const int masked = pthread_sigmask(SIG_SETMASK, &all, &old) == 0; /* the new thread inherits the mask */
    ok = pthread_create(&hp->thread, NULL, helper_main, hp) == 0;
    if (masked) pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (!ok) {
      pthread_cond_destroy(&hp->cv);
      pthread_mutex_destroy(&hp->mu);
    }
  }
  if (!ok) {
    free(hp->pred);
    free(hp->frac);
    free(hp);
    return NULL;
  }
  d->noHelper = 0;
  return d->help = hp;
}

static void stop_helper(sl_DCtx *d) {
  dec_Helper *hp = d->help;
  if (!hp) return;
  atomic_store_explicit(&hp->stop, 1, memory_order_relaxed); /* a level in progress (none today) ends soon */
  pthread_mutex_lock(&hp->mu);
  hp->job = -1;
  pthread_cond_broadcast(&hp->cv);
  pthread_mutex_unlock(&hp->mu);
  pthread_join(hp->thread, NULL);
  pthread_cond_destroy(&hp->cv);
  pthread_mutex_destroy(&hp->mu);
  free(hp->pred);
  free(hp->frac);
  free(hp);
  d->help = NULL;
}

/* Post step k of d's plan (level k+1): frames from st into lead/ratio, then its final values. */
static void help_post(dec_Helper *hp, sl_DCtx *d, int k, const lift_ShearState *st, uint8_t *lead, int16_t *ratio) {
  hp->st = st;
  hp->plan = d->plan; /* the helper is idle (no level posted): these are this thread's to write */
  hp->h = &d->h;
  hp->k = k;
  hp->xyz = d->xyz;
  hp->coef = d->coef;
  hp->lead = lead;
  hp->ratio = ratio;
  atomic_store_explicit(&hp->frames, 0, memory_order_relaxed);
  atomic_store_explicit(&hp->decoded, 0, memory_order_relaxed);
  atomic_store_explicit(&hp->stop, 0, memory_order_relaxed);
  pthread_mutex_lock(&hp->mu); /* publishes the level's fields and the resets above */
  hp->done = 0;
  hp->job = 1;
  pthread_cond_broadcast(&hp->cv);
  pthread_mutex_unlock(&hp->mu);
}

/* Wait for the posted level; its status. */
static int help_finish(dec_Helper *hp) {
  pthread_mutex_lock(&hp->mu);
  while (!hp->done) pthread_cond_wait(&hp->cv, &hp->mu);
  const int rc = hp->status;
  pthread_mutex_unlock(&hp->mu);
  return rc;
}

/* The decoding thread's view of the frames: waits until detail slot i's frame is written (the helper computes
 * them much faster than this thread decodes, so this waits only at the start of a level: it spins, then
 * yields). */
typedef struct {
  dec_Helper *hp;
  uint32_t frames; /* known written */
} dec_Frames;
static inline void frames_wait(dec_Frames *f, uint32_t i) {
  for (unsigned spins = 0; f->hp && i >= f->frames; spins++) {
    f->frames = atomic_load_explicit(&f->hp->frames, memory_order_acquire);
    if (spins > 64 && i >= f->frames) sched_yield();
  }
}
static inline void frames_decoded(dec_Frames *f, uint32_t n) {
  if (f->hp && (n & 63) == 0) atomic_store_explicit(&f->hp->decoded, n, memory_order_release);
}

/* Step k's tables, before its synthesis: SL_OK, SL_ERR_MEMORY, or SL_ERR_CORRUPT (a hierarchy whose weights
 * cannot be built; lift_planCreate would have refused it). */
static int need_step(sl_DCtx *d, int k) {
  int rc = lift_planFinish(d->plan, k);
  if (rc == LIFT_BUSY && d->fin) { /* the other thread holds the rest of the step: it broadcasts when done */
    dec_Finisher *f = d->fin;
    pthread_mutex_lock(&f->mu);
    while ((rc = lift_planStatus(d->plan, k)) == LIFT_BUSY) pthread_cond_wait(&f->cv, &f->mu);
    pthread_mutex_unlock(&f->mu);
  }
  return rc == LIFT_OK ? SL_OK : rc == LIFT_ERR_MEMORY ? SL_ERR_MEMORY : SL_ERR_CORRUPT;
}

/* ---- header ---------------------------------------------------------------------------------------- */
static int parse_header(sl_frameInfo *fi, const uint8_t *p, size_t n, uint64_t maxVertices) {
  memset(fi, 0, sizeof *fi);
  if (n < 4) return n && memcmp(p, SL_MAGIC, n) ? SL_ERR_VERSION : SL_AGAIN;
  if (memcmp(p, SL_MAGIC, 4)) return SL_ERR_VERSION;
  if (n < 8) return SL_AGAIN;
  fi->formatVersion = p[4];
  if (p[4] != SL_FORMAT_VERSION) return SL_ERR_VERSION;
  fi->flags = p[5];
  if (p[5] & ~SL_FLAGS_KNOWN) return SL_ERR_CORRUPT;
  fi->hasQuant = (p[5] & SL_FLAG_QUANT) != 0;
  fi->keepOrder = (p[5] & SL_FLAG_ORDER) != 0;
  fi->topology = p[6];
  fi->levels = p[7];
  if (fi->topology < SL_TOPO_QUAD || fi->topology > SL_TOPO_DUAL || fi->levels > SL_MAX_LEVELS) return SL_ERR_CORRUPT;
  size_t at = 8;
  for (uint32_t k = 0; k < fi->levels; k++, at++) {
    if (at >= n) return SL_AGAIN;
    fi->scheme[k] = p[at];
    if (sl_topologyOfScheme(p[at]) != (int)fi->topology) return SL_ERR_CORRUPT;
  }
  for (uint32_t k = 0; k <= fi->levels; k++) {
    uint32_t *dst[3] = {&fi->vertexCount[k], &fi->faceCount[k], &fi->cornerCount[k]};
    for (int i = 0; i < 3; i++) {
      int r = sl_readVarint(p + at, n - at, dst[i]);
      if (r == 0) return SL_AGAIN;
      if (r < 0) return SL_ERR_CORRUPT;
      at += (size_t)r;
    }
  }
  if (fi->hasQuant) {
    if (n - at < 32) return SL_AGAIN;
    for (int c = 0; c < 3; c++) fi->origin[c] = sl_getF64(p + at + 8 * c);
    fi->step = sl_getF64(p + at + 24);
    at += 32;
  }
  if (n - at < 4) return SL_AGAIN;
  if (sl_get32(p + at) != sl_crc32(p, at)) return SL_ERR_CORRUPT;
  at += 4;
  fi->headerSize = at;
  if (fi->hasQuant && (!isfinite(fi->origin[0]) || !isfinite(fi->origin[1]) || !isfinite(fi->origin[2]) ||
                       !isfinite(fi->step) || !(fi->step > 0)))
    return SL_ERR_CORRUPT;
  if (maxVertices > UINT32_MAX) maxVertices = UINT32_MAX; /* no count exceeds it; keeps 8 * maxVertices exact */
  for (uint32_t k = 0; k <= fi->levels; k++) {
    if (fi->vertexCount[k] > maxVertices || fi->faceCount[k] > 4 * maxVertices ||
        fi->cornerCount[k] > 8 * maxVertices + 64)
      return SL_ERR_LIMIT;
    if (fi->vertexCount[k] == 0 || fi->faceCount[k] == 0 || fi->cornerCount[k] < 3 * (uint64_t)fi->faceCount[k] ||
        fi->cornerCount[k] > MESH_MAX_FACE_DEGREE * (uint64_t)fi->faceCount[k] ||
        (k > 0 && fi->vertexCount[k] <= fi->vertexCount[k - 1]))
      return SL_ERR_CORRUPT;
    /* every refined level has F_k <= 3 V_k and C_k <= 8 V_k (FORMAT.md#header): arrays sized from a header's finest
     * counts stay within a few times its vertex count */
    if (k > 0 && (fi->faceCount[k] > 3 * (uint64_t)fi->vertexCount[k] ||
                  fi->cornerCount[k] > 8 * (uint64_t)fi->vertexCount[k]))
      return SL_ERR_CORRUPT;
  }
  return SL_OK;
}

int sl_getFrameInfo(sl_frameInfo *fi, const void *src, size_t n) {
  if (!fi || (!src && n)) return SL_ERR_PARAM;
  sl_frameInfo tmp;
  int rc = parse_header(&tmp, src, n, UINT32_MAX);
  *fi = tmp;
  return rc;
}

/* Largest frame a header allows (FORMAT.md#blocks: every block no larger than its raw form). */
static size_t frame_bound(const sl_frameInfo *fi) {
  uint64_t L = fi->levels, nv = fi->vertexCount[L], nf = fi->faceCount[L];
  uint64_t b = fi->headerSize + 16 * (L + 3) + fi->faceCount[0] + 4ull * fi->cornerCount[0] +
               12ull * fi->vertexCount[0] + 12 * nv + (fi->keepOrder ? 4 * (nv + nf) + nf + 8 : 0);
  return b > SIZE_MAX ? SIZE_MAX : (size_t)b;
}

/* ---- context --------------------------------------------------------------------------------------- */
sl_DCtx *sl_createDCtx(const sl_dParams *dp) {
  sl_DCtx *d = calloc(1, sizeof *d);
  if (!d) return NULL;
  if (dp) d->dp = *dp;
  else sl_defaultDParams(&d->dp);
  if (d->dp.maxVertices == 0) d->dp.maxVertices = SL_DEFAULT_MAX_VERTICES;
  d->maxFrame = SL_HEADER_MAX;
  d->ready = -1;
  return d;
}

/* Everything of the stream in progress goes: its large arrays to the pool, the rest freed, its threads joined
 * (a new stream may want the finisher, and the two never run at once: sl_dParams.threads). */
static void drop_stream(sl_DCtx *d) {
  stop_helper(d);
  stop_finisher(d); /* before the plan and hierarchy it reads go */
  lift_planFree(d->plan);
  d->plan = NULL;
  mesh_freeHier(&d->h);
  lift_poolRelease(&d->pool, d->coef, d->n3, sizeof *d->coef);
  lift_poolRelease(&d->pool, d->xyz, d->n3, sizeof *d->xyz);
  lift_poolRelease(&d->pool, d->preview, d->n3, sizeof *d->preview);
  lift_poolRelease(&d->pool, d->cm, 1, sizeof *d->cm);
  d->coef = d->xyz = NULL;
  d->preview = NULL;
  d->cm = NULL;
  free(d->vertSlot);
  free(d->faceSlot);
  free(d->faceRot);
  d->vertSlot = d->faceSlot = NULL;
  d->faceRot = NULL;
}

void sl_resetDCtx(sl_DCtx *d) {
  if (!d) return;
  drop_stream(d);
  lift_poolTrim(&d->pool); /* keep what this stream gave back, free what it did not take */
  d->in = NULL;
  d->len = d->pos = d->n3 = 0;
  d->maxFrame = SL_HEADER_MAX;
  d->state = ST_HEADER;
  d->err = 0;
  memset(&d->fi, 0, sizeof d->fi);
  d->noPreview = 0;
  memset(d->cmZeroed, 0, sizeof d->cmZeroed);
  d->ready = -1;
  d->decoded = 0;
  d->noHelper = 0;
}

void sl_freeDCtx(sl_DCtx *d) {
  if (!d) return;
  drop_stream(d);
  lift_poolFree(&d->pool);
  free(d->buf);
  free(d);
}

static int fail(sl_DCtx *d, int rc) {
  d->state = ST_ERROR;
  d->err = rc;
  return rc;
}

static int append(sl_DCtx *d, const uint8_t *data, size_t size) {
  if (size > d->maxFrame || d->len > d->maxFrame - size) return fail(d, SL_ERR_TRAILING);
  if (d->len + size > d->cap) {
    size_t cap = d->cap ? d->cap : 4096;
    while (cap < d->len + size) cap = cap > SIZE_MAX / 2 ? SIZE_MAX : 2 * cap;
    if (cap > d->maxFrame) cap = d->maxFrame;
    uint8_t *b = realloc(d->buf, cap);
    if (!b) return fail(d, SL_ERR_MEMORY);
    d->buf = b;
    d->cap = cap;
  }
  memcpy(d->buf + d->len, data, size);
  d->len += size;
  d->in = d->buf;
  return SL_OK;
}

static int step(sl_DCtx *d);

int sl_feed(sl_DCtx *d, const void *data, size_t size) {
  if (!d || (!data && size)) return SL_ERR_PARAM;
  if (d->state == ST_ERROR) return d->err;
  const uint8_t *p = data;
  /* until the header is known, take only what it can need, so its counts bound the rest */
  while (d->state == ST_HEADER && size) {
    size_t take = SL_HEADER_MAX - d->len < size ? SL_HEADER_MAX - d->len : size;
    int rc = append(d, p, take);
    if (rc < 0) return rc;
    p += take;
    size -= take;
    rc = step(d);
    if (rc < 0) return rc;
  }
  return size ? append(d, p, size) : SL_OK;
}

/* The next block if complete: SL_OK with its mode and payload, SL_AGAIN, or an error. */
static int take_block(sl_DCtx *d, int *mode, const uint8_t **payload, size_t *n) {
  uint32_t len;
  int r = sl_readVarint(d->in + d->pos, d->len - d->pos, &len);
  if (r == 0) return SL_AGAIN;
  if (r < 0 || len > d->maxFrame) return SL_ERR_CORRUPT;
  size_t need = (size_t)r + 1 + len + 4;
  if (d->len - d->pos < need) return SL_AGAIN;
  const uint8_t *b = d->in + d->pos + r;
  if (sl_get32(b + 1 + len) != sl_crc32(b, (size_t)len + 1)) return SL_ERR_CORRUPT;
  if (b[0] != SL_BLOCK_CODED && b[0] != SL_BLOCK_RAW) return SL_ERR_CORRUPT;
  *mode = b[0];
  *payload = b + 1;
  *n = len;
  d->pos += need;
  return SL_OK;
}

static int dec_finish(const ent_Dec *e, size_t n) {
  return ent_decStatus(e) == ENT_OK && ent_decConsumed(e) == n ? SL_OK : SL_ERR_CORRUPT;
}

/* The hierarchy and the plan over the decoded base connectivity; checks the header's counts against them. */
static int build_hierarchy(sl_DCtx *d, uint32_t nv, uint32_t nf, const uint32_t *fs, const uint32_t *fx) {
  const sl_frameInfo *fi = &d->fi;
  mesh_Err err;
  int L = (int)fi->levels;
  /* the header's counts go in as expectations: a base that disagrees fails before its levels are allocated */
  int hr = mesh_buildHierExpect(&d->h, (lift_Topology)fi->topology, L, nv, nf, fs, fx, d->dp.maxVertices,
                                fi->vertexCount, fi->faceCount, &d->pool, &err);
  if (hr < 0) return hr == MESH_ERR_MEMORY ? SL_ERR_MEMORY : hr == MESH_ERR_LIMIT ? SL_ERR_LIMIT : SL_ERR_CORRUPT;
  for (int k = 0; k <= L; k++) {
    const lift_Csr *f = mesh_hierFaces(&d->h, k);
    if (d->h.nVerts[k] != fi->vertexCount[k] || d->h.nFaces[k] != fi->faceCount[k] ||
        f->start[f->rows] != fi->cornerCount[k])
      return SL_ERR_CORRUPT;
  }
  lift_Scheme sc[SL_MAX_LEVELS];
  for (int k = 0; k < L; k++) sc[k] = (lift_Scheme)fi->scheme[k];
  int pr = L ? lift_planCreateDeferred(&d->plan, d->h.lev, L, sc, &d->pool) : LIFT_OK;
  if (pr != LIFT_OK) return pr == LIFT_ERR_MEMORY ? SL_ERR_MEMORY : SL_ERR_CORRUPT;
  if (L) start_finisher(d);
  return SL_OK;
}

/* Base block (FORMAT.md#base_block): connectivity, then the hierarchy and plan (the coefficients are
 * predicted in the units of the plan's base scales), then the coefficients. */
static int decode_base(sl_DCtx *d, int mode, const uint8_t *p, size_t n) {
  const sl_frameInfo *fi = &d->fi;
  uint32_t nv = fi->vertexCount[0], nf = fi->faceCount[0], nh = fi->cornerCount[0];
  /* Counts the payload cannot hold are rejected before they size an allocation: a raw block has a fixed
   * size; coded, each face, corner and coordinate takes a binary decision, and a byte holds fewer than
   * 2^19 of them (16-bit probabilities: each costs >= -log2(65535/65536) bits). */
  if (mode == SL_BLOCK_RAW ? n != (uint64_t)nf + 4ull * nh + 12ull * nv
                           : (uint64_t)nf + nh + 3ull * nv > ((uint64_t)n + 1) << 19)
    return SL_ERR_CORRUPT;
  uint32_t *fs = malloc(((size_t)nf + 1) * sizeof *fs), *fx = malloc((size_t)nh * sizeof *fx);
  int32_t *coef = malloc(3 * (size_t)nv * sizeof *coef);
  double *scale = malloc(((size_t)nv + 1) * sizeof *scale);
  int rc = SL_OK, L = (int)fi->levels;
  size_t at = 0; /* raw mode: read position */
  ent_Dec e;
  sl_BaseModels bm;
  if (!fs || !fx || !coef || !scale) { rc = SL_ERR_MEMORY; goto done; }
  uint32_t corners = 0;
  if (mode == SL_BLOCK_RAW) {
    for (uint32_t f = 0; f < nf; f++) {
      if (at >= n) { rc = SL_ERR_CORRUPT; goto done; }
      uint32_t deg = p[at++];
      if (deg < 3 || deg > nh - corners || n - at < 4 * (size_t)deg) { rc = SL_ERR_CORRUPT; goto done; }
      fs[f] = corners;
      for (uint32_t k = 0; k < deg; k++, at += 4) fx[corners++] = sl_get32(p + at);
    }
    if (corners != nh || n - at != 12 * (size_t)nv) { rc = SL_ERR_CORRUPT; goto done; }
  } else {
    sl_initBaseModels(&bm);
    ent_decInit(&e, p, n);
    sl_PredLists pl;
    if (sl_predInit(&pl, nv) != SL_OK) { rc = SL_ERR_MEMORY; goto done; }
    uint32_t next = 0;
    int lastNew = 0; /* the previous face's last corner was new */
    for (uint32_t f = 0; f < nf && !e.over && rc == SL_OK; f++) {
      uint32_t deg = ent_decUInt(&e, &bm.degree);
      if (deg > MESH_MAX_FACE_DEGREE - 3 || deg + 3 > nh - corners) { rc = SL_ERR_CORRUPT; break; }
      deg += 3;
      fs[f] = corners;
      uint32_t j = 0;
      int gate1 = 0; /* the gate is edge 1 of the previous face */
      if (f > 0 && ent_decBit(&e, &bm.inPrev[lastNew])) { /* gate: edge u of the previous face, reversed */
        uint32_t u = ent_decUInt(&e, &bm.prevIndex[lastNew]), pb = fs[f - 1], pn = fs[f] - pb;
        gate1 = u == 1;
        if (u >= pn) { rc = SL_ERR_CORRUPT; break; }
        fx[corners++] = fx[pb + (u + 1) % pn];
        fx[corners++] = fx[pb + u];
        j = 2;
      }
      lastNew = 0;
      for (; j < deg; j++) {
        uint32_t v = LIFT_NONE, u;
        lastNew = ent_decBit(&e, &bm.isNew[j == 0 ? 0 : 1 + gate1]);
        if (lastNew) {
          v = next < nv ? next++ : LIFT_NONE;
        } else if (j > 0 && ent_decBit(&e, &bm.inPred)) {
          u = ent_decUInt(&e, &bm.predIndex);
          if (u < SL_PRED_SEARCH) v = sl_openAt(&pl, 0, fx[corners - 1], u);
        } else if (j == deg - 1 && ent_decBit(&e, &bm.inSucc)) {
          u = ent_decUInt(&e, &bm.succIndex);
          if (u < SL_PRED_SEARCH) v = sl_openAt(&pl, 1, fx[fs[f]], u);
        } else {
          u = ent_decUInt(&e, &bm.oldIndex);
          if (u < next) v = next - 1 - u;
        }
        if (v == LIFT_NONE) { rc = SL_ERR_CORRUPT; break; }
        fx[corners++] = v;
      }
      if (rc == SL_OK) rc = sl_predAddFace(&pl, fx + fs[f], deg);
    }
    sl_predFree(&pl);
    if (rc != SL_OK) goto done;
    if (corners != nh || next != nv) { rc = SL_ERR_CORRUPT; goto done; }
  }
  fs[nf] = corners;
  for (uint32_t k = 0; k < nh; k++)
    if (fx[k] >= nv) { rc = SL_ERR_CORRUPT; goto done; }
  if ((rc = build_hierarchy(d, nv, nf, fs, fx)) != SL_OK) goto done;
  if (mode == SL_BLOCK_RAW) {
    for (size_t i = 0; i < 3 * (size_t)nv; i++, at += 4) coef[i] = (int32_t)sl_get32(p + at);
  } else {
    if (L) lift_levelScale(d->plan, 0, scale);
    sl_BasePred bp; /* indices are < nv (checked above) */
    if (sl_buildBasePred(&bp, nv, nf, fs, fx) != SL_OK) { rc = SL_ERR_MEMORY; goto done; }
    for (uint32_t s = 0; s < nv && rc == SL_OK; s++) {
      int32_t pred[3];
      sl_basePredict(&bp, s, coef, L ? scale : NULL, pred);
      for (int a = 0; a < 3; a++) {
        int64_t x = (int64_t)pred[a] + ent_decSInt(&e, &bm.coord[a]);
        if (x > SL_MAX_COEF || x < -SL_MAX_COEF) { rc = SL_ERR_CORRUPT; break; }
        coef[3 * (size_t)s + a] = (int32_t)x;
      }
    }
    sl_freeBasePred(&bp);
    if (rc != SL_OK) goto done;
    if ((rc = dec_finish(&e, n)) != SL_OK) goto done;
  }
  for (size_t i = 0; i < 3 * (size_t)nv; i++)
    if (coef[i] > SL_MAX_COEF || coef[i] < -SL_MAX_COEF) { rc = SL_ERR_CORRUPT; goto done; }
  d->n3 = 3 * (size_t)fi->vertexCount[L];
  d->coef = lift_poolAlloc(&d->pool, d->n3, sizeof *d->coef);
  d->xyz = lift_poolAlloc(&d->pool, d->n3, sizeof *d->xyz);
  d->cm = lift_poolAlloc(&d->pool, 1, sizeof *d->cm); /* zeroed where a level uses it (zero_models) */
  if (!d->coef || !d->xyz || !d->cm) { rc = SL_ERR_MEMORY; goto done; }
  memcpy(d->coef, coef, 3 * (size_t)nv * sizeof *coef);
  memcpy(d->xyz, coef, 3 * (size_t)nv * sizeof *coef);
done:
  free(fs);
  free(fx);
  free(coef);
  free(scale);
  return rc;
}

/* Running sums of decoded details (FORMAT.md#coefficients): the same-level neighbours of an edge point (a, b)
 * that are below it are exactly the edge points around a and around b decoded so far, and those of a Doo-Sabin
 * corner the corners of its V-face decoded so far. Adding each detail to the sums of its endpoints (or its
 * V-face) once decoded makes every such context O(1); the encoder's explicit lists give the same sums. */
typedef struct {
  int64_t sum[3];
  uint64_t mag[3];
  uint32_t n;
} dec_Acc;

static inline uint64_t abs64(int64_t x) { return (uint64_t)(x < 0 ? -x : x); }
static inline void acc_add(dec_Acc *A, const int32_t *x) {
  for (int a = 0; a < 3; a++) A->sum[a] += x[a], A->mag[a] += abs64(x[a]);
  A->n++;
}
/* A slot's neighbours as the decoder holds them: the running sums of one or two accumulators (same level) and up
 * to two coarser coefficients, read one axis at a time: a slot on its shear frame's line needs its lead axis only. */
typedef struct {
  const dec_Acc *A, *B;   /* B may be NULL                                   */
  const int32_t *c0, *c1; /* coarser neighbours' coefficients, or NULL       */
} dec_Nbr;
/* Model index, sign context and prediction of axis a (sl_axisFinish over the sums of nb) */
static inline void nbr_axis(const dec_Nbr *nb, int ctxBase, int alphaQ, int a, int ctx[3], int sctx[3], int32_t pr[3]) {
  int64_t sum[3], csum[3];
  uint64_t mag[3], cmag[3];
  uint32_t ns = nb->A->n, nc = 0;
  sum[a] = nb->A->sum[a], mag[a] = nb->A->mag[a];
  if (nb->B) sum[a] += nb->B->sum[a], mag[a] += nb->B->mag[a], ns += nb->B->n;
  csum[a] = 0, cmag[a] = 0;
  if (nb->c0) csum[a] += nb->c0[a], cmag[a] += abs64(nb->c0[a]), nc++;
  if (nb->c1) csum[a] += nb->c1[a], cmag[a] += abs64(nb->c1[a]), nc++;
  sl_axisFinish(ctxBase, sum, mag, ns, csum, cmag, nc, alphaQ, a, ctx, sctx, pr);
}
/* A coarser neighbour's coefficients, or NULL where v holds no detail (a base vertex) */
static inline const int32_t *coarse_coef(const int32_t *coef, uint32_t v, uint32_t baseVerts) {
  return v < baseVerts ? NULL : coef + 3 * (size_t)v;
}

/* Decode slot s's three coefficients from its neighbour sums; i = s's index among the level's details. sh: the
 * level's shear frames, or NULL; frac: the slot's three rounding offsets on a predict-only level, or NULL. */
static inline int dec_slot(ent_Dec *e, sl_CoefModels *cm, int32_t *coef, uint32_t s, int ctxBase, const dec_Nbr *nb,
                           int alphaQ, const sl_Shear *sh, const int32_t *frac, uint32_t i) {
  int ctx[3], sctx[3];
  int32_t pr[3];
  int32_t *x = coef + 3 * (size_t)s;
  int64_t v[3];
  if (sh) { /* the other axes are read only where the slot is off its line (rare on a normal remesh); their
             * contexts are computed only there too, or for their predictions in frames of the residuals */
    const int k = sh->lead[i], detail = sh->form == SL_FORM_DETAIL;
    nbr_axis(nb, ctxBase, alphaQ, k, ctx, sctx, pr);
    const int64_t lead = ent_decSIntS(e, &cm->m[ctx[k]], &cm->sign[ctx[k]][sctx[k]]);
    v[k] = lead + pr[k];
    const int off = ent_decBit(e, &cm->off[sl_ctxClassType(ctx[k])]);
    /* the other axes: sheared by the lead detail (no neighbour prediction), or by the lead residual */
    const int64_t by = detail ? v[k] : lead;
    int64_t first = 0;
    for (int a = 0, t = 0; a < 3; a++) {
      if (a == k) continue;
      int64_t c = 0;
      if (off || !detail) nbr_axis(nb, ctxBase, alphaQ, a, ctx, sctx, pr);
      if (off) { /* not both zero: the second is coded without its zero flag if the first is zero */
        const int m = SL_CTX_SHEARED + ctx[a];
        c = t == 1 && first == 0 ? ent_decSIntNonzeroS(e, &cm->m[m], &cm->sign[m][sctx[a]])
                                 : ent_decSIntS(e, &cm->m[m], &cm->sign[m][sctx[a]]);
        first = t == 0 ? c : first;
      }
      v[a] = c + lift_shearTerm(sh->ratio[2 * (size_t)i + t++], by) + (detail ? 0 : pr[a]);
    }
  } else if (frac) {
    for (int a = 0; a < 3; a++) nbr_axis(nb, ctxBase, alphaQ, a, ctx, sctx, pr);
    for (int a = 0; a < 3; a++) {
      const int32_t f = frac[a];
      int sc;
      const int m = sl_fracModel(ctx[a], sctx[a], f, &sc);
      const int64_t r = ent_decSIntS(e, &cm->m[m], &cm->sign[m][sc]);
      v[a] = pr[a] + (f < 0 ? -r : r);
    }
  } else {
    for (int a = 0; a < 3; a++) nbr_axis(nb, ctxBase, alphaQ, a, ctx, sctx, pr);
    for (int a = 0; a < 3; a++) v[a] = pr[a] + (int64_t)ent_decSIntS(e, &cm->m[ctx[a]], &cm->sign[ctx[a]][sctx[a]]);
  }
  for (int a = 0; a < 3; a++) {
    if (v[a] > SL_MAX_COEF || v[a] < -SL_MAX_COEF) return SL_ERR_CORRUPT;
    x[a] = (int32_t)v[a];
  }
  return SL_OK;
}

/* Predictions of a predict-only quad or triangle level, made a chunk of slots at a time just before their
 * details are decoded (the sources are final by then: coarse slots for edge points, edge points for face
 * points), and the final values written back at once: no level-sized prediction tables, no synthesis pass. */
enum { DEC_CHUNK = 256 };
typedef struct {
  const lift_Plan *plan;
  int k;                  /* the step                                         */
  int32_t *xyz;
  uint32_t from, to, end; /* slots held: [from, to); end of their group         */
  int64_t pred[3 * DEC_CHUNK];
  int32_t frac[3 * DEC_CHUNK];
} dec_Pred;

/* The offsets of slot s (s < end, slots in increasing order within a group). */
static inline const int32_t *pred_frac(dec_Pred *p, uint32_t s, uint32_t end) {
  if (s >= p->to || s < p->from || end != p->end) {
    p->from = s;
    p->to = end - s > DEC_CHUNK ? s + DEC_CHUNK : end;
    p->end = end;
    if (lift_predictRange(p->plan, p->k, p->xyz, p->from, p->to, p->pred, p->frac) != LIFT_OK) /* cannot happen */
      memset(p->pred, 0, sizeof p->pred), memset(p->frac, 0, sizeof p->frac);
  }
  return p->frac + 3 * (size_t)(s - p->from);
}
/* Slot s's final value: its detail plus the prediction (wrapping like lift_store). */
static inline void pred_store(const dec_Pred *p, uint32_t s, const int32_t *coef) {
  for (int a = 0; a < 3; a++)
    p->xyz[3 * (size_t)s + a] = (int32_t)(uint32_t)(uint64_t)(coef[3 * (size_t)s + a] + p->pred[3 * (size_t)(s - p->from) + a]);
}

/* Fresh models (all zero: sl_initCoefModels) for level class c of the sets a level codes with: the lead / plain
 * set and the sheared one, and with rounding offsets their sets. Written, not calloc'd: a model is read before
 * its first update, and a calloc'd page read first maps the shared zero page, so its first write faults again
 * (and, with a second thread in the process, interrupts the other CPU to flush its TLB). */
static void zero_models(sl_DCtx *d, int c, int frac) {
  for (int set = 0; set < (frac ? SL_CTX_SETS : 2); set++) {
    if (d->cmZeroed[set][c]) continue;
    const size_t n = SL_CTX_COUNT / SL_CTX_LEVELS, at = (size_t)set * SL_CTX_COUNT + (size_t)c * n;
    memset(&d->cm->m[at], 0, n * sizeof d->cm->m[0]);
    memset(&d->cm->sign[at], 0, n * sizeof d->cm->sign[0]);
    if (set == 1) memset(&d->cm->off[c * SL_CTX_TYPES], 0, SL_CTX_TYPES * sizeof d->cm->off[0]); /* shear frames' */
    d->cmZeroed[set][c] = 1;
  }
}

/* The coded details of one level, in slot order (FORMAT.md#level_blockj). */
static int decode_coded(sl_DCtx *d, int level, int levelClass, int pred, const sl_Shear *sh, const sl_Frac *fr,
                        dec_Pred *dp, dec_Frames *fw, ent_Dec *e) {
  const lift_Level *lv = &d->h.lev[level - 1];
  const int32_t *frac = fr ? fr->frac : NULL;
  uint32_t nv = lv->nv, ne = lv->ne, baseVerts = d->h.nVerts[0];
  int32_t *coef = d->coef;
  int base0 = levelClass * SL_CTX_TYPES * SL_CTX_SAME, base1 = base0 + SL_CTX_SAME;
  int q0 = pred & 15, q1 = pred >> 4;
  int rc = SL_OK;
  zero_models(d, levelClass, frac || dp);
  if (lv->topo == LIFT_TOPO_DUAL) { /* a corner's context: the corners of its V-face decoded so far */
    uint32_t first = nv, n = lv->nFine - first;
    uint32_t *slotVert = lift_poolAlloc(&d->pool, n, sizeof *slotVert);
    dec_Acc *acc = lift_poolAllocZero(&d->pool, nv, sizeof *acc); /* per V-face */
    if (!slotVert || !acc) rc = SL_ERR_MEMORY;
    for (uint32_t v = 0; rc == SL_OK && v < nv; v++)
      for (uint32_t k = lv->vertCorners.start[v]; k < lv->vertCorners.start[v + 1]; k++)
        if (lv->vertCorners.idx[k] >= first) slotVert[lv->vertCorners.idx[k] - first] = v;
    for (uint32_t i = 0; rc == SL_OK && i < n && !e->over; i++) {
      dec_Acc *V = &acc[slotVert[i]];
      const dec_Nbr nb = {V, NULL, NULL, NULL};
      rc = dec_slot(e, d->cm, coef, first + i, base0, &nb, q0, sh, frac ? frac + 3 * (size_t)i : NULL, i);
      acc_add(V, coef + 3 * (size_t)(first + i));
    }
    lift_poolRelease(&d->pool, slotVert, n, sizeof *slotVert);
    lift_poolRelease(&d->pool, acc, nv, sizeof *acc);
    return rc;
  }
  /* edge points (quad and triangle) */
  dec_Acc *acc = lift_poolAllocZero(&d->pool, nv, sizeof *acc);
  if (!acc) return SL_ERR_MEMORY;
  const uint32_t *ev = lv->edgeVerts;
  for (uint32_t ed = 0; rc == SL_OK && ed < ne && !e->over; ed++) {
    dec_Acc *A = &acc[ev[2 * ed]], *B = &acc[ev[2 * ed + 1]];
    const dec_Nbr nb = {A, B, coarse_coef(coef, ev[2 * ed], baseVerts), coarse_coef(coef, ev[2 * ed + 1], baseVerts)};
    const int32_t *f = dp ? pred_frac(dp, nv + ed, nv + ne) : NULL;
    frames_wait(fw, ed);
    rc = dec_slot(e, d->cm, coef, nv + ed, base0, &nb, q0, sh, f, ed);
    if (rc == SL_OK) frames_decoded(fw, ed + 1);
    if (dp && rc == SL_OK) pred_store(dp, nv + ed, coef);
    acc_add(A, coef + 3 * ((size_t)nv + ed));
    acc_add(B, coef + 3 * ((size_t)nv + ed));
  }
  lift_poolRelease(&d->pool, acc, nv, sizeof *acc);
  if (lv->topo != LIFT_TOPO_QUAD || rc != SL_OK || e->over) return rc;
  /* quad face points: the face's edge points (all decoded by now) */
  for (uint32_t f = 0; rc == SL_OK && f < lv->nf && !e->over; f++) {
    const uint32_t s = nv + ne + f, k0 = lv->faceEdges.start[f], k1 = lv->faceEdges.start[f + 1];
    dec_Acc F = {{0, 0, 0}, {0, 0, 0}, 0};
    for (uint32_t k = k0; k < k1; k++) acc_add(&F, coef + 3 * (size_t)lv->faceEdges.idx[k]);
    const dec_Nbr nb = {&F, NULL, NULL, NULL};
    const int32_t *fq = dp ? pred_frac(dp, s, lv->nFine) : NULL;
    frames_wait(fw, ne + f);
    rc = dec_slot(e, d->cm, coef, s, base1, &nb, q1, sh, fq, ne + f);
    if (rc == SL_OK) frames_decoded(fw, ne + f + 1);
    if (dp && rc == SL_OK) pred_store(dp, s, coef);
  }
  return rc;
}

/* Level j is predict-only with edge and face point groups (interp-quad, interp-tri): its final values are each
 * detail plus a prediction that lift_predictRange gives chunk by chunk. */
static int predicts_edges(const sl_DCtx *d, int j) {
  const lift_Level *lv = &d->h.lev[j - 1];
  return lv->topo != LIFT_TOPO_DUAL && lift_predictRange(d->plan, j - 1, d->xyz, lv->nv, lv->nv, NULL, NULL) == LIFT_OK;
}

/* Whether level j (coded in shear frames) is worth the helper: predict-only, since the frames alone are too cheap
 * to pay for the hand-off (dual and approximating levels: no measurable gain), and large enough, since a second
 * running thread slows this one's decoding by several percent on the VMs measured: triangle levels, whose
 * butterfly predictions cost most, gain 10-15% at 10 752 detail slots; quad levels lose 1-5% there and gain at
 * 43 008, so the quad threshold lies between (bench/README.md). */
static int help_worth(const sl_DCtx *d, int j) {
  const lift_Level *lv = &d->h.lev[j - 1];
  return lv->nFine - lv->nv >= (lv->topo == LIFT_TOPO_TRI ? 4096u : 12288u) && predicts_edges(d, j);
}

static int decode_level(sl_DCtx *d, int j, int mode, const uint8_t *p, size_t n) {
  const lift_Level *lv = &d->h.lev[j - 1];
  uint32_t first = lv->nv, end = lv->nFine;
  size_t count = 3 * (size_t)(end - first);
  int32_t *dst = d->coef + 3 * (size_t)first;
  if (mode == SL_BLOCK_RAW) {
    if (n != 4 * count) return SL_ERR_CORRUPT;
    for (size_t i = 0; i < count; i++) {
      dst[i] = (int32_t)sl_get32(p + 4 * i);
      if (dst[i] > SL_MAX_COEF || dst[i] < -SL_MAX_COEF) return SL_ERR_CORRUPT;
    }
  } else {
    if (n < 1 || (p[0] & 15) > SL_PRED_MAX || (p[0] >> 4) > SL_PRED_MAX) return SL_ERR_CORRUPT;
    ent_Dec e;
    ent_decInit(&e, p + 1, n - 1);
    sl_Shear shear = {NULL, NULL, SL_FORM_RESIDUAL, &d->pool, 0};
    sl_Frac fr = {NULL, NULL, &d->pool, 0};
    dec_Pred *dp = NULL;
    dec_Frames fw = {NULL, 0};
    lift_ShearState st = {NULL, NULL, 0, 0, &d->pool};
    int rc = SL_OK;
    const uint32_t nd = end - first;
    if (ent_decBypass(&e, 1)) {
      shear.form = ent_decBypass(&e, 1) ? SL_FORM_DETAIL : SL_FORM_RESIDUAL;
      dec_Helper *hp = help_worth(d, j) ? get_helper(d) : NULL;
      if (!hp) {
        rc = sl_buildShear(&shear, d->plan, &d->h, j, d->xyz);
      } else { /* the helper computes the frames ahead of the decoding, and the final values behind it */
        rc = sl_shearBegin(&shear, &st, d->plan, &d->h, j, d->xyz);
        if (rc == SL_OK) {
          help_post(hp, d, j - 1, &st, shear.lead, shear.ratio);
          fw.hp = hp;
        }
      }
    } else if (predicts_edges(d, j)) {
      dp = lift_poolAlloc(&d->pool, 1, sizeof *dp);
      if (!dp) rc = SL_ERR_MEMORY;
      else *dp = (dec_Pred){.plan = d->plan, .k = j - 1, .xyz = d->xyz};
    } else {
      rc = sl_fracEdges(&fr, d->plan, &d->h, j, d->xyz); /* interp-dual: one chain over the level */
    }
    if (rc == SL_OK)
      rc = decode_coded(d, j, sl_levelClass(j, d->h.levels), p[0], shear.lead ? &shear : NULL, &fr, dp, &fw, &e);
    int predicted = dp != NULL;
    if (fw.hp) { /* the helper's part of the level: done, or stopped where this thread stopped */
      if (rc == SL_OK && !e.over) atomic_store_explicit(&fw.hp->decoded, nd, memory_order_release);
      else atomic_store_explicit(&fw.hp->stop, 1, memory_order_relaxed);
      const int hr = help_finish(fw.hp);
      lift_shearEnd(&st);
      if (rc == SL_OK && hr != SL_OK) rc = hr;
      predicted = 1;
    }
    sl_freeShear(&shear);
    lift_poolRelease(&d->pool, dp, 1, sizeof *dp);
    if (rc == SL_OK && e.over) rc = SL_ERR_CORRUPT;
    if (rc == SL_OK) rc = dec_finish(&e, n - 1);
    if (rc == SL_OK && predicted) return SL_OK; /* xyz holds the final values */
    if (rc == SL_OK && fr.frac) { /* synthesis with the predictions the offsets came with */
      memcpy(d->xyz + 3 * (size_t)first, dst, count * sizeof *dst);
      lift_synthesizeStepPredicted(d->plan, j - 1, d->xyz, fr.pred);
      sl_freeFrac(&fr);
      return SL_OK;
    }
    sl_freeFrac(&fr);
    if (rc != SL_OK) return rc;
  }
  int rc = need_step(d, j - 1);
  if (rc != SL_OK) return rc;
  memcpy(d->xyz + 3 * (size_t)first, dst, count * sizeof *dst);
  lift_synthesizeStep(d->plan, j - 1, d->xyz);
  return SL_OK;
}

/* Order block (FORMAT.md#order_block): input vertex i -> slot, input face j -> finest face and rotation. */
static int decode_order(sl_DCtx *d, int mode, const uint8_t *p, size_t n) {
  int L = d->h.levels;
  uint32_t nv = d->h.nVerts[L], nf = d->h.nFaces[L];
  d->vertSlot = malloc((size_t)nv * sizeof *d->vertSlot);
  d->faceSlot = malloc((size_t)nf * sizeof *d->faceSlot);
  d->faceRot = malloc(nf);
  uint8_t *seen = calloc((size_t)(nv > nf ? nv : nf), 1);
  int rc = SL_OK;
  if (!d->vertSlot || !d->faceSlot || !d->faceRot || !seen) { rc = SL_ERR_MEMORY; goto done; }
  const lift_Csr *ff = mesh_hierFaces(&d->h, L);
  ent_Dec e;
  ent_IntModel mv, mf, mr;
  if (mode == SL_BLOCK_RAW) {
    if (n != 4 * (size_t)nv + 5 * (size_t)nf) { rc = SL_ERR_CORRUPT; goto done; }
  } else {
    ent_decInit(&e, p, n);
    ent_intInit(&mv);
    ent_intInit(&mf);
    ent_intInit(&mr);
  }
  int64_t prev = -1;
  for (uint32_t i = 0; i < nv && rc == SL_OK; i++) {
    int64_t s = mode == SL_BLOCK_RAW ? (int64_t)sl_get32(p + 4 * (size_t)i) : prev + 1 + ent_decSInt(&e, &mv);
    if (s < 0 || s >= nv || seen[s]) rc = SL_ERR_CORRUPT;
    else seen[s] = 1, d->vertSlot[i] = (uint32_t)s, prev = s;
  }
  memset(seen, 0, (size_t)(nv > nf ? nv : nf));
  prev = -1;
  const uint8_t *q = p + 4 * (size_t)nv;
  for (uint32_t j = 0; j < nf && rc == SL_OK; j++) {
    int64_t f;
    uint32_t r;
    if (mode == SL_BLOCK_RAW) {
      f = sl_get32(q + 5 * (size_t)j);
      r = q[5 * (size_t)j + 4];
    } else {
      f = prev + 1 + ent_decSInt(&e, &mf);
      r = ent_decUInt(&e, &mr);
    }
    if (f < 0 || f >= nf || seen[f]) { rc = SL_ERR_CORRUPT; break; }
    seen[f] = 1;
    prev = f;
    d->faceSlot[j] = (uint32_t)f;
    if (r >= ff->start[f + 1] - ff->start[f]) rc = SL_ERR_CORRUPT;
    d->faceRot[j] = (uint8_t)r;
  }
  if (rc == SL_OK && mode != SL_BLOCK_RAW) rc = dec_finish(&e, n);
done:
  free(seen);
  return rc;
}

/* Advance the state machine by at most one block. */
static int step(sl_DCtx *d) {
  if (d->state == ST_HEADER) {
    int rc = parse_header(&d->fi, d->in, d->len, d->dp.maxVertices);
    if (rc == SL_AGAIN && d->len >= SL_HEADER_MAX) return fail(d, SL_ERR_CORRUPT);
    if (rc != SL_OK) return rc == SL_AGAIN ? SL_AGAIN : fail(d, rc);
    d->pos = d->fi.headerSize;
    d->maxFrame = frame_bound(&d->fi);
    if (d->len > d->maxFrame) return fail(d, SL_ERR_TRAILING);
    d->state = ST_BASE;
    return SL_OK;
  }
  int mode;
  const uint8_t *p;
  size_t n;
  int rc = take_block(d, &mode, &p, &n);
  if (rc != SL_OK) return rc == SL_AGAIN ? SL_AGAIN : fail(d, rc);
  if (d->state == ST_BASE) rc = decode_base(d, mode, p, n);
  else if (d->state == ST_LEVEL) rc = decode_level(d, d->decoded, mode, p, n);
  else rc = decode_order(d, mode, p, n);
  if (rc != SL_OK) return fail(d, rc);
  if (d->state == ST_ORDER) {
    d->state = ST_DONE;
    return SL_OK;
  }
  d->ready = d->decoded++;
  d->state = d->decoded <= (int)d->fi.levels ? ST_LEVEL : d->fi.keepOrder ? ST_ORDER : ST_DONE;
  return SL_OK;
}

int sl_nextLevel(sl_DCtx *d, sl_Level *out) {
  if (!d || !out) return SL_ERR_PARAM;
  for (;;) {
    if (d->state == ST_ERROR) return d->err;
    if (d->ready >= 0) {
      int k = d->ready, L = (int)d->fi.levels;
      d->ready = -1;
      const lift_Csr *f = mesh_hierFaces(&d->h, k);
      memset(out, 0, sizeof *out);
      out->level = k;
      out->levels = L;
      out->vertexCount = d->h.nVerts[k];
      out->faceCount = f->rows;
      out->faceStart = f->start;
      out->faceIndex = f->idx;
      if (!d->noPreview) {
        if (!d->preview && !(d->preview = lift_poolAlloc(&d->pool, d->n3, sizeof *d->preview)))
          return fail(d, SL_ERR_MEMORY);
        if (L) lift_preview(d->plan, k, d->xyz, d->preview);
        else for (size_t i = 0; i < 3 * (size_t)out->vertexCount; i++) d->preview[i] = d->xyz[i];
      }
      out->preview = d->preview;
      out->pos = k == L ? d->xyz : NULL;
      return SL_OK;
    }
    if (d->state == ST_DONE) return SL_DONE;
    int rc = step(d);
    if (rc != SL_OK) return rc;
  }
}

int sl_endOfInput(sl_DCtx *d) {
  if (!d) return SL_ERR_PARAM;
  if (d->state == ST_ERROR) return d->err;
  if (d->state != ST_DONE || d->ready >= 0) return SL_ERR_TRUNCATED;
  return d->pos == d->len ? SL_OK : SL_ERR_TRAILING;
}

/* The finest level into out: library arrays (dst NULL; the synthesis result and the finest faces themselves
 * where the order is the hierarchy's) or the caller's. */
static int write_output(sl_DCtx *d, sl_Mesh *out, const sl_Buffers *dst) {
  const int L = d->h.levels;
  const uint32_t nv = d->h.nVerts[L], nf = d->h.nFaces[L];
  const lift_Csr *f = mesh_hierFaces(&d->h, L);
  const size_t nc = f->start[nf];
  const int32_t *synth = d->xyz;
  if (dst) {
    out->pos = dst->pos;
    out->faceStart = dst->faceStart;
    out->faceIndex = dst->faceIndex;
  } else if (!d->fi.keepOrder) {
    out->pos = d->xyz;
    d->xyz = NULL;
    if (mesh_hierTakeFaces(&d->h, &out->faceStart, &out->faceIndex) != 0) { /* f keeps pointing at taken ones */
      out->faceStart = malloc(((size_t)nf + 1) * sizeof *out->faceStart);
      out->faceIndex = malloc(nc * sizeof *out->faceIndex);
    }
  } else {
    out->pos = malloc(3 * (size_t)nv * sizeof *out->pos);
    out->faceStart = malloc(((size_t)nf + 1) * sizeof *out->faceStart);
    out->faceIndex = malloc(nc * sizeof *out->faceIndex);
  }
  uint32_t *slotToVert = d->fi.keepOrder ? malloc((size_t)nv * sizeof *slotToVert) : NULL;
  if (!out->pos || !out->faceStart || !out->faceIndex || (d->fi.keepOrder && !slotToVert)) {
    if (!dst) sl_freeMesh(out);
    memset(out, 0, sizeof *out);
    free(slotToVert);
    return SL_ERR_MEMORY;
  }
  out->vertexCount = nv;
  out->faceCount = nf;
  out->hasQuant = d->fi.hasQuant;
  memcpy(out->origin, d->fi.origin, sizeof out->origin);
  out->step = d->fi.step;
  if (!d->fi.keepOrder) { /* hierarchy order: copy what is not the hierarchy's own arrays */
    if (out->pos != synth) memcpy(out->pos, synth, 3 * (size_t)nv * sizeof *out->pos);
    if (out->faceStart != f->start) memcpy(out->faceStart, f->start, ((size_t)nf + 1) * sizeof *out->faceStart);
    if (out->faceIndex != f->idx) memcpy(out->faceIndex, f->idx, nc * sizeof *out->faceIndex);
    return SL_OK;
  }
  /* back to the input's vertex and face order (FORMAT.md#order-block) */
  for (uint32_t i = 0; i < nv; i++) {
    slotToVert[d->vertSlot[i]] = i;
    memcpy(out->pos + 3 * (size_t)i, d->xyz + 3 * (size_t)d->vertSlot[i], 3 * sizeof *out->pos);
  }
  uint32_t c = 0;
  for (uint32_t j = 0; j < nf; j++) {
    uint32_t g = d->faceSlot[j], a = f->start[g], deg = f->start[g + 1] - a;
    out->faceStart[j] = c;
    for (uint32_t t = 0; t < deg; t++) out->faceIndex[c++] = slotToVert[f->idx[a + (d->faceRot[j] + t) % deg]];
  }
  out->faceStart[nf] = c;
  free(slotToVert);
  return SL_OK;
}

sl_Buffers sl_buffersFor(const sl_frameInfo *fi) {
  const uint32_t L = fi ? fi->levels : 0;
  if (!fi || L > SL_MAX_LEVELS) return (sl_Buffers){NULL, 0, NULL, 0, NULL, 0};
  return (sl_Buffers){NULL, 3 * (size_t)fi->vertexCount[L], NULL, (size_t)fi->faceCount[L] + 1, NULL,
                      fi->cornerCount[L]};
}

int sl_decompressDCtx(sl_DCtx *d, sl_Mesh *out, const sl_Buffers *dst, const void *src, size_t n) {
  if (!d || !out || (!src && n)) return SL_ERR_PARAM;
  memset(out, 0, sizeof *out);
  sl_resetDCtx(d);
  sl_frameInfo fi;
  if (dst && parse_header(&fi, src, n, d->dp.maxVertices) == SL_OK) {
    /* the header says what the arrays must hold: refuse short ones before decoding anything (a header that does
     * not parse fails below, with the error sl_decompress gives) */
    const sl_Buffers need = sl_buffersFor(&fi);
    if (!dst->pos || !dst->faceStart || !dst->faceIndex) return fail(d, SL_ERR_PARAM);
    if (dst->posCap < need.posCap || dst->faceStartCap < need.faceStartCap || dst->faceIndexCap < need.faceIndexCap)
      return fail(d, SL_ERR_DST_SMALL);
  }
  /* the whole frame is here: parse it in place (the same checks as sl_feed, without the copy) and skip the
   * previews nobody looks at */
  d->in = src;
  d->len = n;
  d->noPreview = 1;
  int rc = SL_OK;
  sl_Level lvl;
  while (rc >= 0 && (rc = sl_nextLevel(d, &lvl)) == SL_OK) {}
  if (rc == SL_AGAIN) rc = SL_ERR_TRUNCATED;
  if (rc == SL_DONE) rc = sl_endOfInput(d);
  if (rc == SL_OK) rc = write_output(d, out, dst);
  d->in = NULL; /* the caller's buffer is not the context's */
  d->len = 0;
  return rc;
}

int sl_decompress(sl_Mesh *out, const void *src, size_t n, const sl_dParams *dp) {
  if (!out || (!src && n)) return SL_ERR_PARAM;
  memset(out, 0, sizeof *out);
  sl_DCtx *d = sl_createDCtx(dp);
  if (!d) return SL_ERR_MEMORY;
  const int rc = sl_decompressDCtx(d, out, NULL, src, n);
  sl_freeDCtx(d);
  return rc;
}
