/* tg_gltfcorpus.c -- replays tests/fuzz/corpus/gltf (seeds and past finds) through the glTF fuzz target without
 * libFuzzer, as t_fuzzcorpus.c does for the C-only targets; built only with libtinygltf (tg_*: linked as C++). */
#define _POSIX_C_SOURCE 200809L
#define FZ_NO_MAIN
#include "fuzz/driver.c"

#define LLVMFuzzerTestOneInput fzt_gltf
#include "fuzz/fuzz_gltf.c"
#undef LLVMFuzzerTestOneInput

#include "test.h"

int main(void) {
  t_Counts tc = {0, 0};
  long runs = fz_replay(fzt_gltf, "tests/fuzz/corpus/gltf", getenv("FZ_VERBOSE") != NULL);
  CHECKF(&tc, runs >= 5, "tests/fuzz/corpus/gltf: %ld inputs replayed, expected at least 5 (run from the repository root)", runs);
  if (runs > 0) tc.passed += (int)runs; /* each input ran with every property holding */
  return t_report("tg_gltfcorpus", &tc);
}
