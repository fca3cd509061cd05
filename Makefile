# coseg: `make run` sets up, builds and co-segments the bundled demo family;
# `make test` sets up, builds and runs the whole test suite.
# Both install the Debian packages they need with apt-get when run as root.

BUILD ?= build
JOBS  ?= $(shell nproc)
OUT   ?= coseg-out

# What the tool and `make run` need, as Debian packages.
RUN_PACKAGES = cmake ninja-build g++ pkg-config make zstd \
  libeigen3-dev libspectra-dev libembree-dev libmaxflow-dev libtbb-dev \
  libcli11-dev nlohmann-json3-dev libstb-dev libspdlog-dev libfmt-dev libtinygltf-dev
# What the tests and benchmarks need besides: the Python module is built
# with pybind11 for Debian's python3 and numpy; chromium checks the report;
# meshlab under xvfb checks that MeshLab reads the coloured PLY.
TEST_PACKAGES = libgtest-dev libgmock-dev libbenchmark-dev chromium \
  python3-dev python3-numpy python3-pytest pybind11-dev python3-pybind11 \
  meshlab xvfb xauth libgl1-mesa-dri

.PHONY: run test build tool configure configure-run deps deps-run bench clean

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
	$(call install_missing,$(RUN_PACKAGES) $(TEST_PACKAGES))

# The tool alone: no tests, benchmarks or Python module, so that their
# packages are not needed (configure turns them back on).
configure-run: deps-run
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCOSEG_BUILD_TESTS=OFF -DCOSEG_BUILD_BENCH=OFF -DCOSEG_BUILD_PYTHON=OFF >/dev/null

configure: deps
	@cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCOSEG_BUILD_TESTS=ON -DCOSEG_BUILD_BENCH=ON -DCOSEG_BUILD_PYTHON=ON >/dev/null

# The tool and the libraries it links: all that `make run` needs.
tool: configure-run
	@cmake --build $(BUILD) -j $(JOBS) --target coseg

# Everything: the tool, the tests and the benchmarks.
build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

run: tool
	@rm -rf $(OUT)
	$(BUILD)/coseg demo --kind animal -o $(OUT)/demo
	$(BUILD)/coseg run $(OUT)/demo -k 4 -o $(OUT) --gt $(OUT)/demo --report
	@echo "coseg: wrote $(OUT)/: $$(ls $(OUT)/*.seg | wc -l) .seg, $$(ls $(OUT)/*.ply | wc -l) .ply, $$(ls $(OUT)/*.png | wc -l) .png, coseg.json, report.html (open it in a browser); the demo shapes are in $(OUT)/demo/"

bench: build
	$(BUILD)/coseg bench $(BUILD)/psb --paper ../shared/data/meng2013-table1.csv --json $(BUILD)/bench.jsonl

clean:
	rm -rf $(BUILD) $(OUT)
