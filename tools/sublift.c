/* sublift.c -- command dispatch. Each subcommand lives in tools/cmd_<name>.c. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include "cli.h"

static const cli_Command k_commands[] = {
  {"info", "describe a mesh file or a .slift stream", cmd_info},
  {"remesh", "remesh an isosurface into a semi-regular integer mesh", cmd_remesh},
  {"encode", "compress a mesh with subdivision connectivity to a .slift stream", cmd_encode},
  {"decode", "decompress a .slift stream (optionally only up to a level)", cmd_decode},
  {"verify", "check that a stream decodes to exactly a given mesh", cmd_verify},
  {"serve", "serve a .slift stream over TCP to progressive clients", cmd_serve},
  {"fetch", "receive a stream from `sublift serve`, decoding each level as it arrives", cmd_fetch},
  {"demo", "the main job: remesh a built-in isosurface, encode, decode, verify, print sizes", cmd_demo},
};

int cli_fail(const char *cmd, const char *fmt, ...) {
  va_list ap;
  fprintf(stderr, "sublift %s: ", cmd);
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fputc('\n', stderr);
  return 1;
}

static void usage(FILE *f) {
  fprintf(f, "sublift -- lossless wavelet compression of meshes with subdivision connectivity\n\n"
             "usage: sublift COMMAND [options]    (sublift COMMAND --help for details)\n\ncommands:\n");
  for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
    fprintf(f, "  %-8s %s\n", k_commands[i].name, k_commands[i].summary);
}

int main(int argc, char **argv) {
  if (argc < 2) { usage(stderr); return 2; }
  if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
    usage(stdout);
    return 0;
  }
  if (!strcmp(argv[1], "--version")) { printf("sublift 0.1\n"); return 0; }
  for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
    if (!strcmp(argv[1], k_commands[i].name)) return k_commands[i].run(argc - 1, argv + 1);
  fprintf(stderr, "sublift: unknown command '%s' (try 'sublift --help')\n", argv[1]);
  return 2;
}
