#define _POSIX_C_SOURCE 200809L
/* sl_net.c -- serve .slift streams over TCP and fetch them progressively (see sl_net.h).
 * The server is one poll() loop over non-blocking sockets, so a slow or stuck client never blocks the
 * others; the client is one poll() loop that feeds sl_feed and drains sl_nextLevel after every read. */
#include "sl_net.h"

#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#define SLN_MAX_CLIENTS 1024
#define SLN_DRAIN_MS 2000 /* after the last byte: wait this long for the client's close */

static int say(char *why, size_t cap, int rc, const char *fmt, ...) {
  if (why && cap) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, cap, fmt, ap);
    va_end(ap);
  }
  return rc;
}

static double nowMs(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e3 * (double)t.tv_sec + 1e-6 * (double)t.tv_nsec;
}

/* poll() timeout for a deadline, at least 0, rounded up so we do not wake just before it */
static int msUntil(double deadline, double now) {
  double d = deadline - now;
  if (d <= 0) return 0;
  if (d > 1e9) return 1000000000;
  return (int)d + 1;
}

static int setNonBlocking(int fd) {
  int fl = fcntl(fd, F_GETFL);
  return fl < 0 || fcntl(fd, F_SETFL, fl | O_NONBLOCK) < 0 ? -1 : 0;
}

static void fmtAddr(const struct sockaddr *sa, socklen_t len, char *out, size_t cap) {
  char h[64], p[16]; /* numeric forms only: INET6_ADDRSTRLEN is 46 */
  if (getnameinfo(sa, len, h, sizeof h, p, sizeof p, NI_NUMERICHOST | NI_NUMERICSERV)) {
    snprintf(out, cap, "?");
    return;
  }
  snprintf(out, cap, sa->sa_family == AF_INET6 ? "[%s]:%s" : "%s:%s", h, p);
}

int sln_parseAddr(const char *s, char *host, size_t cap, int *port) {
  if (!s || !host || !cap || !port) return SLN_ERR_PARAM;
  const char *colon, *h = s;
  size_t hl;
  if (s[0] == '[') {
    const char *e = strchr(s, ']');
    if (!e || e[1] != ':') return SLN_ERR_PARAM;
    h = s + 1;
    hl = (size_t)(e - h);
    colon = e + 1;
  } else {
    colon = strrchr(s, ':');
    if (!colon) return SLN_ERR_PARAM;
    hl = (size_t)(colon - s);
    if (memchr(s, ':', hl)) return SLN_ERR_PARAM; /* bare IPv6 needs brackets */
  }
  if (hl == 0 || hl >= cap) return SLN_ERR_PARAM;
  const char *p = colon + 1;
  long v = 0;
  if (!*p) return SLN_ERR_PARAM;
  for (; *p; p++) {
    if (*p < '0' || *p > '9') return SLN_ERR_PARAM;
    v = 10 * v + (*p - '0');
    if (v > 65535) return SLN_ERR_PARAM;
  }
  memcpy(host, h, hl);
  host[hl] = 0;
  *port = (int)v;
  return SLN_OK;
}

static int resolve(const char *host, int port, int passive, struct addrinfo **res, char *why, size_t cap) {
  struct addrinfo hints;
  char ps[16];
  memset(&hints, 0, sizeof hints);
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV | (passive ? AI_PASSIVE : 0);
  snprintf(ps, sizeof ps, "%d", port);
  int e = getaddrinfo(host, ps, &hints, res);
  if (e) return say(why, cap, SLN_ERR_ADDR, "cannot resolve '%s': %s", host, gai_strerror(e));
  return SLN_OK;
}

/* ---- server ------------------------------------------------------------------------------------------ */
void sln_defaultServeOpts(sln_ServeOpts *o) {
  memset(o, 0, sizeof *o);
  o->maxClients = 8;
  o->idleTimeoutMs = 30000;
}

int sln_listen(const char *host, int port, char *addr, size_t addrCap, char *why, size_t whyCap) {
  if (!host || port < 0 || port > 65535) return say(why, whyCap, SLN_ERR_PARAM, "bad address");
  struct addrinfo *res, *a;
  int rc = resolve(host, port, 1, &res, why, whyCap), fd = -1, err = 0;
  if (rc < 0) return rc;
  for (a = res; a; a = a->ai_next) {
    fd = socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0) { err = errno; continue; }
    int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(fd, a->ai_addr, a->ai_addrlen) == 0 && listen(fd, 16) == 0 && setNonBlocking(fd) == 0) break;
    err = errno;
    close(fd);
    fd = -1;
  }
  freeaddrinfo(res);
  if (fd < 0) return say(why, whyCap, SLN_ERR_ADDR, "cannot listen on %s:%d: %s", host, port, strerror(err));
  if (addr && addrCap) {
    struct sockaddr_storage ss;
    socklen_t len = sizeof ss;
    if (getsockname(fd, (struct sockaddr *)&ss, &len) == 0) fmtAddr((struct sockaddr *)&ss, len, addr, addrCap);
    else snprintf(addr, addrCap, "?");
  }
  return fd;
}

typedef enum { CL_FREE, CL_SEND, CL_DRAIN } sln_ClState;
typedef struct {
  sln_ClState state;
  int fd;
  size_t pos;          /* bytes sent                                                              */
  double t0, last;     /* accept time, time of the last progress                                  */
  char peer[80];
} sln_Client;

static void finish(sln_Client *c, const sln_ServeOpts *o, size_t n, const char *how) {
  if (o->log) {
    if (how) fprintf(o->log, "client %s: %s after %zu of %zu bytes\n", c->peer, how, c->pos, n);
    else fprintf(o->log, "client %s: sent %zu bytes in %.0f ms\n", c->peer, n, nowMs() - c->t0);
    fflush(o->log);
  }
  close(c->fd);
  c->fd = -1;
  c->state = CL_FREE;
}

/* Bytes client c may send now, and else the time at which a full chunk is allowed (token bucket of
 * one chunk: the first chunk goes out at once, then `rate` bytes per second). */
static size_t allowance(const sln_Client *c, size_t n, double rate, size_t chunk, double now, double *wake) {
  size_t left = n - c->pos, want = left < chunk ? left : chunk;
  if (rate <= 0) return left;
  double budget = (double)chunk + rate * (now - c->t0) / 1e3 - (double)c->pos;
  if (budget >= (double)want) return want;
  *wake = c->t0 + 1e3 * ((double)c->pos + (double)want - (double)chunk) / rate;
  return 0;
}

int sln_serve(int lfd, const void *data, size_t n, const sln_ServeOpts *o, char *why, size_t whyCap) {
  if (lfd < 0 || (!data && n) || !o || o->maxClients < 1 || o->maxClients > SLN_MAX_CLIENTS || o->rate < 0 ||
      o->maxServed < 0 || o->idleTimeoutMs < 1)
    return say(why, whyCap, SLN_ERR_PARAM, "invalid server options");
  const uint8_t *bytes = data;
  int nc = o->maxClients;
  size_t chunk = 16384;
  if (o->rate > 0) {
    double c = o->rate / 20; /* about 20 writes per second on a throttled link */
    chunk = c < 1 ? 1 : c > 16384 ? 16384 : (size_t)c;
  }
  sln_Client *cl = calloc((size_t)nc, sizeof *cl);
  struct pollfd *pf = calloc((size_t)nc + 1, sizeof *pf);
  if (!cl || !pf) {
    free(cl);
    free(pf);
    return say(why, whyCap, SLN_ERR_MEMORY, "out of memory");
  }
  long accepted = 0, served = 0;
  int rc = SLN_OK;
  for (;;) {
    int active = 0;
    for (int i = 0; i < nc; i++) active += cl[i].state != CL_FREE;
    if (o->maxServed && served >= o->maxServed && !active) break;
    double now = nowMs(), wake = now + 1e9;
    int accepting = active < nc && (!o->maxServed || accepted < o->maxServed);
    pf[0].fd = accepting ? lfd : -1;
    pf[0].events = POLLIN;
    for (int i = 0; i < nc; i++) {
      sln_Client *c = &cl[i];
      pf[i + 1].fd = c->fd;
      pf[i + 1].events = 0;
      pf[i + 1].revents = 0;
      if (c->state == CL_FREE) { pf[i + 1].fd = -1; continue; }
      double w = c->last + (c->state == CL_SEND ? o->idleTimeoutMs : SLN_DRAIN_MS);
      pf[i + 1].events = POLLIN; /* the client sends nothing: readable means it closed (or misbehaves) */
      if (c->state == CL_DRAIN) {}
      else if (c->pos == n) w = now; /* nothing to send (empty data): drain at once */
      else if (allowance(c, n, o->rate, chunk, now, &w) > 0) pf[i + 1].events |= POLLOUT;
      if (w < wake) wake = w;
    }
    int pr = poll(pf, (nfds_t)nc + 1, accepting && !active ? -1 : msUntil(wake, now));
    if (pr < 0 && errno != EINTR) {
      rc = say(why, whyCap, SLN_ERR_IO, "poll: %s", strerror(errno));
      break;
    }
    now = nowMs();
    if (pr > 0 && accepting && (pf[0].revents & POLLIN)) {
      struct sockaddr_storage ss;
      socklen_t len = sizeof ss;
      int fd = accept(lfd, (struct sockaddr *)&ss, &len);
      if (fd >= 0) {
        int slot = 0;
        while (cl[slot].state != CL_FREE) slot++; /* accepting implies a free slot */
        sln_Client *c = &cl[slot];
        int one = 1;
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one); /* throttled chunks go out at once */
        memset(c, 0, sizeof *c);
        c->fd = fd;
        c->t0 = c->last = now;
        fmtAddr((struct sockaddr *)&ss, len, c->peer, sizeof c->peer);
        accepted++;
        if (setNonBlocking(fd) < 0) {
          finish(c, o, n, "cannot set non-blocking");
          served++;
        } else c->state = CL_SEND;
      } else if (errno == EMFILE || errno == ENFILE || errno == ENOBUFS || errno == ENOMEM) {
        poll(NULL, 0, 100); /* out of descriptors or memory: let clients finish instead of spinning */
      } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR && errno != ECONNABORTED) {
        rc = say(why, whyCap, SLN_ERR_IO, "accept: %s", strerror(errno));
        break;
      }
    }
    for (int i = 0; i < nc; i++) {
      sln_Client *c = &cl[i];
      short ev = pf[i + 1].revents;
      if (c->state == CL_SEND && (ev & (POLLIN | POLLHUP | POLLERR))) {
        uint8_t junk[512];
        ssize_t r = recv(c->fd, junk, sizeof junk, 0);
        if (r == 0 || (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
          finish(c, o, n, "closed by the client");
          served++;
          continue;
        }
      }
      if (c->state == CL_SEND) {
        double w;
        size_t can = c->pos < n ? allowance(c, n, o->rate, chunk, now, &w) : 0;
        if (c->pos < n && can == 0) { /* waiting for our own throttle is not the client's idleness */
          c->last = now;
          continue;
        }
        if (can > 0 && (ev & (POLLOUT | POLLERR | POLLHUP))) {
          ssize_t s = send(c->fd, bytes + c->pos, can, MSG_NOSIGNAL);
          if (s > 0) {
            c->pos += (size_t)s;
            c->last = now;
          } else if (s < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            finish(c, o, n, errno == EPIPE || errno == ECONNRESET ? "closed by the client" : strerror(errno));
            served++;
            continue;
          }
        }
        if (c->pos == n) { /* all sent: half-close, then wait for the client's close */
          shutdown(c->fd, SHUT_WR);
          c->state = CL_DRAIN;
          c->last = now;
        } else if (now - c->last >= o->idleTimeoutMs) {
          finish(c, o, n, "timed out");
          served++;
        }
      } else if (c->state == CL_DRAIN) {
        int closed = now - c->last >= SLN_DRAIN_MS; /* everything was sent; the client just did not close */
        if (!closed && (ev & (POLLIN | POLLERR | POLLHUP))) {
          uint8_t junk[512];
          ssize_t r = recv(c->fd, junk, sizeof junk, 0);
          closed = r == 0 || (r < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR);
        }
        if (closed) {
          finish(c, o, n, NULL);
          served++;
        }
      }
    }
  }
  for (int i = 0; i < nc; i++)
    if (cl[i].state != CL_FREE) close(cl[i].fd);
  free(cl);
  free(pf);
  return rc;
}

/* ---- client ------------------------------------------------------------------------------------------ */
void sln_defaultFetchOpts(sln_FetchOpts *o) {
  memset(o, 0, sizeof *o);
  o->timeoutMs = 10000;
  o->retries = 2;
  sl_defaultDParams(&o->dp);
}

/* One non-blocking connect to a, bounded by timeoutMs: the socket, or -errno (-ETIMEDOUT on timeout). */
static int connectOnce(const struct addrinfo *a, int timeoutMs) {
  int fd = socket(a->ai_family, a->ai_socktype, a->ai_protocol);
  if (fd < 0) return -errno;
  if (setNonBlocking(fd) < 0) {
    int e = errno;
    close(fd);
    return -e;
  }
  if (connect(fd, a->ai_addr, a->ai_addrlen) == 0) return fd;
  if (errno != EINPROGRESS && errno != EINTR) {
    int e = errno;
    close(fd);
    return -e;
  }
  double deadline = nowMs() + timeoutMs;
  for (;;) {
    struct pollfd p = {fd, POLLOUT, 0};
    int pr = poll(&p, 1, msUntil(deadline, nowMs()));
    if (pr < 0 && errno == EINTR) continue;
    if (pr <= 0) {
      int e = pr == 0 ? ETIMEDOUT : errno;
      close(fd);
      return -e;
    }
    int err = 0;
    socklen_t len = sizeof err;
    if (getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) < 0) err = errno;
    if (err) {
      close(fd);
      return -err;
    }
    return fd;
  }
}

static int connectTo(const char *host, int port, const sln_FetchOpts *o, char *why, size_t cap) {
  struct addrinfo *res;
  int rc = resolve(host, port, 0, &res, why, cap), err = 0;
  if (rc < 0) return rc;
  for (int attempt = 0; attempt <= o->retries; attempt++) {
    if (attempt) { /* back off 100, 200, 400 ... ms */
      int ms = 100 << (attempt - 1 < 5 ? attempt - 1 : 5);
      poll(NULL, 0, ms);
    }
    for (const struct addrinfo *a = res; a; a = a->ai_next) {
      int fd = connectOnce(a, o->timeoutMs);
      if (fd >= 0) {
        freeaddrinfo(res);
        return fd;
      }
      err = -fd;
    }
    if (err != ECONNREFUSED && err != ETIMEDOUT && err != EAGAIN && err != EINTR) break; /* no point retrying */
  }
  freeaddrinfo(res);
  int tries = o->retries + 1;
  if (err == ECONNREFUSED)
    return say(why, cap, SLN_ERR_REFUSED, "connection refused (%d attempt%s)", tries, tries > 1 ? "s" : "");
  if (err == ETIMEDOUT) return say(why, cap, SLN_ERR_TIMEOUT, "connection timed out (%d attempt%s)", tries, tries > 1 ? "s" : "");
  return say(why, cap, SLN_ERR_IO, "cannot connect: %s", strerror(err));
}

static int decodeError(int rc, const sln_FetchResult *r, char *why, size_t cap) {
  char lv[48] = "no level";
  if (r->lastLevel >= 0) snprintf(lv, sizeof lv, "levels 0..%d of %d decoded", r->lastLevel, r->levels);
  return say(why, cap, rc, "%s after %zu bytes (%s)", sl_errorName(rc), r->bytes, lv);
}

int sln_fetch(const char *host, int port, const sln_FetchOpts *o, sln_LevelFn fn, void *user,
              sln_FetchResult *r, char *why, size_t whyCap) {
  if (!host || !o || !r || port < 0 || port > 65535 || o->timeoutMs < 1 || o->retries < 0 || o->retries > 20)
    return say(why, whyCap, SLN_ERR_PARAM, "invalid fetch options");
  memset(r, 0, sizeof *r);
  r->lastLevel = r->levels = -1;
  sl_DCtx *d = sl_createDCtx(&o->dp);
  uint8_t *buf = malloc(65536);
  size_t keepCap = 0;
  if (!d || !buf) {
    sl_freeDCtx(d);
    free(buf);
    return say(why, whyCap, SLN_ERR_MEMORY, "out of memory");
  }
  int fd = connectTo(host, port, o, why, whyCap), rc = SLN_OK, done = 0;
  if (fd < 0) {
    sl_freeDCtx(d);
    free(buf);
    return fd;
  }
  double t0 = nowMs();
  for (;;) {
    struct pollfd p = {fd, POLLIN, 0};
    int pr = poll(&p, 1, o->timeoutMs);
    if (pr < 0 && errno == EINTR) continue;
    if (pr < 0) {
      rc = say(why, whyCap, SLN_ERR_IO, "poll: %s", strerror(errno));
      break;
    }
    if (pr == 0) {
      if (done) { /* the frame is complete; the server just did not close: accept it */
        r->complete = 1;
        break;
      }
      rc = say(why, whyCap, SLN_ERR_TIMEOUT, "no data for %d ms after %zu bytes", o->timeoutMs, r->bytes);
      break;
    }
    ssize_t got = recv(fd, buf, 65536, 0);
    if (got < 0 && (errno == EINTR || errno == EAGAIN || errno == EWOULDBLOCK)) continue;
    if (got < 0) {
      rc = say(why, whyCap, SLN_ERR_IO, "%s after %zu bytes", errno == ECONNRESET ? "connection reset" : strerror(errno), r->bytes);
      break;
    }
    if (got == 0) { /* the server closed: the frame must be exactly complete */
      rc = sl_endOfInput(d);
      if (rc < 0) decodeError(rc, r, why, whyCap);
      else r->complete = 1;
      break;
    }
    if (done) { /* the frame ended exactly here: anything more breaks the protocol */
      rc = decodeError(SL_ERR_TRAILING, r, why, whyCap);
      break;
    }
    if (o->keepBytes) { /* bounded: sl_feed rejects anything beyond the frame's bound first */
      if (r->bytes + (size_t)got > keepCap) {
        size_t cap = keepCap ? keepCap : 65536;
        while (cap < r->bytes + (size_t)got) cap *= 2;
        uint8_t *nb = realloc(r->data, cap);
        if (!nb) {
          rc = say(why, whyCap, SLN_ERR_MEMORY, "out of memory");
          break;
        }
        r->data = nb;
        keepCap = cap;
      }
      memcpy(r->data + r->bytes, buf, (size_t)got);
    }
    r->bytes += (size_t)got;
    r->ms = nowMs() - t0;
    rc = sl_feed(d, buf, (size_t)got);
    sl_Level lv;
    while (rc >= 0 && (rc = sl_nextLevel(d, &lv)) == SL_OK) {
      r->lastLevel = lv.level;
      r->levels = lv.levels;
      if (fn && fn(user, &lv, r->bytes, r->ms)) {
        r->stopped = 1;
        break;
      }
    }
    if (r->stopped) {
      rc = SLN_OK;
      break;
    }
    if (rc < 0) {
      decodeError(rc, r, why, whyCap);
      break;
    }
    if (rc == SL_DONE) done = 1;
    rc = SLN_OK;
  }
  r->ms = nowMs() - t0;
  if (r->levels < 0) {
    sl_frameInfo fi;
    if (o->keepBytes && r->data && sl_getFrameInfo(&fi, r->data, r->bytes) == SL_OK) r->levels = (int)fi.levels;
  }
  close(fd);
  sl_freeDCtx(d);
  free(buf);
  return rc;
}
