"""Discovery hygiene and DDS Security at the launcher: runs stay on localhost and on a domain of
their own; a domain where someone else's nodes live is refused (or joined with a warning when
asked); a secured run is refused, naming the cause, when the keystore lacks an enclave or the
middleware lacks the security plugins (the PyPI wheels' Fast DDS)."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from conftest import BIN, DEFAULT_SCENARIO, SWARM_SH, descendants, only_run_dir, run_swarm
from waiting import wait_until
from test_launcher import node_role
from uav_sim_node.domain import COUNT, FIRST_ID
from uav_sim_node.nodes.preflight import ENCLAVE_FILES
from uav_sim_node.recording import read_metadata

pytestmark = [pytest.mark.dds, pytest.mark.wall_clock]

PROBE_S = 6.0
"""Two of Fast DDS's 3 s announcement periods: the launcher's default probe (3 s) found a
foreign node within 0.04-2.5 s on a machine loaded 4x over its cores; here the mechanism is
under test, with room for a worse moment."""
INTRUDER = r'''
import sys, time, rclpy
rclpy.init()
node = rclpy.create_node("intruder", namespace="/elsewhere")
print("up", flush=True)
time.sleep(float(sys.argv[1]))
'''


def test_a_domain_with_foreign_nodes_is_refused_or_joined_with_a_warning(tmp_path, processes, dds_env):
    intruder = processes.start([sys.executable, "-c", INTRUDER, "60"], env=dds_env, stdout=subprocess.PIPE, text=True)
    assert intruder.stdout.readline().strip() == "up"
    out = tmp_path / "runs"
    refused = run_swarm(processes, dds_env, out, "--scenario", DEFAULT_SCENARIO, "--duration", "0.5", "--probe", str(PROBE_S))
    assert refused.returncode == 2, refused.stderr
    assert f"ROS_DOMAIN_ID={dds_env['ROS_DOMAIN_ID']} has nodes this launcher did not start: /elsewhere/intruder" in refused.stderr
    assert not list(out.glob("*")), "nothing may be started nor left behind on a refused domain"
    joined = run_swarm(processes, dds_env, out, "--scenario", DEFAULT_SCENARIO, "--duration", "0.5", "--foreign", "warn",
                       "--probe", str(PROBE_S))
    assert joined.returncode == 0, joined.stderr
    assert "warning:" in joined.stderr and "/elsewhere/intruder" in joined.stderr and "joining it" in joined.stderr


def test_runs_default_to_localhost_discovery_and_a_domain_of_their_own(tmp_path, processes):
    """Two launchers at once, neither given a domain or a discovery range: each run's processes
    get LOCALHOST and a claimed domain, and the two domains differ."""
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS")}
    env["UAVSWARM_PYTHON"] = sys.executable
    launchers = [processes.start(["bash", SWARM_SH, "--scenario", DEFAULT_SCENARIO, "--duration", "1", "--out", tmp_path / f"runs{i}"],
                                 env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for i in range(2)]
    environments = {}

    def read_aircraft_environments() -> bool:
        for i, launcher in enumerate(launchers):
            for pid in descendants(launcher.pid):
                if i not in environments and node_role(pid) == "aircraft":
                    try:
                        raw = open(f"/proc/{pid}/environ", "rb").read().split(b"\0")
                    except OSError:
                        continue
                    environments[i] = dict(item.decode().split("=", 1) for item in raw if b"=" in item)
        return len(environments) == 2

    wait_until(read_aircraft_environments, 60, "an aircraft process of each launcher", seen=lambda: sorted(environments))
    for launcher in launchers:
        _out, err = launcher.communicate(timeout=120)
        assert launcher.returncode == 0, err
    assert len(environments) == 2
    assert all(e["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST" and "ROS_STATIC_PEERS" not in e for e in environments.values())
    domains = [int(read_metadata(only_run_dir(tmp_path / f"runs{i}"))["uavswarm"]["ros_domain_id"]) for i in range(2)]
    assert domains[0] != domains[1] and all(FIRST_ID <= d < FIRST_ID + COUNT for d in domains), domains
    assert domains == [int(environments[i]["ROS_DOMAIN_ID"]) for i in range(2)]


def keystore(root, enclaves):
    for enclave in enclaves:
        directory = root / "enclaves" / enclave
        directory.mkdir(parents=True)
        for name in ENCLAVE_FILES:
            (directory / name).write_text("placeholder: never read, the middleware refuses before loading it\n")
    return root


@pytest.mark.parametrize("enclaves, cause", [
    (["recorder", "clock", "uav1", "uav2", "uav3", "uav4"], "this middleware has no security plugins"),
    (["recorder", "clock", "uav1", "uav2", "uav4"], "lacks enclaves /uav3 (no enclave directory)"),
])
def test_a_secured_run_is_refused_naming_the_cause(tmp_path, processes, dds_env, enclaves, cause):
    env = dict(dds_env, ROS_SECURITY_ENABLE="true", ROS_SECURITY_STRATEGY="Enforce",
               ROS_SECURITY_KEYSTORE=str(keystore(tmp_path / "keystore", enclaves)))
    out = tmp_path / "runs"
    result = run_swarm(processes, env, out, "--scenario", DEFAULT_SCENARIO, "--duration", "0.5")
    assert result.returncode == 2, result.stderr
    assert cause in result.stderr, result.stderr
    if "plugins" in cause:
        assert "doesn't have the security libraries" in result.stderr and "-DSECURITY=ON" in result.stderr
    assert not list(out.glob("*")), "nothing starts"
