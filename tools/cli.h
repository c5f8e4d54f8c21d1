/* cli.h -- the `sublift` command-line tool: one file per subcommand (tools/cmd_*.c).
 * Each command returns the process exit status: 0 ok, 1 error (after one line "sublift CMD: reason"
 * on stderr), 2 usage error. `--help` prints usage to stdout and returns 0. */
#ifndef CLI_H
#define CLI_H

#include "mesh.h"
#include "sublift.h"

typedef struct {
  const char *name;
  const char *summary;
  int (*run)(int argc, char **argv); /* argv[0] is the command name */
} cli_Command;

int cmd_info(int argc, char **argv);
int cmd_remesh(int argc, char **argv);
int cmd_encode(int argc, char **argv);
int cmd_decode(int argc, char **argv);
int cmd_verify(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_serve(int argc, char **argv); /* cmd_net.c */
int cmd_fetch(int argc, char **argv); /* cmd_net.c */
int cmd_infoStream(const char *path); /* `sublift info` for .slift streams (cmd_codec.c) */

/* Views between the codec's sl_Mesh and mesh/'s mesh_Mesh (cli_mesh.c). cli_viewMesh points s at m's
 * arrays (m keeps them); cli_takeMesh moves s's library-allocated arrays into m (free with mesh_free). */
void cli_viewMesh(sl_Mesh *s, const mesh_Mesh *m);
void cli_takeMesh(mesh_Mesh *m, sl_Mesh *s);

/* Mesh files by name: .gltf/.glb through mesh_gltf.h (when built with libtinygltf), everything else through
 * mesh_read / mesh_write (PLY, OBJ, OFF). */
int cli_isGltf(const char *path); /* the name ends in .gltf or .glb (any case) */
#ifdef SL_HAVE_GLTF
#define CLI_MESH_EXT "{ply,obj,off,glb,gltf}"
#else
#define CLI_MESH_EXT "{ply,obj,off}"
#endif
int cli_readMesh(mesh_Mesh *m, const char *path, mesh_Err *err);
int cli_writeMesh(const mesh_Mesh *m, const char *path, const mesh_WriteOpts *wo, mesh_Err *err);

/* Option values: on a bad value print "sublift CMD: OPT needs ..." and return 1, else 0. */
int cli_parseNum(const char *cmd, const char *opt, const char *s, double lo, double hi, double *out);
int cli_parseInt(const char *cmd, const char *opt, const char *s, int lo, int hi, int *out);

/* Print "sublift CMD: message" to stderr; returns 1 (for `return cli_fail(...)`). */
int cli_fail(const char *cmd, const char *fmt, ...);

#endif
