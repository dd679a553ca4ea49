# The two set-up commands a new machine needs (see README.md): `make demo` and `make test`.
# Tests build with -O1 under ASan+UBSan (what the sanitizers recommend): -O0 Eigen makes the
# whole-clip simulation tests five times slower.
# Both install the Debian packages first (scripts/install-deps.sh, idempotent).

JOBS ?= $(shell nproc)
RELEASE_DIR := build/release
TEST_DIR := build/test
FUZZ_DIR := build/fuzz
BENCH_DIR := build/bench
FUZZ_SECONDS ?= 40

.PHONY: demo test bench deps build fuzz clean

deps:
	bash scripts/install-deps.sh
	@# the viewer's npm packages (three.js, esbuild, playwright-core), pinned by the lockfile
	@if [ ! -f viewer/node_modules/.package-lock.json ] || \
	   [ viewer/package-lock.json -nt viewer/node_modules/.package-lock.json ]; then \
	  cd viewer && npm ci --no-audit --no-fund; fi

build: deps
	cmake -S . -B $(RELEASE_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Release -DTANDEM_BUILD_TESTS=OFF
	cmake --build $(RELEASE_DIR) -j $(JOBS)

demo: build
	bash examples/demo.sh $(RELEASE_DIR)/apps/tandem

test: deps
	cmake -S . -B $(TEST_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Debug -DTANDEM_SANITIZE=ON \
	  -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" \
	  -DTANDEM_WARNINGS_AS_ERRORS=ON
	cmake --build $(TEST_DIR) -j $(JOBS)
	cd $(TEST_DIR) && ctest --output-on-failure -j $(JOBS)
	$(MAKE) --no-print-directory fuzz

# libFuzzer for a bounded time (FUZZ_SECONDS each) on the readers of user files: BVH, recognizer
# models (JSON), the TOML files (scenes, ACTIONS.toml, TEST.toml, body mappings), the live
# server's messages and CIPC models (JSON); any crash, leak, sanitizer report or property violation fails.
fuzz: deps
	CXX=clang++ cmake -S . -B $(FUZZ_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DTANDEM_BUILD_TESTS=OFF -DTANDEM_BUILD_FUZZERS=ON
	cmake --build $(FUZZ_DIR) -j $(JOBS) --target bvh_fuzz model_fuzz toml_fuzz protocol_fuzz cipc_fuzz
	bash fuzz/run.sh $(FUZZ_DIR)/fuzz/bvh_fuzz $(FUZZ_SECONDS)
	bash fuzz/run.sh $(FUZZ_DIR)/fuzz/model_fuzz $(FUZZ_SECONDS)
	bash fuzz/run.sh $(FUZZ_DIR)/fuzz/toml_fuzz $(FUZZ_SECONDS)
	bash fuzz/run.sh $(FUZZ_DIR)/fuzz/protocol_fuzz $(FUZZ_SECONDS)
	bash fuzz/run.sh $(FUZZ_DIR)/fuzz/cipc_fuzz $(FUZZ_SECONDS)

bench: deps
	cmake -S . -B $(BENCH_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Release -DTANDEM_BUILD_TESTS=OFF \
	  -DTANDEM_BUILD_BENCHMARKS=ON
	cmake --build $(BENCH_DIR) -j $(JOBS)
	bash benchmarks/run.sh $(BENCH_DIR)

clean:
	rm -rf build
