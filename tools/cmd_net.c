#define _POSIX_C_SOURCE 200809L
/* cmd_net.c -- `sublift serve` and `sublift fetch`: progressive streaming of a .slift stream over TCP
 * (net/sl_net.h has the protocol: the raw stream bytes, then close). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "cli.h"
#include "mesh.h"
#include "sl_net.h"
#include "sublift.h"

#define NET_MAX_FILE ((size_t)1 << 30)
#define NET_DEFAULT_PORT 7373


/* Whole file into memory, its size checked first. */
static int slurp(const char *path, uint8_t **buf, size_t *n, char *why, size_t cap) {
  FILE *f = fopen(path, "rb");
  struct stat st;
  if (!f) return snprintf(why, cap, "cannot open %s: %s", path, strerror(errno)), -1;
  if (fstat(fileno(f), &st) < 0 || !S_ISREG(st.st_mode) || (uint64_t)st.st_size > NET_MAX_FILE) {
    fclose(f);
    return snprintf(why, cap, "%s: not a regular file of at most %zu bytes", path, NET_MAX_FILE), -1;
  }
  size_t len = (size_t)st.st_size;
  uint8_t *b = malloc(len ? len : 1);
  if (!b || fread(b, 1, len, f) != len) {
    free(b);
    fclose(f);
    return snprintf(why, cap, "cannot read %s", path), -1;
  }
  fclose(f);
  *buf = b;
  *n = len;
  return 0;
}

/* ---- serve ------------------------------------------------------------------------------------------- */
static void serveUsage(FILE *f) {
  fprintf(f, "usage: sublift serve STREAM.slift [--port P] [--host H] [--rate BYTES_PER_S] [--once]\n"
             "                    [--max-clients N]\n\n"
             "Serve a stream to every client that connects: the raw .slift bytes, then close (the stream is\n"
             "coarse level first, so `sublift fetch` shows level 0 after the first few hundred bytes).\n"
             "Prints \"listening on HOST:PORT\" on stdout once ready, one line per client on stderr.\n"
             "  --port P         TCP port (default %d; 0 = an ephemeral port, printed)\n"
             "  --host H         address to bind (default 127.0.0.1: this machine only)\n"
             "  --rate R         send at most R bytes per second to each client (simulates a slow link)\n"
             "  --once           exit after one client\n"
             "  --max-clients N  clients served at the same time (default 8; others wait)\n", NET_DEFAULT_PORT);
}

int cmd_serve(int argc, char **argv) {
  const char *in = NULL, *host = "127.0.0.1";
  int port = NET_DEFAULT_PORT;
  sln_ServeOpts o;
  sln_defaultServeOpts(&o);
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) { serveUsage(stdout); return 0; }
    else if (!strcmp(a, "--port") && more) { if (cli_parseInt("serve", a, argv[++i], 0, 65535, &port)) return 2; }
    else if (!strcmp(a, "--host") && more) host = argv[++i];
    else if (!strcmp(a, "--rate") && more) { if (cli_parseNum("serve", a, argv[++i], 1, 1e12, &o.rate)) return 2; }
    else if (!strcmp(a, "--once")) o.maxServed = 1;
    else if (!strcmp(a, "--max-clients") && more) { if (cli_parseInt("serve", a, argv[++i], 1, 1024, &o.maxClients)) return 2; }
    else if (a[0] == '-' && a[1]) { cli_fail("serve", "unknown or incomplete option '%s'", a); serveUsage(stderr); return 2; }
    else if (!in) in = a;
    else return cli_fail("serve", "more than one input file"), 2;
  }
  if (!in) { serveUsage(stderr); return 2; }
  uint8_t *buf;
  size_t n;
  char why[512], addr[96];
  if (slurp(in, &buf, &n, why, sizeof why)) return cli_fail("serve", "%s", why);
  sl_frameInfo fi;
  int rc = sl_getFrameInfo(&fi, buf, n);
  if (rc != SL_OK) { /* a damaged body is served as is (clients detect it); a non-stream is refused */
    free(buf);
    return cli_fail("serve", "%s: %s", in, rc == SL_AGAIN ? sl_errorName(SL_ERR_TRUNCATED) : sl_errorName(rc));
  }
  int fd = sln_listen(host, port, addr, sizeof addr, why, sizeof why);
  if (fd < 0) {
    free(buf);
    return cli_fail("serve", "%s", why);
  }
  printf("listening on %s\n", addr);
  fflush(stdout);
  o.log = stderr;
  rc = sln_serve(fd, buf, n, &o, why, sizeof why);
  close(fd);
  free(buf);
  return rc < 0 ? cli_fail("serve", "%s", why) : 0;
}

/* ---- fetch ------------------------------------------------------------------------------------------- */
static void fetchUsage(FILE *f) {
  fprintf(f, "usage: sublift fetch HOST:PORT [-o OUT." CLI_MESH_EXT "] [--level K] [--int] [--timeout S]\n"
             "                    [--retries N]\n\n"
             "Receive a stream from `sublift serve` and decode it while it arrives: one line per level\n"
             "(level, vertices, faces, bytes received so far, ms since connect). -o writes the finest level\n"
             "(exactly what `sublift decode` writes for the same stream).\n"
             "  --level K    stop after level K and write its true-scale preview (floats)\n"
             "  --int        keep integer coordinates in the output (as decode --int)\n"
             "  --timeout S  give up when connecting or waiting for data takes longer than S s (default 10)\n"
             "  --retries N  extra connection attempts after a refusal (default 2, 100 ms apart and doubling)\n");
}

typedef struct {
  int target;          /* level to stop at, -1: the whole stream */
  int want;            /* keep a preview of the target level (-o with --level K < L) */
  mesh_Mesh prev;      /* that preview, unscaled until the header is known */
  int failed;
} fetch_State;

static int onLevel(void *user, const sl_Level *lv, size_t bytes, double ms) {
  fetch_State *s = user;
  printf("level %d: %u vertices, %u faces, %zu bytes, %.1f ms\n", lv->level, lv->vertexCount, lv->faceCount, bytes, ms);
  fflush(stdout);
  if (s->target < 0 || lv->level != s->target || lv->level == lv->levels) return 0;
  if (s->want) {
    mesh_Mesh *m = &s->prev;
    m->nv = lv->vertexCount;
    m->nf = lv->faceCount;
    m->fpos = malloc(3 * (size_t)m->nv * sizeof *m->fpos);
    m->faceStart = malloc(((size_t)m->nf + 1) * sizeof *m->faceStart);
    m->faceIdx = malloc(((size_t)lv->faceStart[m->nf] + 1) * sizeof *m->faceIdx);
    if (!m->fpos || !m->faceStart || !m->faceIdx) s->failed = 1;
    else {
      memcpy(m->fpos, lv->preview, 3 * (size_t)m->nv * sizeof *m->fpos);
      memcpy(m->faceStart, lv->faceStart, ((size_t)m->nf + 1) * sizeof *m->faceStart);
      memcpy(m->faceIdx, lv->faceIndex, (size_t)lv->faceStart[m->nf] * sizeof *m->faceIdx);
    }
  }
  return 1;
}

int cmd_fetch(int argc, char **argv) {
  const char *where = NULL, *out = NULL;
  int level = -1, asInt = 0;
  double timeout = 10;
  sln_FetchOpts o;
  sln_defaultFetchOpts(&o);
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    int more = i + 1 < argc;
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) { fetchUsage(stdout); return 0; }
    else if (!strcmp(a, "-o") && more) out = argv[++i];
    else if (!strcmp(a, "--level") && more) { if (cli_parseInt("fetch", a, argv[++i], 0, SL_MAX_LEVELS, &level)) return 2; }
    else if (!strcmp(a, "--int")) asInt = 1;
    else if (!strcmp(a, "--timeout") && more) { if (cli_parseNum("fetch", a, argv[++i], 0.001, 86400, &timeout)) return 2; }
    else if (!strcmp(a, "--retries") && more) { if (cli_parseInt("fetch", a, argv[++i], 0, 20, &o.retries)) return 2; }
    else if (a[0] == '-' && a[1]) { cli_fail("fetch", "unknown or incomplete option '%s'", a); fetchUsage(stderr); return 2; }
    else if (!where) where = a;
    else return cli_fail("fetch", "more than one address"), 2;
  }
  if (!where) { fetchUsage(stderr); return 2; }
  char host[256], why[512];
  int port;
  if (sln_parseAddr(where, host, sizeof host, &port) < 0) return cli_fail("fetch", "'%s' is not HOST:PORT", where), 2;
  o.timeoutMs = (int)(timeout * 1e3 + 0.5);
  if (o.timeoutMs < 1) o.timeoutMs = 1;
  o.keepBytes = out != NULL;
  fetch_State st;
  memset(&st, 0, sizeof st);
  st.target = level;
  st.want = out != NULL;
  sln_FetchResult r;
  int rc = sln_fetch(host, port, &o, onLevel, &st, &r, why, sizeof why);
  if (rc < 0 || st.failed) {
    free(r.data);
    mesh_free(&st.prev);
    return cli_fail("fetch", "%s: %s", where, rc < 0 ? why : "out of memory");
  }
  if (r.stopped) printf("stopped after level %d: %zu bytes in %.1f ms\n", r.lastLevel, r.bytes, r.ms);
  else printf("complete: %d levels, %zu bytes in %.1f ms\n", r.levels, r.bytes, r.ms);
  fflush(stdout);
  if (!out) return 0;
  sl_frameInfo fi;
  mesh_Mesh m;
  memset(&m, 0, sizeof m);
  if (sl_getFrameInfo(&fi, r.data, r.bytes) != SL_OK) { /* cannot happen after a decoded level */
    free(r.data);
    mesh_free(&st.prev);
    return cli_fail("fetch", "%s: no stream header received", where);
  }
  if (r.stopped) { /* level K's preview, at true scale, as `decode --level K` writes it */
    m = st.prev;
    for (size_t i = 0; i < 3 * (size_t)m.nv; i++)
      if (fi.hasQuant) m.fpos[i] = fi.origin[i % 3] + fi.step * m.fpos[i];
  } else { /* the finest level, through the same one-shot decoder as `decode` */
    sl_Mesh s;
    rc = sl_decompress(&s, r.data, r.bytes, &o.dp);
    if (rc < 0) {
      free(r.data);
      return cli_fail("fetch", "%s: %s", where, sl_errorName(rc));
    }
    cli_takeMesh(&m, &s);
  }
  free(r.data);
  mesh_WriteOpts wo;
  memset(&wo, 0, sizeof wo);
  wo.asFloat = m.ipos && m.hasQuant && !asInt;
  mesh_Err err = {{0}};
  rc = cli_writeMesh(&m, out, &wo, &err);
  mesh_free(&m);
  if (rc < 0) return cli_fail("fetch", "%s", err.msg);
  return 0;
}
