# sublift -- plain Makefile, no configure step.
#   make               library + CLI (libc, libm and pthreads; zlib if present, for .inr.gz)
#   make demo          the main job: remesh two-blobs, encode, decode, verify, print sizes
#   make test          build and run every test; ends with "N passed, N failed"
#   make sanitize      the tests under ASan + UBSan
#   make bench         benchmarks (Draco rows when libdraco-dev is installed)
#   make config=debug  unoptimized build in build/debug
MAKEFLAGS += -r
config  ?= release
BUILD   ?= build/$(config)
CC      ?= cc
CXX     ?= c++

WARN    := -Wall -Wextra -Wshadow -Wcast-qual -Wstrict-prototypes -Wvla -Wno-unused-parameter
INC     := -Icodec -Ientropy -Ilift -Imesh -Iremesh -Inet
CFLAGS  := -std=c11 -g -pthread $(WARN) -ffp-contract=off $(INC) $(EXTRA_CFLAGS)
CXXFLAGS:= -std=c++17 -g -pthread -Wall -Wextra -ffp-contract=off $(INC) $(EXTRA_CFLAGS)
LDLIBS  := -lm -pthread

ifeq ($(config),release)
  CFLAGS   += -O2
  CXXFLAGS += -O2
endif
ifeq ($(config),debug)
  CFLAGS   += -O0
  CXXFLAGS += -O0
endif
ifeq ($(config),sanitize)
  SAN      := -O1 -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
  CFLAGS   += $(SAN)
  CXXFLAGS += $(SAN)
  LDFLAGS  += -fsanitize=address,undefined
endif

# Optional zlib: only the remesher's .inr.gz reader uses it.
HAVE_ZLIB := $(shell test -f /usr/include/zlib.h && echo 1)
ifeq ($(HAVE_ZLIB),1)
  CFLAGS += -DSL_HAVE_ZLIB=1
  LDLIBS := -lz $(LDLIBS)
endif
HAVE_OPENMESH := $(shell test -d /usr/include/OpenMesh && echo 1)
HAVE_DRACO    := $(shell test -d /usr/include/draco && echo 1)
# Optional glTF (.gltf/.glb) in the CLI: Debian's libtinygltf (C++), in its own library so that libsublift stays C.
HAVE_TINYGLTF := $(shell test -f /usr/include/tiny_gltf.h && echo 1)

LIB_SRC    := $(wildcard entropy/*.c lift/*.c mesh/*.c codec/*.c)
REMESH_SRC := $(wildcard remesh/*.c)
NET_SRC    := $(wildcard net/*.c)
LIB        := $(BUILD)/libsublift.a
REMESH_LIB := $(BUILD)/libslremesh.a
NET_LIB    := $(BUILD)/libslnet.a
GLTF_LIB   := $(BUILD)/libslgltf.a
CLI        := $(BUILD)/sublift
CLI_LINK   := $(CC)
ifeq ($(HAVE_TINYGLTF),1)
  CLI_GLTF   := $(GLTF_LIB)
  CLI_LDLIBS := -ltinygltf
  CLI_LINK   := $(CXX)
$(BUILD)/tools/%.o: CFLAGS += -DSL_HAVE_GLTF=1
endif

TESTS      := $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/t_*.c))
ifeq ($(HAVE_OPENMESH),1)
  TESTS    += $(patsubst tests/%.cpp,$(BUILD)/tests/%,$(wildcard tests/tx_*.cpp))
endif
ifeq ($(HAVE_TINYGLTF),1)
  TESTS    += $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/tg_*.c))
endif
BENCHES    := $(patsubst bench/%.c,$(BUILD)/bench/%,$(wildcard bench/b_*.c))
ifeq ($(HAVE_DRACO),1)
  BENCHES  += $(patsubst bench/%.cpp,$(BUILD)/bench/%,$(wildcard bench/bx_*.cpp))
endif

all: $(LIB) $(CLI)

$(LIB): $(LIB_SRC:%.c=$(BUILD)/%.o)
	@rm -f $@
	ar rcs $@ $^
$(REMESH_LIB): $(REMESH_SRC:%.c=$(BUILD)/%.o)
	@rm -f $@
	ar rcs $@ $^
$(NET_LIB): $(NET_SRC:%.c=$(BUILD)/%.o)
	@rm -f $@
	ar rcs $@ $^
$(GLTF_LIB): $(BUILD)/mesh/mesh_gltf.o
	@rm -f $@
	ar rcs $@ $^
$(CLI): $(patsubst %.c,$(BUILD)/%.o,$(wildcard tools/*.c)) $(NET_LIB) $(REMESH_LIB) $(CLI_GLTF) $(LIB)
	$(CLI_LINK) $(LDFLAGS) $^ $(CLI_LDLIBS) $(LDLIBS) -o $@

$(BUILD)/tests/%: $(BUILD)/tests/%.o $(NET_LIB) $(REMESH_LIB) $(LIB)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@
$(BUILD)/tests/tx_%: $(BUILD)/tests/tx_%.o $(REMESH_LIB) $(LIB)
	$(CXX) $(LDFLAGS) $^ -lOpenMeshTools -lOpenMeshCore $(LDLIBS) -o $@
$(BUILD)/tests/tg_%: $(BUILD)/tests/tg_%.o $(GLTF_LIB) $(LIB)
	$(CXX) $(LDFLAGS) $^ -ltinygltf $(LDLIBS) -o $@
$(BUILD)/bench/%: $(BUILD)/bench/%.o $(REMESH_LIB) $(LIB)
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@
$(BUILD)/bench/bx_%: $(BUILD)/bench/bx_%.o $(REMESH_LIB) $(LIB)
	$(CXX) $(LDFLAGS) $^ -ldraco $(LDLIBS) -o $@

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -MMD -MP -c $< -o $@
$(BUILD)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -MMD -MP -c $< -o $@

-include $(shell find $(BUILD) -name "*.d" 2>/dev/null)

# tests/spec_dump.c is not a t_ test: tests/sh_spec.sh runs it (the generic $(BUILD)/tests/% rule builds it)
test: $(TESTS) $(CLI) $(BUILD)/tests/spec_dump
ifneq ($(HAVE_OPENMESH),1)
	@echo "note: libopenmesh-dev not installed: OpenMesh oracle tests (tests/tx_*.cpp) not built"
endif
	@SUBLIFT=$(CLI) BUILD=$(BUILD) ./tests/run.sh $(TESTS) $(wildcard tests/sh_*.sh)

sanitize:
	$(MAKE) config=sanitize test

bench: $(BENCHES) $(CLI)
ifneq ($(HAVE_DRACO),1)
	@echo "note: Draco rows need 'apt-get install libdraco-dev draco'"
endif
	@SUBLIFT=$(CLI) BUILD=$(BUILD) ./bench/run.sh

bench-large: $(BENCHES) $(CLI)
	@SUBLIFT=$(CLI) BUILD=$(BUILD) LARGE=1 ./bench/run.sh

# Fuzzing (tests/fuzz/): libFuzzer targets built with clang into build/fuzz; fuzz-run runs each for
# FUZZ_SECONDS over a scratch corpus seeded from tests/fuzz/corpus/<target>. fuzz-replay builds plain
# replay drivers (no libFuzzer) with $(CC). golden-update rewrites tests/golden* (format changes only).
FUZZ_SECONDS ?= 60
FUZZ_CC      ?= clang
FUZZ_CXX     ?= clang++
FUZZ_SAN     := -fsanitize=address,undefined -fno-sanitize-recover=all
FUZZ_NAMES   := $(patsubst tests/fuzz/fuzz_%.c,%,$(wildcard tests/fuzz/fuzz_*.c))
ifneq ($(HAVE_TINYGLTF),1)
  FUZZ_NAMES := $(filter-out gltf,$(FUZZ_NAMES))
endif
# the glTF target reads through libslgltf.a (C++ over libtinygltf): compiled as C, linked as C++
$(BUILD)/fuzzers/fuzz_gltf: tests/fuzz/fuzz_gltf.c tests/fuzz/fuzz_util.h $(GLTF_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -fsanitize=fuzzer $(FUZZ_SAN) -c $< -o $@.o
	$(CXX) $(CXXFLAGS) -fsanitize=fuzzer $(FUZZ_SAN) $@.o $(GLTF_LIB) $(LIB) -ltinygltf $(LDLIBS) -o $@
$(BUILD)/fuzzers/replay_gltf: tests/fuzz/driver.c tests/fuzz/fuzz_gltf.c tests/fuzz/fuzz_util.h $(GLTF_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c tests/fuzz/driver.c -o $@.driver.o
	$(CC) $(CFLAGS) -c tests/fuzz/fuzz_gltf.c -o $@.o
	$(CXX) $(LDFLAGS) $@.driver.o $@.o $(GLTF_LIB) $(LIB) -ltinygltf $(LDLIBS) -o $@
$(BUILD)/fuzzers/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/fuzz_util.h $(REMESH_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -fsanitize=fuzzer $(FUZZ_SAN) $< $(REMESH_LIB) $(LIB) $(LDLIBS) -o $@
$(BUILD)/fuzzers/replay_%: tests/fuzz/driver.c tests/fuzz/fuzz_%.c tests/fuzz/fuzz_util.h $(REMESH_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(LDFLAGS) tests/fuzz/driver.c tests/fuzz/fuzz_$*.c $(REMESH_LIB) $(LIB) $(LDLIBS) -o $@
fuzz:
	$(MAKE) BUILD=build/fuzz CC=$(FUZZ_CC) CXX=$(FUZZ_CXX) EXTRA_CFLAGS="-O1 -fsanitize=fuzzer-no-link $(FUZZ_SAN)" \
	  $(FUZZ_NAMES:%=build/fuzz/fuzzers/fuzz_%)
fuzz-run: fuzz
	@for t in $(FUZZ_NAMES); do mkdir -p build/fuzz/corpus/$$t build/fuzz/artifacts; \
	  echo "== fuzz_$$t ($(FUZZ_SECONDS) s, log build/fuzz/$$t.log)"; \
	  build/fuzz/fuzzers/fuzz_$$t -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -malloc_limit_mb=512 \
	    -timeout=20 -print_final_stats=1 -artifact_prefix=build/fuzz/artifacts/$$t- \
	    build/fuzz/corpus/$$t tests/fuzz/corpus/$$t >build/fuzz/$$t.log 2>&1; rc=$$?; \
	  grep -E '^#[0-9]+.*DONE|^stat::(number_of_executed_units|peak_rss)|ERROR|SUMMARY' build/fuzz/$$t.log; \
	  [ $$rc -eq 0 ] || exit 1; done
fuzz-replay: $(FUZZ_NAMES:%=$(BUILD)/fuzzers/replay_%)
	@for t in $(FUZZ_NAMES); do $(BUILD)/fuzzers/replay_$$t tests/fuzz/corpus/$$t || exit 1; done
golden-update: $(BUILD)/tests/t_golden
	$(BUILD)/tests/t_golden --update

demo: $(CLI)
	$(CLI) demo

clean:
	rm -rf build

.PHONY: all test sanitize bench bench-large demo clean fuzz fuzz-run fuzz-replay golden-update
.SECONDARY:
