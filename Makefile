# auvsim: `make demo` sets everything up and runs the default scenario; `make test` sets up and
# runs every test; `make test-unit` only the unit lane (no process, no bus: tests/conftest.py);
# `make bench` prints the performance figures (`make bench-startup` only the start-up and fixed
# costs; `make bench-sweep` a sweep's throughput). A second call rebuilds nothing.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BUILD := build
VPY := $(VENV)/bin/python
DEMO_SCENARIO ?= scenarios/poi_survey.yaml

.PHONY: setup demo test test-unit test-integration bench bench-startup bench-realtime bench-sweep bench-tick bench-recording \
        bench-identify case-study-figures clean

setup: $(BUILD)/.stamp-sysdeps $(VENV)/.stamp-installed
	@if [ ! -f $(BUILD)/build.ninja ]; then \
	  cmake -S . -B $(BUILD) -G Ninja -DLCM_CMAKE_DIR="$$($(VPY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/lib/lcm/cmake"; \
	fi
	@cmake --build $(BUILD)
	@$(VPY) -c 'import sysconfig, pathlib; pathlib.Path(sysconfig.get_paths()["purelib"], "auvsim_lcmtypes.pth").write_text(str(pathlib.Path("$(BUILD)/lcmtypes").resolve()) + "\n")'
	@$(VPY) scripts/compile_autopilot_core.py  # the autopilot core with mypyc; nothing to do while it is current
	@# Bytecode for every process's modules, so that a process does not compile them at each start
	@# where PYTHONDONTWRITEBYTECODE is set (20-65 ms of CPU each); only changed files are compiled again.
	@$(VPY) -m compileall -q -j 0 auvsim auvbus autopilot mission_planner scripted_references open_loop links viz $(BUILD)/lcmtypes

$(BUILD)/.stamp-sysdeps: scripts/install_system_packages.sh
	@bash scripts/install_system_packages.sh
	@mkdir -p $(BUILD) && touch $@

$(VENV)/.stamp-installed: requirements.txt pyproject.toml
	@test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	@$(VPY) -m pip install -q --disable-pip-version-check -r requirements.txt
	@$(VPY) -m pip install -q --disable-pip-version-check --no-build-isolation --no-deps -e .
	@touch $@

demo: setup
	$(VENV)/bin/auvsim run $(DEMO_SCENARIO)

test: setup
	ctest --test-dir $(BUILD) --output-on-failure
	$(VENV)/bin/pytest -q --durations=15 tests

test-unit: setup
	$(VENV)/bin/pytest -q -m unit tests

test-integration: setup
	ctest --test-dir $(BUILD) --output-on-failure
	$(VENV)/bin/pytest -q -m integration tests

bench: setup
	$(VPY) bench/bench.py
	$(VPY) bench/tick.py
	$(VPY) bench/recording.py
	$(VPY) bench/identify.py

bench-sweep: setup
	$(VPY) bench/sweep.py

bench-tick: setup
	$(VPY) bench/tick.py

bench-recording: setup
	$(VPY) bench/recording.py

bench-identify: setup
	$(VPY) bench/identify.py

case-study-figures: setup  # runs the shipped chapter-6 sweeps (about 4.5 min) and rewrites docs/case_studies/*.png
	$(VPY) scripts/make_case_study_figures.py

bench-startup: setup
	$(VPY) bench/startup.py

bench-realtime: setup
	$(VPY) bench/realtime_jitter.py

clean:
	rm -rf $(BUILD) $(VENV) autopilot/core/*.so autopilot/core/compiled.json auvbus/*.so auvbus/compiled.json
