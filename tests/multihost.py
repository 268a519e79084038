"""The container swarm of docker/compose.yaml run for real without a container engine: one network
namespace per service (`netns.Hosts`), each running the command its container would run
(the image's ENTRYPOINT, the service's `entrypoint`/`command`, the image's ENV), with the
repository as the image's working directory. Used by tests/test_multihost.py and
bench/partition.py.

Discovery between the namespaces, three ways (`discovery=`):
  * "multicast": Fast DDS's simple discovery over multicast on the bridge
    (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, the image's setting);
  * "static_peers": multicast blocked at every host, ROS_STATIC_PEERS lists every host's address
    (rmw_fastrtps adds them as Fast DDS initial peers);
  * "xml_peers": multicast blocked, a Fast DDS XML profile (FASTRTPS_DEFAULT_PROFILES_FILE) whose
    default participant lists the hosts as initialPeersList, ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
    so that rmw_fastrtps leaves the profile's discovery as it is;
  * "mixed_peers": multicast blocked, the services alternate between the two unicast ways (in
    compose order: recorder static peers, clock XML, uav1 static peers, ...): one swarm.
Traffic is UDPv4 only (FASTDDS_BUILTIN_TRANSPORTS, set in the image): the namespaces share
/dev/shm, and shared memory would carry the data past a cut link.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from contextlib import ExitStack

import yaml

from netns import Hosts
from waiting import wait_until
from uav_sim_node.domain import claim, release

REPO = Path(__file__).resolve().parents[1]
COMPOSE = REPO / "docker" / "compose.yaml"
DOCKERFILE = REPO / "docker" / "Dockerfile"
IMAGE_PYTHON = "/opt/uavswarm/.venv/bin/python"
WITNESS = Path(__file__).resolve().parent / "witness.py"
DISCOVERY = ("multicast", "static_peers", "xml_peers", "mixed_peers")


def dockerfile_instruction(name: str, path: Path = DOCKERFILE) -> list[str]:
    """The arguments of every `name` instruction of a Dockerfile (continuation lines joined)."""
    text = re.sub(r"\\\n\s*", " ", path.read_text())
    return [line.split(None, 1)[1] for line in text.splitlines() if line.split(None, 1)[:1] == [name]]


def image_entrypoint() -> list[str]:
    (entrypoint,) = dockerfile_instruction("ENTRYPOINT")
    return json.loads(entrypoint)


def image_env() -> dict[str, str]:
    env = {}
    for instruction in dockerfile_instruction("ENV"):
        env.update(item.split("=", 1) for item in instruction.split())
    return env


def service_commands(compose: Path = COMPOSE) -> dict[str, list[str]]:
    """service → the argv its container runs: entrypoint (the service's, else the image's) + command."""
    services = yaml.safe_load(compose.read_text())["services"]
    default = image_entrypoint()
    return {name: [*spec.get("entrypoint", default), *spec.get("command", [])] for name, spec in services.items()}


def roster_commands(roster: list[str], compose: Path = COMPOSE) -> dict[str, list[str]]:
    """The compose services for another roster: recorder and clock as they are, one aircraft
    service per id, each uav1's command with its own --id (as the compose file says to add more)."""
    commands = service_commands(compose)
    template = commands["uav1"]
    aircraft = {}
    for aircraft_id in roster:
        argv = list(template)
        argv[argv.index("--id") + 1] = aircraft_id
        aircraft[aircraft_id] = argv
    return {"recorder": commands["recorder"], "clock": commands["clock"], **aircraft}


def local_argv(argv: list[str], **overrides) -> list[str]:
    """A container argv as run here: this interpreter for the image's, `--key value` overrides
    before the ROS arguments (argparse keeps the last of a repeated option)."""
    argv = [sys.executable if a == IMAGE_PYTHON else a for a in argv]
    extra = [item for key, value in overrides.items() for item in (f"--{key.replace('_', '-')}", str(value))]
    cut = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return [*argv[:cut], *extra, *argv[cut:]]


def peers_profile(addresses: list[str]) -> str:
    """A Fast DDS XML profile whose default participant discovers `addresses` by unicast."""
    locators = "".join(f"<locator><udpv4><address>{a}</address></udpv4></locator>" for a in addresses)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">\n'
            '  <participant profile_name="uavswarm_peers" is_default_profile="true"><rtps><builtin>\n'
            f'    <initialPeersList>{locators}</initialPeersList>\n'
            '  </builtin></rtps></participant>\n</profiles>\n')


@dataclass
class Partition:
    host: str
    after_start_s: float
    length_s: float


@dataclass
class HostedRun:
    run_dir: Path
    exit_codes: dict[str, int]
    heard: list[dict]
    logs: Path
    cut_at_s: float | None = None
    restored_at_s: float | None = None
    multicast_dropped: dict[str, int] = field(default_factory=dict)


PATIENCE_MARGIN_S = 30.0
"""A partitioned run raises the clock's lost timeout (`faults.lost_after_s`, 5 s by default) to the
cut's length plus this: resuming after the link returns takes up to a Fast DDS heartbeat period (3 s)
and more on a loaded machine. With the default, a cut longer than 5 s makes the clock declare the
cut aircraft lost and go on without it."""


def run_hosted_swarm(out: Path, duration_s: float, discovery: str = "multicast", partition: Partition | None = None,
                     timeout_s: float = 240.0, discovery_timeout_s: float = 30.0, scenario: Path | None = None,
                     roster: list[str] | None = None) -> HostedRun:
    """One lockstep run of the compose swarm, one namespace per service; every process and
    namespace is gone when it returns or raises. `scenario` and `roster` (its `--aircraft N` ids)
    replace the compose file's scenario and aircraft services."""
    if discovery not in DISCOVERY:
        raise ValueError(f"discovery = {discovery!r}: expected one of {DISCOVERY}")
    commands = roster_commands(roster) if roster else service_commands()
    out = Path(out)
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    run_dir = out / "run"
    domain = claim(os.getpid())
    try:
        with Hosts(commands) as hosts, ExitStack() as files:
            env = dict(os.environ, **image_env(), ROS_DOMAIN_ID=str(domain))
            addresses = list(hosts.address.values())
            if discovery != "multicast":
                hosts.block_multicast()
            profile = out / "peers.xml"
            profile.write_text(peers_profile(addresses))
            by_static_peers = dict(env, ROS_STATIC_PEERS=";".join(addresses))
            by_profile = dict(env, FASTRTPS_DEFAULT_PROFILES_FILE=str(profile), ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT")
            env_of = {service: {"multicast": env, "static_peers": by_static_peers, "xml_peers": by_profile,
                                "mixed_peers": (by_static_peers, by_profile)[i % 2]}[discovery]
                      for i, service in enumerate(commands)}
            overrides = {"duration": duration_s, "discovery_timeout": discovery_timeout_s}
            if partition is not None:  # a cut is a pause only while the clock's patience outlasts it
                overrides["faults"] = f"lost_after_s={partition.length_s + PATIENCE_MARGIN_S}"
            if scenario is not None:
                overrides["scenario"] = scenario
            if roster:
                overrides["aircraft"] = len(roster)
            scenario = scenario or commands["clock"][commands["clock"].index("--scenario") + 1]
            witness_log = files.enter_context(open(logs / "witness.log", "w"))
            witness = hosts.start("clock", [sys.executable, WITNESS, "--scenario", scenario, "--duration", duration_s,
                                            *(["--aircraft", len(roster)] if roster else []),
                                            "--out", out / "witness.jsonl"], env=env_of["clock"], cwd=REPO, stdout=witness_log, stderr=witness_log)
            started = {}
            # The clock and the aircraft count the witness as a reader of their ticks and acks
            # (--witnesses 1): the run starts only once their writers have matched it, so the
            # bystander hears it from step 0 however long unicast discovery takes.
            for service, argv in commands.items():
                log = files.enter_context(open(logs / f"{service}.log", "w"))
                extra = {"out": run_dir} if service == "recorder" else {"witnesses": 1}
                started[service] = hosts.start(service, local_argv(argv, **overrides, **extra), env=env_of[service], cwd=REPO,
                                               stdout=log, stderr=log)
            result = HostedRun(run_dir, {}, [], logs)
            aircraft = [s for s in commands if s.startswith("uav")]
            deadline = time.monotonic() + timeout_s
            wait_until(lambda: all("started" in (logs / f"{a}.log").read_text() for a in aircraft)
                       or any(p.poll() is not None for p in started.values()),  # a process that ended: its exit code tells
                       timeout_s, "every aircraft to start its run",
                       seen=lambda: [a for a in aircraft if "started" not in (logs / f"{a}.log").read_text()])
            start = time.monotonic()
            if partition is not None:
                time.sleep(max(0.0, partition.after_start_s - (time.monotonic() - start)))
                result.cut_at_s = time.time()
                hosts.cut(partition.host)
                time.sleep(partition.length_s)
                hosts.restore(partition.host)
                result.restored_at_s = time.time()
            for service, proc in started.items():
                try:
                    proc.wait(timeout=max(1.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
            hosts.stop_processes(grace_s=10.0)
            result.exit_codes = {service: proc.returncode for service, proc in started.items()}
            witness.wait()
            result.multicast_dropped = {name: hosts.multicast_dropped(name) for name in hosts.names}
    finally:
        release(domain)
    witness_file = out / "witness.jsonl"
    if witness_file.exists():
        result.heard = [json.loads(line) for line in witness_file.read_text().splitlines()]
    return result
