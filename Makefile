# The two commands of README's quick start: `make run` and `make test`.
BUILD ?= build
JOBS ?= $(shell nproc)
HOST ?= 127.0.0.1
PORT ?= 8080
DB ?= data/affordances.db
MODELS ?= $(BUILD)/models/default

.PHONY: run test test-deps build deps models configure bench bench-deps eval eval-deps clean \
  format fuzz fuzz-build sanitize asan-configure image

run: build models
	@echo "Serving $(MODELS) on http://$(HOST):$(PORT) (database $(DB)); Ctrl-C stops it."
	./$(BUILD)/grasp-server --host $(HOST) --port $(PORT) --db $(DB) --models $(MODELS)

# The suite, then the suite again under the sanitizers with the fuzzers' short runs (`sanitize`).
test: build models test-deps
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)
	@$(MAKE) --no-print-directory sanitize

test-deps:
	@tools/install_deps.sh tools/debian-packages-test.txt
	@tools/install_deps.sh tools/debian-packages-replicas.txt || \
	  echo "make test: PostgreSQL or nginx could not be installed; the tests on them will skip"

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
	cmake --build $(BUILD) -j$(JOBS) --target hand_pipeline_bench http_load video_bench
	GRASP_MODELS_DIR=$(BUILD)/models $(BUILD)/bench/hand_pipeline_bench
	GRASP_MODELS_DIR=$(BUILD)/models $(BUILD)/bench/video_bench
	bench/run_http_bench.sh $(BUILD)
	bench/run_replicas_bench.sh $(BUILD)

bench-deps:
	@tools/install_deps.sh tools/debian-packages-bench.txt tools/debian-packages-replicas.txt

# The paper's Table I on a folder of labelled photos, through the built server's endpoints, with
# the default model and with a head learned from each fold's training part (README, "Right on
# real photos"). Writes $(EVAL_OUT)/report.md, report.json and reliability.png.
EVAL_DATA ?= ../shared/data/grasps/aist-hand
EVAL_OUT ?= $(BUILD)/eval
EVAL_FOLDS ?= 3
eval: build models eval-deps
	/usr/bin/python3 bench/eval/run_eval.py --data $(EVAL_DATA) --out $(EVAL_OUT) \
	  --folds $(EVAL_FOLDS) --server $(BUILD)/grasp-server --models $(MODELS)

eval-deps:
	@tools/install_deps.sh tools/debian-packages-eval.txt

# One sanitized build, by clang with ASan and UBSan: the suite (reading $(BUILD)'s converted
# models) and the five libFuzzer targets, whose short runs from fuzz/corpus are its fuzz.* tests.
ASAN_BUILD ?= build-asan
ASAN_CMAKE = -DGRASP_SANITIZE=ON -DGRASP_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRASP_MODELS_DIR=$(abspath $(BUILD))/models
# A finding fails its test: ASan and UBSan stop at the first report (UBSan is also compiled with
# -fno-sanitize-recover), leaks are reported at exit, and status 99 cannot pass for a status a
# test expects of the server (0, 1, 2; 77 is ctest's skip).
SANITIZER_ENV = \
  ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:exitcode=99:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:exitcode=99

# A build-asan configured by an older Makefile with another compiler would make CMake delete its
# cache and stop; start that cache afresh instead.
asan-configure: deps test-deps
	@if [ -f $(ASAN_BUILD)/CMakeCache.txt ] && \
	  ! grep -q '^CMAKE_CXX_COMPILER:.*clang++' $(ASAN_BUILD)/CMakeCache.txt; then \
	  rm -f $(ASAN_BUILD)/CMakeCache.txt; fi
	@cmake -S . -B $(ASAN_BUILD) $(ASAN_CMAKE) >/dev/null

sanitize: models asan-configure
	cmake --build $(ASAN_BUILD) -j$(JOBS)
	cd $(ASAN_BUILD) && $(SANITIZER_ENV) ctest --output-on-failure -j$(JOBS)

# The long runs: each fuzzer FUZZ_SECONDS (0: unbounded) and at most FUZZ_RUNS inputs (empty:
# unbounded) from fuzz/corpus/<target>; new inputs go to a scratch folder, a finding's reproducer
# to /tmp/grasp-fuzz-artifacts.
FUZZ_SECONDS ?= 60
FUZZ_RUNS ?=
FUZZERS = multipart_fuzz json_fuzz csv_fuzz image_fuzz framing_fuzz

fuzz-build: asan-configure
	cmake --build $(ASAN_BUILD) -j$(JOBS) --target $(FUZZERS)

fuzz: fuzz-build
	@for f in $(FUZZERS); do echo "== $$f ($(FUZZ_SECONDS) s, $(or $(FUZZ_RUNS),any number of) runs)"; \
	  $(SANITIZER_ENV) fuzz/run_fuzzer.sh $(ASAN_BUILD)/fuzz/$$f fuzz/corpus/$$f $(FUZZ_SECONDS) \
	    $(FUZZ_RUNS) || exit 1; done

# The container image (docker/Dockerfile), built with podman and smoke-tested as a user runs it:
# health check, a recognition, an edit that survives a restart, SIGTERM. Prints build time and size.
image:
	docker/build_image.sh

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
