#define _POSIX_C_SOURCE 200809L
/* t_net.c -- net/sl_net.h on loopback (127.0.0.1, ephemeral ports): address parsing, a forked server
 * per case (exact bytes, levels in order, early stop, garbage, empty, trailing bytes, keep-order), a
 * listener that never accepts (client timeout), a closed port (refused), and a client that never reads
 * (server idle timeout). Every wait is bounded by the library's timeouts. */
#include <poll.h>
#include <signal.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <netinet/in.h>
#include "mesh.h"
#include "remesh.h"
#include "sl_net.h"
#include "sublift.h"
#include "test.h"

static double nowMs(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return 1e3 * (double)t.tv_sec + 1e-6 * (double)t.tv_nsec;
}

static int portOf(const char *addr) {
  const char *c = strrchr(addr, ':');
  return c ? atoi(c + 1) : -1;
}

/* Fork a server for data[0..n) that serves `clients` clients and exits; returns its pid, sets *port. */
static pid_t spawn(const void *data, size_t n, double rate, long clients, int *port) {
  char addr[96], why[256];
  int fd = sln_listen("127.0.0.1", 0, addr, sizeof addr, why, sizeof why);
  if (fd < 0) {
    fprintf(stderr, "listen: %s\n", why);
    return -1;
  }
  *port = portOf(addr);
  pid_t pid = fork();
  if (pid == 0) {
    sln_ServeOpts o;
    sln_defaultServeOpts(&o);
    o.rate = rate;
    o.maxServed = clients;
    o.idleTimeoutMs = 5000;
    int rc = sln_serve(fd, data, n, &o, why, sizeof why);
    _exit(rc == SLN_OK ? 0 : 3);
  }
  close(fd);
  return pid;
}

/* The server's exit status; kills it if it has not exited within 5 s (then returns -1). */
static int reap(pid_t pid) {
  int st = 0;
  for (int i = 0; i < 500; i++) {
    if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    poll(NULL, 0, 10);
  }
  kill(pid, SIGKILL);
  waitpid(pid, &st, 0);
  return -1;
}

typedef struct {
  int count, stopAt, inOrder;
  size_t lastBytes;
  uint32_t nv[SL_MAX_LEVELS + 1];
} lv_Log;

static int onLevel(void *user, const sl_Level *lv, size_t bytes, double ms) {
  lv_Log *g = user;
  if (lv->level != g->count || bytes < g->lastBytes || ms < 0) g->inOrder = 0;
  if (lv->level <= SL_MAX_LEVELS) g->nv[lv->level] = lv->vertexCount;
  g->count++;
  g->lastBytes = bytes;
  return lv->level == g->stopAt;
}

/* Serve data to one client, fetch it; returns the fetch result code. */
static int roundTrip(const void *data, size_t n, double rate, int stopAt, lv_Log *g, sln_FetchResult *r,
                     int *serverExit) {
  int port;
  pid_t pid = spawn(data, n, rate, 1, &port);
  if (pid < 0) return -999;
  sln_FetchOpts o;
  sln_defaultFetchOpts(&o);
  o.keepBytes = 1;
  o.timeoutMs = 5000;
  memset(g, 0, sizeof *g);
  g->stopAt = stopAt;
  g->inOrder = 1;
  char why[256] = "";
  int rc = sln_fetch("127.0.0.1", port, &o, onLevel, g, r, why, sizeof why);
  *serverExit = reap(pid);
  return rc;
}

static uint8_t *makeStream(int levels, int keepOrder, size_t *n, sl_encodeInfo *info) {
  mesh_Mesh m;
  mesh_Err err = {{0}};
  memset(&m, 0, sizeof m);
  if (rm_presetMesh("two-blobs", LIFT_TOPO_QUAD, levels, &m, NULL, &err) < 0) {
    fprintf(stderr, "preset: %s\n", err.msg);
    return NULL;
  }
  sl_Mesh s = {m.nv, m.ipos, m.nf, m.faceStart, m.faceIdx, m.hasQuant, {m.origin[0], m.origin[1], m.origin[2]}, m.step};
  sl_cParams p;
  sl_defaultCParams(&p);
  p.keepOrder = keepOrder;
  void *buf = NULL;
  char why[256];
  int rc = sl_compressAlloc(&buf, n, &s, &p, info, why, sizeof why);
  mesh_free(&m);
  if (rc < 0) fprintf(stderr, "encode: %s\n", why);
  return rc < 0 ? NULL : buf;
}

static void testAddr(t_Counts *tc) {
  char h[64];
  int port = -1;
  CHECK(tc, sln_parseAddr("127.0.0.1:8080", h, sizeof h, &port) == SLN_OK && !strcmp(h, "127.0.0.1") && port == 8080);
  CHECK(tc, sln_parseAddr("[::1]:0", h, sizeof h, &port) == SLN_OK && !strcmp(h, "::1") && port == 0);
  CHECK(tc, sln_parseAddr("localhost:65535", h, sizeof h, &port) == SLN_OK && port == 65535);
  const char *bad[] = {"127.0.0.1", "127.0.0.1:", ":80", "h:65536", "h:8a", "h:-1", "::1:80", "[::1]80", "[::1]", ""};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++)
    CHECKF(tc, sln_parseAddr(bad[i], h, sizeof h, &port) == SLN_ERR_PARAM, "'%s' accepted", bad[i]);
  CHECK(tc, sln_parseAddr("abcdefgh:1", h, 8, &port) == SLN_ERR_PARAM); /* host longer than the buffer */
}

static void testStreams(t_Counts *tc) {
  size_t n;
  sl_encodeInfo info;
  uint8_t *s = makeStream(3, 0, &n, &info);
  CHECK(tc, s != NULL);
  if (!s) return;
  lv_Log g;
  sln_FetchResult r;
  int ex;

  /* whole stream, throttled to about 10 writes: every level in order, the exact bytes kept */
  int rc = roundTrip(s, n, (double)n * 2, -1, &g, &r, &ex);
  CHECKF(tc, rc == SLN_OK, "rc %d", rc);
  CHECK(tc, ex == 0);
  CHECK(tc, r.complete && !r.stopped && r.bytes == n && r.levels == 3 && r.lastLevel == 3);
  CHECK(tc, r.data && !memcmp(r.data, s, n));
  CHECK(tc, g.count == 4 && g.inOrder && g.lastBytes == n);
  for (int k = 0; k <= 3; k++) CHECK(tc, g.nv[k] == info.vertexCount[k]);
  free(r.data);

  /* stop after level 0: fewer bytes than the stream, and the server still exits cleanly */
  rc = roundTrip(s, n, (double)n * 2, 0, &g, &r, &ex);
  CHECK(tc, rc == SLN_OK && r.stopped && !r.complete && r.lastLevel == 0 && g.count == 1);
  CHECKF(tc, r.bytes < n, "%zu of %zu bytes", r.bytes, n);
  CHECK(tc, ex == 0);
  free(r.data);

  /* every prefix length class: cut after the header, in the middle, one byte short */
  size_t cuts[] = {0, 7, n / 3, n - 1};
  for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
    rc = roundTrip(s, cuts[i], 0, -1, &g, &r, &ex);
    CHECKF(tc, rc == SL_ERR_TRUNCATED, "cut %zu: rc %d", cuts[i], rc);
    CHECK(tc, r.bytes == cuts[i] && !r.complete && ex == 0);
    free(r.data);
  }

  /* trailing bytes: the same stream twice */
  uint8_t *two = malloc(2 * n);
  memcpy(two, s, n);
  memcpy(two + n, s, n);
  rc = roundTrip(two, 2 * n, 0, -1, &g, &r, &ex);
  CHECKF(tc, rc == SL_ERR_TRAILING, "rc %d", rc);
  CHECK(tc, g.count == 4); /* every level was still delivered before the extra bytes showed */
  free(r.data);

  /* one flipped bit anywhere after the header: an error, never a crash or a hang */
  int errs = 0, trials = 0;
  unsigned long long seed = 7;
  sl_frameInfo fi;
  sl_getFrameInfo(&fi, s, n);
  for (int t = 0; t < 6; t++) {
    memcpy(two, s, n);
    size_t at = fi.headerSize + (size_t)(t_rand(&seed) % (n - fi.headerSize));
    two[at] ^= (uint8_t)(1u << (t_rand(&seed) % 8));
    rc = roundTrip(two, n, 0, -1, &g, &r, &ex);
    trials++;
    errs += rc == SL_ERR_CORRUPT || rc == SL_ERR_TRUNCATED; /* a CRC, or a length field that now overruns */
    free(r.data);
  }
  CHECKF(tc, errs == trials, "%d of %d flips reported as corrupt or truncated", errs, trials);

  /* not a stream */
  const char junk[] = "GET / HTTP/1.0\r\n\r\n and some more bytes to fill a header";
  rc = roundTrip(junk, sizeof junk, 0, -1, &g, &r, &ex);
  CHECKF(tc, rc == SL_ERR_VERSION || rc == SL_ERR_CORRUPT, "rc %d", rc);
  CHECK(tc, g.count == 0 && r.lastLevel == -1);
  free(r.data);
  free(two);
  free(s);

  /* keep-order: the kept bytes decode one-shot to the input order */
  s = makeStream(2, 1, &n, &info);
  CHECK(tc, s != NULL);
  if (!s) return;
  rc = roundTrip(s, n, 0, -1, &g, &r, &ex);
  CHECK(tc, rc == SLN_OK && r.complete && r.bytes == n && r.data && !memcmp(r.data, s, n) && g.count == 3);
  free(r.data);
  free(s);
}

static void testFailures(t_Counts *tc) {
  char addr[96], why[256];
  sln_FetchOpts o;
  sln_defaultFetchOpts(&o);
  sln_FetchResult r;

  /* a listener that never accepts: the connection completes from the backlog, no byte ever comes */
  int fd = sln_listen("127.0.0.1", 0, addr, sizeof addr, why, sizeof why);
  CHECK(tc, fd >= 0);
  o.timeoutMs = 200;
  double t0 = nowMs();
  int rc = sln_fetch("127.0.0.1", portOf(addr), &o, NULL, NULL, &r, why, sizeof why);
  double dt = nowMs() - t0;
  CHECKF(tc, rc == SLN_ERR_TIMEOUT, "rc %d: %s", rc, why);
  CHECKF(tc, dt >= 150 && dt < 3000, "%.0f ms", dt);
  CHECK(tc, strstr(why, "no data") != NULL);

  /* the same port once closed: refused, after exactly the bounded retries */
  close(fd);
  o.retries = 1;
  t0 = nowMs();
  rc = sln_fetch("127.0.0.1", portOf(addr), &o, NULL, NULL, &r, why, sizeof why);
  dt = nowMs() - t0;
  CHECKF(tc, rc == SLN_ERR_REFUSED, "rc %d: %s", rc, why);
  CHECK(tc, strstr(why, "refused (2 attempts)") != NULL);
  CHECKF(tc, dt >= 90 && dt < 3000, "%.0f ms", dt); /* one 100 ms back-off */

  /* a client that never reads: the server drops it after its idle timeout and returns */
  fd = sln_listen("127.0.0.1", 0, addr, sizeof addr, why, sizeof why);
  int c = socket(AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in sa;
  memset(&sa, 0, sizeof sa);
  sa.sin_family = AF_INET;
  sa.sin_port = htons((uint16_t)portOf(addr));
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  int small = 4096;
  setsockopt(c, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  CHECK(tc, connect(c, (struct sockaddr *)&sa, sizeof sa) == 0);
  size_t big = (size_t)64 << 20; /* more than loopback buffers hold */
  uint8_t *data = calloc(big, 1);
  sln_ServeOpts so;
  sln_defaultServeOpts(&so);
  so.maxServed = 1;
  so.idleTimeoutMs = 200;
  t0 = nowMs();
  rc = data ? sln_serve(fd, data, big, &so, why, sizeof why) : -1;
  dt = nowMs() - t0;
  CHECKF(tc, rc == SLN_OK, "rc %d: %s", rc, why);
  CHECKF(tc, dt >= 150 && dt < 5000, "%.0f ms", dt);
  free(data);
  close(c);
  close(fd);

  /* bad arguments */
  CHECK(tc, sln_listen("127.0.0.1", 70000, NULL, 0, why, sizeof why) == SLN_ERR_PARAM);
  so.maxClients = 0;
  CHECK(tc, sln_serve(0, "x", 1, &so, why, sizeof why) == SLN_ERR_PARAM);
  o.timeoutMs = 0;
  CHECK(tc, sln_fetch("127.0.0.1", 1, &o, NULL, NULL, &r, why, sizeof why) == SLN_ERR_PARAM);
}

int main(void) {
  t_Counts tc = {0, 0};
  signal(SIGPIPE, SIG_IGN); /* belt and braces: the library already sends with MSG_NOSIGNAL */
  testAddr(&tc);
  testStreams(&tc);
  testFailures(&tc);
  return t_report("t_net", &tc);
}
