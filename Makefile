# uavswarm: two user commands, each doing its own set-up on a fresh machine (Python 3.11).
#   make demo   the paper-001 scenario: 4 aircraft processes in lockstep over DDS, dynamic trigger,
#               recorded to MCAP, summary printed (broadcasts against one per step)
#   make test   the whole test suite: all but the wall-clock tests on two workers (lockstep DDS runs
#               are deterministic under load), then the DDS tests whose checks depend on wall-clock
#               timing one at a time (marker wall_clock: their processes must not compete for cores)
#   make soak   the wall-clock phase 10 times over on a fresh clone of HEAD, failures counted per test
#               (bench/soak.py, writes bench/results/soak.json; SOAK_REPEATS=N for another count)
.PHONY: demo test soak

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.uavswarm-installed

$(STAMP): scripts/install.sh requirements.lock $(wildcard src/*/setup.py)
	scripts/install.sh $(VENV) $(PYTHON)
	touch $(STAMP)

demo: $(STAMP)
	ros_ws/launch/swarm.sh --scenario ros_ws/config/paper001_formation.yaml --mode lockstep --out runs

test: $(STAMP)
	$(PY) -m pytest -m "not wall_clock" -n 2 --dist loadscope; parallel=$$?; $(PY) -m pytest -m wall_clock; alone=$$?; \
	  [ $$parallel -eq 0 ] && [ $$alone -eq 0 ]

SOAK_REPEATS ?= 10
soak: $(STAMP)
	$(PY) bench/soak.py --repeats $(SOAK_REPEATS)
