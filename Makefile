# coseg: `make run` sets up, builds and co-segments the bundled demo family;
# `make test` sets up, builds and runs the whole test suite;
# `make test-sanitize` runs it under ASan and UBSan, `make fuzz` the fuzz
# targets (docs/robustness.md); `make mpi` builds coseg-mpi (docs/mpi.md).
# All install the Debian packages they need with apt-get when run as root.

BUILD ?= build
JOBS  ?= $(shell nproc)
OUT   ?= coseg-out
# The sanitizer and fuzz builds (docs/robustness.md), each in its own folder.
SANITIZE_BUILD  ?= build-sanitize
FUZZ_BUILD      ?= build-fuzz
# Seconds per fuzz target: `make fuzz` (exploring) and `make fuzz-ci`.
FUZZ_SECONDS    ?= 60
FUZZ_CI_SECONDS ?= 20

# What the tool and `make run` need, as Debian packages.
RUN_PACKAGES = cmake ninja-build g++ pkg-config make zstd \
  libeigen3-dev libspectra-dev libembree-dev libmaxflow-dev libtbb-dev \
  libcli11-dev nlohmann-json3-dev libstb-dev libspdlog-dev libfmt-dev libtinygltf-dev \
  libcpp-httplib-dev
# What the tests and benchmarks need besides: the Python module is built
# with pybind11 for Debian's python3 and numpy; chromium checks the report;
# meshlab under xvfb checks that MeshLab reads the coloured PLY.
TEST_PACKAGES = libgtest-dev libgmock-dev libbenchmark-dev chromium \
  python3-dev python3-numpy python3-pytest pybind11-dev python3-pybind11 \
  meshlab xvfb xauth libgl1-mesa-dri
# What coseg-mpi needs besides the tool's (make mpi; make test builds it too).
MPI_PACKAGES = libopenmpi-dev openmpi-bin
# What the fuzz targets need besides the tool's: clang and its libFuzzer,
# ASan and UBSan runtimes.
FUZZ_PACKAGES = clang-14 libclang-rt-14-dev

# The sanitizer build: clang with ASan and UBSan (a UBSan report fails its
# test); clang builds it some four times faster than g++ with the same flags.
SANITIZE_CXX   = clang++-14
SANITIZE_FLAGS = -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
# Its tests' runtime options; tests/sanitize/lsan.supp says why it is empty.
SANITIZE_ENV = ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitize/lsan.supp:print_suppressions=0

.PHONY: run test build tool configure configure-run deps deps-run deps-mpi mpi bench bench-scale bench-scale-mpi bench-label clean \
  test-sanitize configure-sanitize fuzz fuzz-ci fuzz-build configure-fuzz deps-fuzz

# Installs the packages named in $(1) that are missing (apt-get as root).
define install_missing
	@missing=$$(for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || echo $$p; done; \
	  command -v npm >/dev/null 2>&1 || echo npm); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "coseg: installing $$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null || exit 1; \
	  else \
	    echo "coseg: missing Debian packages; run as root:"; \
	    echo "  sudo apt-get install -y $$missing"; exit 1; \
	  fi; \
	fi
endef

deps-run:
	$(call install_missing,$(RUN_PACKAGES))

deps:
	$(call install_missing,$(RUN_PACKAGES) $(TEST_PACKAGES) $(MPI_PACKAGES))

deps-mpi:
	$(call install_missing,$(RUN_PACKAGES) $(MPI_PACKAGES))

deps-fuzz:
	$(call install_missing,$(RUN_PACKAGES) $(FUZZ_PACKAGES))

# The tool alone: no tests, benchmarks or Python module, so that their
# packages are not needed (configure turns them back on).
configure-run: deps-run
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCOSEG_BUILD_TESTS=OFF -DCOSEG_BUILD_BENCH=OFF -DCOSEG_BUILD_PYTHON=OFF -DCOSEG_BUILD_MPI=OFF >/dev/null

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCOSEG_BUILD_TESTS=ON -DCOSEG_BUILD_BENCH=ON -DCOSEG_BUILD_PYTHON=ON -DCOSEG_BUILD_MPI=ON >/dev/null

# The tool and the libraries it links: all that `make run` needs.
tool: configure-run
	@cmake --build $(BUILD) -j $(JOBS) --target coseg

# coseg-mpi, the tool under MPI (docs/mpi.md), and the tool.
mpi: deps-mpi
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCOSEG_BUILD_MPI=ON >/dev/null
	@cmake --build $(BUILD) -j $(JOBS) --target coseg coseg-mpi

# Everything: the tool, coseg-mpi, the tests and the benchmarks.
build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

run: tool
	@rm -rf $(OUT)
	$(BUILD)/coseg demo --kind animal -o $(OUT)/demo
	$(BUILD)/coseg run $(OUT)/demo -k 4 -o $(OUT) --gt $(OUT)/demo --report
	@echo "coseg: wrote $(OUT)/: $$(ls $(OUT)/*.seg | wc -l) .seg, $$(ls $(OUT)/*.ply | wc -l) .ply, $$(ls $(OUT)/*.png | wc -l) .png, coseg.json, report.html (open it in a browser); the demo shapes are in $(OUT)/demo/"

# The library and the test suite under ASan and UBSan, in $(SANITIZE_BUILD):
# no Python module (an ASan library cannot be loaded into Debian's python3)
# and no benchmarks. CXX, CXXFLAGS and LDFLAGS reach the CMake project that
# cmake_consumer configures, so that it links the sanitized libraries. The
# smoke benchmark is left out: it measures quality (`make test` runs it) on
# code the other tests cover, and takes 4 minutes under the sanitizers.
configure-sanitize: deps deps-fuzz
	@cmake -S . -B $(SANITIZE_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(SANITIZE_CXX) \
	  -DCMAKE_CXX_FLAGS="$(SANITIZE_FLAGS) -gline-tables-only" -DCMAKE_EXE_LINKER_FLAGS="$(SANITIZE_FLAGS)" \
	  -DCMAKE_SHARED_LINKER_FLAGS="$(SANITIZE_FLAGS)" \
	  -DCOSEG_BUILD_TESTS=ON -DCOSEG_BUILD_BENCH=OFF -DCOSEG_BUILD_PYTHON=OFF -DCOSEG_BUILD_MPI=OFF >/dev/null

test-sanitize: configure-sanitize
	@cmake --build $(SANITIZE_BUILD) -j $(JOBS)
	cd $(SANITIZE_BUILD) && $(SANITIZE_ENV) CXX=$(SANITIZE_CXX) CXXFLAGS="$(SANITIZE_FLAGS)" LDFLAGS="$(SANITIZE_FLAGS)" \
	  ctest --output-on-failure -j $(JOBS) -E '^smoke_bench$$'

# The libFuzzer targets (fuzz/), with clang, in $(FUZZ_BUILD).
configure-fuzz: deps-fuzz
	@cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++-14 \
	  -DCOSEG_BUILD_FUZZ=ON -DCOSEG_BUILD_TESTS=OFF -DCOSEG_BUILD_BENCH=OFF -DCOSEG_BUILD_PYTHON=OFF \
	  -DCOSEG_BUILD_MPI=OFF >/dev/null

fuzz-build: configure-fuzz
	@cmake --build $(FUZZ_BUILD) -j $(JOBS) --target fuzz_targets

# Each target for FUZZ_SECONDS from its seeds and what earlier runs found
# ($(FUZZ_BUILD)/corpus/; fuzz/corpus/ is not written).
fuzz: fuzz-build
	fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

# CI's short run: each target for FUZZ_CI_SECONDS with -seed=1 from the
# committed corpus, then every input of tests/fuzz-regressions/.
fuzz-ci: fuzz-build
	fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_CI_SECONDS) --ci

bench: build
	$(BUILD)/coseg bench $(BUILD)/psb --paper ../shared/data/meng2013-table1.csv --json $(BUILD)/bench.jsonl

# How time and memory grow with the set: synthetic families of 50, 200 and
# 1,000 shapes of about 5k faces and 200 of about 50k (scripts/bench-scale.py;
# about an hour on 2 cores, so not part of `make test`).
bench-scale: tool
	scripts/bench-scale.py $(BUILD)/coseg $(BUILD)/scale $(BUILD)/bench-scale.jsonl

# coseg-mpi at 1, 2 and 4 ranks against the plain tool on 1,000 synthetic
# shapes of about 5k faces, and at 4 ranks on 4,000 (the weak scaling):
# seconds by stage, each rank's peak memory, the bytes the shares move
# (scripts/bench-scale-mpi.py, docs/mpi.md; about 50 minutes on 2 cores,
# so not part of `make test`).
bench-scale-mpi: mpi
	scripts/bench-scale-mpi.py $(BUILD)/coseg $(BUILD)/coseg-mpi mpirun $(BUILD)/scale $(BUILD)/bench-scale-mpi.jsonl

# The labeling page in headless Chromium on PSB Bust (20 shapes of about 44k
# faces): the load until every shape is drawn, and a brush stroke's latency
# (scripts/bench-label.py, docs/label.md; a few minutes).
bench-label: build
	scripts/unpack-data.sh ../shared/data $(BUILD)/psb $(BUILD)/psb-human
	/usr/bin/python3 scripts/bench-label.py $(BUILD)/coseg $(BUILD)/psb/Bust --json $(BUILD)/bench-label.jsonl

clean:
	rm -rf $(BUILD) $(OUT) $(SANITIZE_BUILD) $(FUZZ_BUILD)
