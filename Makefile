# marginal — top-level entry points. Every target installs missing Debian packages first.
BUILD ?= build
JOBS  ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: deps build run test test-asan bench validate clean

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS)

# The main job: prepare, report and analyse the standard packing (see README).
run: build
	@bash scripts/main-job.sh $(BUILD)/bin/marginal out

# The tests need only the command and the test binary (the benchmarks are built by make build/bench).
test: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS) --target marginal_cli marginal_tests
	@cd $(BUILD) && ctest --output-on-failure --no-tests=error -j $(JOBS) -L fast
	@$(MAKE) --no-print-directory test-asan

# Unit and consistency tests under AddressSanitizer + UndefinedBehaviorSanitizer (debug
# assertions on, -O1: Eigen at -O0 made the suite take 15 minutes).
test-asan: deps
	@cmake -S . -B $(BUILD)-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" -DMARGINAL_SANITIZE=ON -DMARGINAL_BENCH=OFF >/dev/null
	@cmake --build $(BUILD)-asan -j $(JOBS) --target marginal_tests
	@cd $(BUILD)-asan && ctest --output-on-failure --no-tests=error -j $(JOBS) -L fast -E Slow

bench: build
	@bash bench/run-all.sh $(BUILD)

validate: build
	@bash tests/validation/run-all.sh $(BUILD)/bin/marginal

clean:
	rm -rf $(BUILD) $(BUILD)-asan
