/* sl_net.h -- progressive streaming of .slift streams over TCP (POSIX sockets only).
 *
 * Protocol: the server writes the raw bytes of one .slift stream to every client that connects and then
 * closes its side. There is no request, no framing and no handshake: a .slift stream is self-delimiting
 * (its header bounds the frame and the decoder knows where it ends), and it is ordered coarse level first,
 * so a client can show level 0 after a few hundred bytes and refine as the later blocks arrive. A client
 * that has seen enough simply closes; it never sends anything (the server discards what it gets and
 * takes the client's end of file as its close). Bytes after the frame, or an early close, are errors for
 * the client.
 *
 * Return values: SLN_OK (0) or a negative code: SLN_ERR_* below, or a codec error SL_ERR_* (sublift.h)
 * passed through from the decoder (SL_ERR_TRUNCATED, SL_ERR_CORRUPT, ...). Every failing call writes a
 * one-line reason into why[0..whyCap) (why may be NULL). No global state; every wait is a poll() with a
 * timeout, and connection attempts are bounded.
 */
#ifndef SL_NET_H
#define SL_NET_H

#include <stddef.h>
#include <stdio.h>
#include "sublift.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
  SLN_OK = 0,
  SLN_ERR_PARAM = -101,   /* bad argument or address syntax                                   */
  SLN_ERR_ADDR = -102,    /* the host does not resolve, or cannot bind/listen there            */
  SLN_ERR_REFUSED = -103, /* connection refused (after the bounded retries)                     */
  SLN_ERR_TIMEOUT = -104, /* connecting or waiting for data took longer than the timeout        */
  SLN_ERR_IO = -105,      /* another socket error (reset, unreachable, ...)                     */
  SLN_ERR_MEMORY = -106   /* allocation failed                                                  */
};

/* Split "HOST:PORT" or "[V6ADDR]:PORT" into host (NUL-terminated, cap bytes) and port 0..65535. */
int sln_parseAddr(const char *s, char *host, size_t cap, int *port);

/* ---- server ------------------------------------------------------------------------------------------ */
typedef struct {
  double rate;        /* bytes per second to each client (a slow link); 0 = as fast as possible  */
  int maxClients;     /* clients served at the same time (default 8); more wait in the backlog  */
  long maxServed;     /* return after this many clients have been served (0 = never)            */
  int idleTimeoutMs;  /* drop a client that takes no byte for this long (default 30000)          */
  FILE *log;          /* one line per finished client, or NULL                                    */
} sln_ServeOpts;
void sln_defaultServeOpts(sln_ServeOpts *o);

/* Bind and listen on host:port (port 0 = an ephemeral port). Returns the socket (>= 0) or an error;
 * addr (may be NULL) receives the bound address as "HOST:PORT". */
int sln_listen(const char *host, int port, char *addr, size_t addrCap, char *why, size_t whyCap);

/* Serve data[0..n) to every client that connects on the listening socket fd, single-threaded over
 * poll(). Returns SLN_OK after o->maxServed clients (never if 0), or an error of the listening socket.
 * A client that closes early or stalls is dropped and logged; it does not stop the server. The caller
 * closes fd. */
int sln_serve(int fd, const void *data, size_t n, const sln_ServeOpts *o, char *why, size_t whyCap);

/* ---- client ------------------------------------------------------------------------------------------ */
typedef struct {
  int timeoutMs;      /* connect, and every wait for more data (default 10000)                  */
  int retries;        /* extra connection attempts after a refusal or timeout (default 2)       */
  int keepBytes;      /* keep a copy of the received bytes in sln_FetchResult.data               */
  sl_dParams dp;      /* decoder limits (sl_defaultDParams)                                      */
} sln_FetchOpts;
void sln_defaultFetchOpts(sln_FetchOpts *o);

typedef struct {
  size_t bytes;       /* bytes received                                                          */
  int lastLevel;      /* finest level delivered to the callback, -1 if none                     */
  int levels;         /* the stream's finest level (from its header), -1 if not known           */
  int complete;       /* the whole frame arrived and the server closed right after it           */
  int stopped;        /* the callback asked to stop                                             */
  double ms;          /* since the connection was established                                   */
  uint8_t *data;      /* keepBytes: the received bytes (free() it), else NULL                    */
} sln_FetchResult;

/* Called as each level completes, coarse first. bytes = received so far, ms = since connect. Return
 * non-zero to stop (sln_fetch then closes the connection and returns SLN_OK with stopped set). The
 * level's pointers are valid only during the call. */
typedef int (*sln_LevelFn)(void *user, const sl_Level *lv, size_t bytes, double ms);

/* Connect to host:port, feed everything received to a progressive decoder and call fn for each level.
 * SLN_OK when the stream was complete (or fn stopped it); otherwise an error, with r filled as far as
 * it got (r->data is set with keepBytes either way). */
int sln_fetch(const char *host, int port, const sln_FetchOpts *o, sln_LevelFn fn, void *user,
              sln_FetchResult *r, char *why, size_t whyCap);

#ifdef __cplusplus
}
#endif
#endif
