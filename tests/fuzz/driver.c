/* driver.c -- replays fuzz inputs without libFuzzer: link with one fuzz_*.c target, then
 *   replay_decode FILE|DIR...   runs LLVMFuzzerTestOneInput on every file (directories: every regular file
 *                               in them, sorted by name), each from an exact-size heap copy.
 * A broken property aborts inside the target; the driver prints the name of each file before running it
 * when FZ_VERBOSE is set, so the culprit is known. Built with FZ_NO_MAIN, it provides fz_replay() only
 * (tests/t_fuzzcorpus.c uses it for all targets in one program). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef int (*fz_Target)(const uint8_t *data, size_t size);

static int fz_readFile(const char *path, uint8_t **data, size_t *size) {
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  size_t cap = 4096, n = 0;
  uint8_t *b = malloc(cap);
  for (;;) {
    if (!b) break;
    n += fread(b + n, 1, cap - n, f);
    if (n < cap) break;
    uint8_t *nb = realloc(b, 2 * cap);
    if (!nb) { free(b); b = NULL; break; }
    b = nb;
    cap *= 2;
  }
  int bad = !b || ferror(f);
  fclose(f);
  if (bad) { free(b); return -1; }
  /* exact-size copy: ASan flags any read past the input */
  uint8_t *e = malloc(n ? n : 1);
  if (!e) { free(b); return -1; }
  memcpy(e, b, n);
  free(b);
  *data = e;
  *size = n;
  return 0;
}

static int fz_cmpStr(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Runs target on path (a file, or every regular file of a directory). Returns the number of inputs run,
 * or -1 if path cannot be read. */
static long fz_replay(fz_Target target, const char *path, int verbose) {
  struct stat st;
  if (stat(path, &st) != 0) return -1;
  if (!S_ISDIR(st.st_mode)) {
    uint8_t *data;
    size_t size;
    if (fz_readFile(path, &data, &size) != 0) return -1;
    if (verbose) fprintf(stderr, "replay %s (%zu bytes)\n", path, size);
    target(data, size);
    free(data);
    return 1;
  }
  DIR *dir = opendir(path);
  if (!dir) return -1;
  char **names = NULL;
  size_t n = 0, cap = 0;
  struct dirent *e;
  while ((e = readdir(dir)) != NULL) {
    if (e->d_name[0] == '.') continue;
    if (n == cap) {
      cap = cap ? 2 * cap : 64;
      char **nn = realloc(names, cap * sizeof *names);
      if (!nn) break;
      names = nn;
    }
    size_t len = strlen(path) + strlen(e->d_name) + 2;
    if (!(names[n] = malloc(len))) break;
    snprintf(names[n++], len, "%s/%s", path, e->d_name);
  }
  closedir(dir);
  if (n) qsort(names, n, sizeof *names, fz_cmpStr);
  long runs = 0;
  for (size_t i = 0; i < n; i++) {
    if (stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
      long r = fz_replay(target, names[i], verbose);
      if (r > 0) runs += r;
    }
    free(names[i]);
  }
  free(names);
  return runs;
}

#ifndef FZ_NO_MAIN
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s FILE|DIR...  (replays fuzz inputs through the linked target)\n", argv[0]);
    return 2;
  }
  int verbose = getenv("FZ_VERBOSE") != NULL;
  long runs = 0;
  for (int i = 1; i < argc; i++) {
    long r = fz_replay(LLVMFuzzerTestOneInput, argv[i], verbose);
    if (r < 0) {
      fprintf(stderr, "%s: cannot read %s\n", argv[0], argv[i]);
      return 1;
    }
    runs += r;
  }
  printf("replayed %ld inputs\n", runs);
  return 0;
}
#endif
