# simhuman: a thin driver over CMake. Every target first installs any missing Debian
# packages (scripts/deps.sh), then configures and builds in its own build directory.
#
#   make demo        Release build in build/, then the two-human demo (viewer, or build/demo.mp4) and its numbers,
#                    then the evacuation (data/scenes/evacuation.json): its numbers and plots in build/evacuation/,
#                    and without a display its first 30 s as a video, build/evacuation.mp4
#   make test        Release build of everything in build/, then the whole ctest suite
#   make bench       Release build in build/, then the headline benchmarks
#   make test-asan   AddressSanitizer + UBSan build in build-asan/, whole ctest suite
#   make test-tsan   ThreadSanitizer build in build-tsan/, every test that starts threads (ctest -L threads)
#   make fuzz        clang libFuzzer build in build-fuzz/, each target FUZZ_SECONDS
#   make build       Release build of everything in build/ (no tests run)
#   make tidy        clang-tidy (.clang-tidy) over the sources with build/compile_commands.json, per-check counts
#   make clean       removes the build directories above
#
# Variables: JOBS (parallel build jobs), CTEST_JOBS, FUZZ_SECONDS, BENCH_FILTER,
# DEMO_ARGS, TSAN_TESTS (ctest -R regex instead of the "threads" label), ASAN_BUILD_TYPE,
# ASAN_CTEST_ARGS (extra ctest arguments for test-asan), ASAN_TARGETS (test-asan builds and
# runs only these test executables), TIDY_DIRS, TIDY_STRICT.

CMAKE ?= cmake
CTEST ?= ctest
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CTEST_JOBS ?= 2
FUZZ_SECONDS ?= 60
DEMO_ARGS ?=
ASAN_BUILD_TYPE ?= Debug
TSAN_TESTS ?=
TSAN_SELECT := $(if $(TSAN_TESTS),-R '$(TSAN_TESTS)',-L threads)
ASAN_CTEST_ARGS ?=
ASAN_TARGETS ?=
TIDY_DIRS ?= ecs components systems io app
TIDY_STRICT ?= 0
BENCH_FILTER ?= ^BM_((EcsIterate_PosVel|PlainArrays_PosVel|EcsCreate_PosVel|EcsDestroy|EcsIterate_PosVel_Half)/1048576|ReachIK/(adaptive|ccd|fabrik))$$

# Sanitizer runs go without address-space randomisation where the system allows it:
# older sanitizer runtimes abort on kernels with high mmap randomisation
# (vm.mmap_rnd_bits > 28). Empty when setarch -R is not permitted (e.g. seccomp).
NO_ASLR := $(shell setarch $$(uname -m) -R true >/dev/null 2>&1 && echo setarch $$(uname -m) -R)

BUILD := build
BUILD_ASAN := build-asan
BUILD_TSAN := build-tsan
BUILD_FUZZ := build-fuzz

.DEFAULT_GOAL := help
.PHONY: help deps configure build demo test bench test-asan test-tsan fuzz tidy clean

help:
	@sed -n 's/^#   make /  make /p' $(firstword $(MAKEFILE_LIST))

deps:
	@scripts/deps.sh

configure: deps
	$(CMAKE) -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

build: configure
	$(CMAKE) --build $(BUILD) -j $(JOBS)

# The main job: the dissertation's demo — a man and a woman throwing a ball to each
# other in the room — in the viewer when there is a display, else rendered through
# EGL to build/demo.mp4 (Trace camera); then the game's numbers over 600 simulated s.
demo: configure
	$(CMAKE) --build $(BUILD) -j $(JOBS) --target simhuman
	$(BUILD)/app/simhuman demo --video $(BUILD)/demo.mp4 $(DEMO_ARGS)
	$(BUILD)/app/simhuman demo --headless --no-render --seconds 600
	$(BUILD)/app/simhuman crowd data/scenes/evacuation.json --points --plots $(BUILD)/evacuation
	@# Without a display, 30 s of the evacuation filmed as walkers (the scene's locomotion), Trace camera on
	@# person 0: build/evacuation.mp4, 640x360 at 15 fps (about 2.5 min on 2 cores with llvmpipe).
	if [ -z "$$DISPLAY" ]; then $(BUILD)/app/simhuman crowd data/scenes/evacuation.json --seconds 30 \
	  --video $(BUILD)/evacuation.mp4 --fps 15; fi

test: build
	$(CTEST) --test-dir $(BUILD) --output-on-failure -j $(CTEST_JOBS)

bench: configure
	$(CMAKE) --build $(BUILD) -j $(JOBS) --target simhuman-bench
	$(BUILD)/bench/simhuman-bench --benchmark_filter='$(BENCH_FILTER)'

# ASAN_TARGETS empty: the whole ctest suite. Else only those test executables are
# built and each is run directly in CTEST_JOBS shards (scripts/run-gtests.sh).
test-asan: deps
	$(CMAKE) -S . -B $(BUILD_ASAN) -DCMAKE_BUILD_TYPE=$(ASAN_BUILD_TYPE) -DSIMHUMAN_SANITIZE=ON \
	  -DSIMHUMAN_BUILD_BENCH=OFF
	$(NO_ASLR) $(CMAKE) --build $(BUILD_ASAN) -j $(JOBS) $(if $(ASAN_TARGETS),--target $(ASAN_TARGETS))
	ASAN_OPTIONS=strict_string_checks=1:detect_stack_use_after_return=1 \
	LSAN_OPTIONS=suppressions=$(CURDIR)/scripts/lsan.supp \
	UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(NO_ASLR) $(if $(ASAN_TARGETS),scripts/run-gtests.sh $(BUILD_ASAN) $(CTEST_JOBS) $(ASAN_TARGETS),\
	  $(CTEST) --test-dir $(BUILD_ASAN) --output-on-failure -j $(CTEST_JOBS) $(ASAN_CTEST_ARGS))

# Only the executables holding "threads" tests are built (simhuman_threads_tests);
# Mesa's uninstrumented driver threads are suppressed by library name (scripts/tsan.supp).
test-tsan: deps
	$(CMAKE) -S . -B $(BUILD_TSAN) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSIMHUMAN_TSAN=ON \
	  -DSIMHUMAN_BUILD_BENCH=OFF
	$(NO_ASLR) $(CMAKE) --build $(BUILD_TSAN) -j $(JOBS) $(if $(TSAN_TESTS),,--target simhuman_threads_tests)
	TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(CURDIR)/scripts/tsan.supp" \
	  $(NO_ASLR) $(CTEST) --test-dir $(BUILD_TSAN) --output-on-failure -j $(CTEST_JOBS) \
	  --no-tests=error $(TSAN_SELECT)

fuzz:
	@scripts/deps.sh fuzz
	CC=clang CXX=clang++ $(CMAKE) -S . -B $(BUILD_FUZZ) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO='-O1 -g' -DSIMHUMAN_BUILD_FUZZ=ON \
	  -DSIMHUMAN_BUILD_TESTS=OFF -DSIMHUMAN_BUILD_BENCH=OFF
	$(CMAKE) --build $(BUILD_FUZZ) -j $(JOBS) --target simhuman_fuzz_targets
	$(NO_ASLR) scripts/fuzz.sh $(BUILD_FUZZ) $(FUZZ_SECONDS)

tidy: configure
	@scripts/deps.sh tidy
	TIDY_STRICT=$(TIDY_STRICT) scripts/tidy.sh $(BUILD) $(JOBS) $(TIDY_DIRS)

clean:
	rm -rf $(BUILD) $(BUILD_ASAN) $(BUILD_TSAN) $(BUILD_FUZZ)
