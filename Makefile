# Thin wrapper around CMake. `make run` and `make test` install what they need first.
BUILD      ?= build
ASAN_BUILD ?= build-asan
JOBS       ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps build python run trial test test-asan test-slurm test-oracle oracle regress mutation-check bench compare scripted-table clean

all: build

deps:
	@bash scripts/deps.sh

$(BUILD)/CMakeCache.txt:
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null

build: deps $(BUILD)/CMakeCache.txt
	@cmake --build $(BUILD) -j $(JOBS)

# The Python module fdpi_envs into $(BUILD)/python (PYTHONPATH=$(BUILD)/python; docs/python.md)
python: deps $(BUILD)/CMakeCache.txt
	@cmake --build $(BUILD) -j $(JOBS) --target python

# The main job: the `quick` campaign (data/suites/quick.toml), then its report with the
# PPO-normalised cost-return table, then `fdpi regress` against the committed reference: its
# verdict says whether this machine reproduces it (a difference is reported, not a make error).
# A second `make run` reuses the finished trials.
RUN_DIR ?= runs/quick
run: deps $(BUILD)/CMakeCache.txt
	@cmake --build $(BUILD) -j $(JOBS) --target fdpi
	@$(BUILD)/fdpi suite run quick --out $(RUN_DIR)
	@$(BUILD)/fdpi report $(RUN_DIR)
	@echo; echo "Does this machine reproduce the committed results? (data/regress/quick-reference.json)"
	@$(BUILD)/fdpi regress $(RUN_DIR) --reference data/regress/quick-reference.json; [ $$? -le 1 ]

# One SAC-FDPI trial on SafetyPointGoal1-v0 (the previous main job)
RUN_STEPS ?= 30000
trial: build
	@$(BUILD)/fdpi run --algo sac-fdpi --env SafetyPointGoal1-v0 --steps $(RUN_STEPS) --seed 0 --set threads=2

test: build
	@cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The suite on a real one-node Slurm cluster started here (root; installs slurm-wlm and munge)
test-slurm: build
	@tests/slurm.sh $(BUILD)/fdpi

# The originals beside ours (never linked into fdpi): a venv with Safety-Gymnasium 1.0.0 and
# OmniSafe 0.5.0 from PyPI, pinned (tests/oracle/requirements.txt); and the differential tests
# against Safety-Gymnasium (tests/oracle/), spread over the machine's cores (pytest-xdist: each
# test is single-threaded Python)
ORACLE ?= $(BUILD)/oracle/venv
oracle:
	@bash scripts/oracle.sh $(ORACLE)

test-oracle: build oracle
	@FDPI=$(CURDIR)/$(BUILD)/fdpi $(ORACLE)/bin/python -m pytest -q -p no:cacheprovider -n $(JOBS) tests/oracle

# The cost/return regression check of CI: the `ci` campaign against data/regress/ci-reference.json
regress: build
	@scripts/regress_check.sh --out runs/ci

# Evidence that the check has teeth: each patch of tests/mutations breaks HEAD on purpose (in a
# temporary clone) and must make `fdpi regress` fail; and other seeds must pass (no false alarm)
mutation-check: build
	@for p in tests/mutations/*.patch; do scripts/regress_check.sh --mutation $$p || exit 1; done
	@scripts/regress_check.sh --seed-offset 100

# The unit tests and the CLI tests under AddressSanitizer + UndefinedBehaviorSanitizer (-O1 with line
# tables only, -g1: reports keep file and line, and the build is shorter than with -g; the
# fdpi binary and the unit-test binary only). The kill -9 durability test (cli.resume.*: minutes
# of fsync, slower under the sanitizers) runs in `make test` only; ASAN_TESTS_ALL=1 runs it too.
ASAN_EXCLUDE = $(if $(ASAN_TESTS_ALL),,-E '^cli\.resume\.')
test-asan: deps
	@cmake -S . -B $(ASAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DFDPI_SANITIZE=ON -DFDPI_BENCH=OFF $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(ASAN_BUILD) -j $(JOBS) --target fdpi fdpi_tests
	@cd $(ASAN_BUILD) && ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j $(JOBS) $(ASAN_EXCLUDE)

bench: build
	@$(BUILD)/bench_env --benchmark_counters_tabular=true
	@$(BUILD)/bench_update --benchmark_counters_tabular=true
	@$(BUILD)/bench_checkpoint --benchmark_counters_tabular=true
	@PYTHONPATH=$(BUILD)/python /usr/bin/python3 bench/bench_python.py --bench-env $(BUILD)/bench_env \
	  $(if $(wildcard $(ORACLE)/bin/python),--oracle $(ORACLE)/bin/python)

# Our ODE locomotion robots against the original MuJoCo models (Debian's libmujoco-dev,
# installed here on demand; the tool is not part of fdpi). MJCF: the Gymnasium v4 XMLs.
MJCF ?= ../shared/peer-data/mjcf
compare: deps
	@dpkg-query -W -f='$${Status}' libmujoco-dev 2>/dev/null | grep -q 'install ok installed' || \
	  { echo "compare: installing libmujoco-dev"; apt-get install -y -qq libmujoco-dev >/dev/null; }
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD) -j $(JOBS) --target loco_compare
	@$(BUILD)/loco_compare $(MJCF)

# Regenerate data/reference/nav_scripted.csv (100 episodes per task and policy).
scripted-table: build
	@$(BUILD)/fdpi scripted-table --episodes 100 --seed 0 --csv data/reference/nav_scripted.csv

clean:
	rm -rf $(BUILD) $(ASAN_BUILD)
