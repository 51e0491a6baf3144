# The two entry points of the README, plus the usual build targets.
BUILD ?= build
MODEL ?= data/bracket.stl
JOBS ?= $(shell nproc)

.PHONY: all deps build run test bench clean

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

bench: build
	$(BUILD)/hexsort_bench

clean:
	rm -rf $(BUILD) out
