/* t_fuzzcorpus.c -- replays the committed fuzz corpus (tests/fuzz/corpus/<target>: seeds and past finds)
 * through every fuzz target without libFuzzer, so `make test` keeps the fixed bugs fixed. The targets are
 * compiled into this program with renamed entry points; a broken property aborts (the runner then reports
 * this program as failed; run build/.../replay_<target> FILE, or set FZ_VERBOSE=1, to see which input). */
#define _POSIX_C_SOURCE 200809L
#define FZ_NO_MAIN
#include "fuzz/driver.c"

#define LLVMFuzzerTestOneInput fzt_decode
#include "fuzz/fuzz_decode.c"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fzt_frameinfo
#include "fuzz/fuzz_frameinfo.c"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fzt_mesh
#include "fuzz/fuzz_mesh.c"
#undef LLVMFuzzerTestOneInput
#define LLVMFuzzerTestOneInput fzt_roundtrip
#include "fuzz/fuzz_roundtrip.c"
#undef LLVMFuzzerTestOneInput

#include "test.h"

int main(void) {
  static const struct {
    const char *dir;
    fz_Target fn;
    long minFiles;
  } k_sets[] = {
    {"tests/fuzz/corpus/decode", fzt_decode, 10},
    {"tests/fuzz/corpus/frameinfo", fzt_frameinfo, 5},
    {"tests/fuzz/corpus/mesh", fzt_mesh, 10},
    {"tests/fuzz/corpus/roundtrip", fzt_roundtrip, 10},
    {"tests/golden", fzt_frameinfo, 7},        /* raw streams: the header parser alone */
    {"tests/golden-errors", fzt_frameinfo, 20},
  };
  t_Counts tc = {0, 0};
  int verbose = getenv("FZ_VERBOSE") != NULL;
  for (size_t i = 0; i < sizeof k_sets / sizeof k_sets[0]; i++) {
    long runs = fz_replay(k_sets[i].fn, k_sets[i].dir, verbose);
    CHECKF(&tc, runs >= k_sets[i].minFiles, "%s: %ld inputs replayed, expected at least %ld (run from the repository root)",
           k_sets[i].dir, runs, k_sets[i].minFiles);
    if (verbose) printf("%s: %ld inputs\n", k_sets[i].dir, runs);
    if (runs > 0) tc.passed += (int)runs; /* each input ran with every property holding */
  }
  return t_report("t_fuzzcorpus", &tc);
}
