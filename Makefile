# The two commands of README's quick start: `make run` and `make test`.
BUILD ?= build
JOBS ?= $(shell nproc)
HOST ?= 127.0.0.1
PORT ?= 8080
DB ?= data/affordances.db
MODELS ?= $(BUILD)/models/default

.PHONY: run test test-deps build deps models configure bench bench-deps clean format fuzz fuzz-build sanitize

run: build models
	@echo "Serving $(MODELS) on http://$(HOST):$(PORT) (database $(DB)); Ctrl-C stops it."
	./$(BUILD)/grasp-server --host $(HOST) --port $(PORT) --db $(DB) --models $(MODELS)

test: build models test-deps
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

test-deps:
	@tools/install_deps.sh tools/debian-packages-test.txt

deps:
	@tools/install_deps.sh

configure: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null

build: configure
	@cmake --build $(BUILD) -j$(JOBS)

# The MediaPipe Hands models from npm (cached after the first run), converted by tools/ to ONNX.
models: deps
	@tools/prepare_default_model.sh $(BUILD)/models

# Benchmarks, never timed tests: each prints ratios measured in one run. The HTTP one starts the
# built server and a Python peer on 127.0.0.1 (bench/run_http_bench.sh says what it measures).
bench: build models bench-deps
	cmake --build $(BUILD) -j$(JOBS) --target hand_pipeline_bench http_load
	GRASP_MODELS_DIR=$(BUILD)/models $(BUILD)/bench/hand_pipeline_bench
	bench/run_http_bench.sh $(BUILD)

bench-deps:
	@tools/install_deps.sh tools/debian-packages-bench.txt

# libFuzzer targets under ASan and UBSan, each run FUZZ_SECONDS from fuzz/corpus/<target>.
FUZZ_BUILD ?= build-fuzz
FUZZ_SECONDS ?= 60
FUZZERS = multipart_fuzz json_fuzz csv_fuzz image_fuzz

fuzz-build: deps
	@tools/install_deps.sh tools/debian-packages-test.txt
	@cmake -S . -B $(FUZZ_BUILD) -DGRASP_FUZZ=ON -DBUILD_TESTING=OFF \
	  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	cmake --build $(FUZZ_BUILD) -j$(JOBS) --target $(FUZZERS)

fuzz: fuzz-build
	@for f in $(FUZZERS); do echo "== $$f ($(FUZZ_SECONDS) s)"; \
	  fuzz/run_fuzzer.sh $(FUZZ_BUILD)/fuzz/$$f fuzz/corpus/$$f $(FUZZ_SECONDS) || exit 1; done

# The whole suite under AddressSanitizer and UndefinedBehaviorSanitizer.
sanitize: deps test-deps
	@cmake -S . -B build-asan -DGRASP_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	cmake --build build-asan -j$(JOBS)
	cd build-asan && ctest --output-on-failure -j$(JOBS)

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD)
