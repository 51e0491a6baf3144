# The two entry points of the README, plus the usual build targets.
BUILD ?= build
MODEL ?= data/bracket.stl
JOBS ?= $(shell nproc)

ASAN_BUILD ?= build-asan
FUZZ_BUILD ?= build-fuzz
# Seconds per reader target; four targets: 10 minutes in all.
FUZZ_SECONDS ?= 150

.PHONY: all deps deps-fuzz build run test test-asan fuzz bench clean

all: build

deps:
	@scripts/install-deps.sh

$(BUILD)/build.ninja: CMakeLists.txt | deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null

build: deps $(BUILD)/build.ninja
	@cmake --build $(BUILD) -j $(JOBS)

run: build
	@mkdir -p out
	$(BUILD)/hexsort analyze $(MODEL) --report out/report.json --stages out/stages
	@echo "outputs in out/: report.json, stages/*.vtu"

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The whole suite under AddressSanitizer + UndefinedBehaviorSanitizer (g++, -O1,
# our assertions on), in its own tree. CGAL's internal checks stay off as in
# Release (CGAL_NDEBUG): they multiply the time of its re-meshing several times.
test-asan: deps
	@cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Asan -DHEXSORT_SANITIZE=ON \
	  -DCMAKE_CXX_FLAGS_ASAN="-O1 -g -DCGAL_NDEBUG" -DCMAKE_C_FLAGS_ASAN="-O1 -g" >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS)
	cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS)

deps-fuzz: deps
	@scripts/install-deps.sh --fuzz

# libFuzzer targets of the four readers (clang), each run FUZZ_SECONDS; fails on a finding.
fuzz: deps-fuzz
	@cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEXSORT_FUZZ=ON \
	  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >/dev/null
	@cmake --build $(FUZZ_BUILD) --target fuzz_targets -j $(JOBS)
	fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

bench: build
	$(BUILD)/hexsort_bench

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(FUZZ_BUILD) out
