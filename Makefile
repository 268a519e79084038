# uavswarm: two user commands, each doing its own set-up on a fresh machine (Python 3.11).
#   make demo   the paper-001 scenario: 4 aircraft processes in lockstep over DDS, dynamic trigger,
#               recorded to MCAP, summary printed (broadcasts against one per step)
#   make test   the whole test suite: the tests without DDS on two workers, then the DDS tests one
#               at a time (they start processes whose timing must not compete with other tests)
.PHONY: demo test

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
	$(PY) -m pytest -m "not dds" -n 2; core=$$?; $(PY) -m pytest -m dds; dds=$$?; \
	  [ $$core -eq 0 ] && [ $$dds -eq 0 ]
