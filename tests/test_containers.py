"""docker/: no container engine runs on these machines, so the image and the compose file are
checked for what they say, and what they run is run by tests/test_multihost.py (each compose
service in a network namespace of its own). Here: the image installs with the one install step
`make` uses; the compose file starts the scenario's whole roster, the clock and the recorder on
one internal network; every command names a module that exists and arguments it accepts."""
from __future__ import annotations

import importlib
import re
from pathlib import Path

import yaml

from multihost import COMPOSE, DOCKERFILE, IMAGE_PYTHON, dockerfile_instruction, image_entrypoint, image_env, service_commands
from uav_sim_node.nodes.runtime import split_ros_args
from uav_sim_node.scenario import load

REPO = Path(__file__).resolve().parents[1]
INSTALL = "scripts/install.sh"
ADD_ARGUMENTS = {"uav_sim_node.nodes.aircraft": "add_aircraft_arguments", "uav_sim_node.nodes.clock": "add_clock_arguments",
                 "uav_sim_node.nodes.recorder": "add_recorder_arguments"}


def compose() -> dict:
    return yaml.safe_load(COMPOSE.read_text())


def test_image_and_make_share_one_install_step():
    (run,) = dockerfile_instruction("RUN")
    assert run.startswith(f"{INSTALL} /opt/uavswarm/.venv "), run
    recipe = (REPO / "Makefile").read_text()
    assert re.search(rf"^\t{re.escape(INSTALL)} \$\(VENV\)", recipe, re.M), "make installs with the same script"
    copied = {line.split()[0] for line in dockerfile_instruction("COPY")}
    script = (REPO / INSTALL).read_text()
    for needed in ("requirements.lock", "src/"):
        assert needed in script and needed in copied, needed
    assert INSTALL in copied
    assert "pip install" not in DOCKERFILE.read_text().replace(INSTALL, ""), "no second dependency list in the image"


def test_image_runs_the_aircraft_process_over_udp_on_its_subnet():
    assert image_entrypoint() == [IMAGE_PYTHON, "-m", "uav_sim_node.nodes.aircraft"]
    env = image_env()
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET" and env["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"


def test_compose_starts_the_roster_the_clock_and_the_recorder_on_one_internal_network():
    spec = compose()
    commands = service_commands()
    scenarios = {argv[argv.index("--scenario") + 1] for argv in commands.values()}
    assert len(scenarios) == 1, scenarios
    (scenario_file,) = scenarios
    assert (REPO / scenario_file).is_file() and scenario_file.startswith("ros_ws/config/"), "the image copies ros_ws/config/"
    roster = load(REPO / scenario_file).ids
    assert set(commands) == {"recorder", "clock", *roster}
    assert list(spec["networks"]) == ["swarm"] and spec["networks"]["swarm"]["internal"] is True
    for name, service in spec["services"].items():
        assert service["networks"] == ["swarm"], name
    for aircraft in roster:
        argv = commands[aircraft]
        assert argv[argv.index("--id") + 1] == aircraft == spec["services"][aircraft]["hostname"]
        assert "use_sim_time:=true" in argv, "lockstep aircraft follow /clock"
    recorder = spec["services"]["recorder"]
    out = commands["recorder"][commands["recorder"].index("--out") + 1]
    assert any(volume.split(":")[1] == "/opt/uavswarm/runs" for volume in recorder["volumes"]) and out.startswith("runs/")


def test_every_command_is_a_module_that_accepts_its_arguments():
    import argparse

    for service, argv in service_commands().items():
        assert argv[:2] == [IMAGE_PYTHON, "-m"], service
        module = importlib.import_module(argv[2])
        assert callable(module.main), service
        parser = argparse.ArgumentParser()
        getattr(module, ADD_ARGUMENTS[argv[2]])(parser)
        args = parser.parse_args(split_ros_args(argv[3:]))
        assert Path(REPO / args.scenario).is_file(), service
