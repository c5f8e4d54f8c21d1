/* mesh_err.c -- the one error helper every mesh/ and remesh/ function reports through. */
#include <stdarg.h>
#include <stdio.h>
#include "mesh.h"

int mesh_fail(mesh_Err *err, int code, const char *fmt, ...) {
  if (err) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
  }
  return code;
}
