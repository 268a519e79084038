"""The numerics pin (uav_sim_node.numerics): every interpreter of the venv runs OpenBLAS's Nehalem
kernels and numpy's baseline loops, whatever the host's environment asks for, so a recording does
not depend on the kernel or the SIMD level the host would pick. Each case runs in a fresh
interpreter, the way a node, the CLI or a sweep worker starts."""
from __future__ import annotations

import os
import subprocess
import sys

from uav_sim_node import numerics

PINNED = "OpenBLAS Nehalem, numpy SIMD baseline"
HOST_ASKS = [{"OPENBLAS_CORETYPE": "Haswell"}, {"OPENBLAS_CORETYPE": "Sandybridge", "NPY_DISABLE_CPU_FEATURES": "X86_V4"},
             {"OPENBLAS_CORETYPE": "Nehalem", "NPY_DISABLE_CPU_FEATURES": ""}]
"""What a host's environment may say (the host of 2026-12-25 exported OPENBLAS_CORETYPE=Haswell);
kernels of x86-64-v3 at most, which the claim's hosts all run."""

SAYS_NUMERICS = "from uav_sim_node.numerics import in_effect; print(in_effect())"

RECORDING_DIGEST = """
import hashlib, sys, tempfile
from pathlib import Path
from uav_sim_node.numerics import in_effect
from uav_sim_node.recording import read_raw
from uav_sim_node.runner import run_inprocess
from uav_sim_node.scenario import load
with tempfile.TemporaryDirectory() as scratch:
    run = run_inprocess(load(sys.argv[1], duration_s=2.0), Path(scratch) / "run")
    digest = hashlib.sha256()
    for topic, _type, t_ns, data in read_raw(run):
        if topic.rsplit("/", 1)[-1] in ("state", "cmd", "broadcast"):
            digest.update(f"{topic} {t_ns}".encode() + data)
print(in_effect(), digest.hexdigest(), sep="|")
"""
"""A 2 s in-process recording's states, commands and broadcasts, hashed (our codec writes the CDR
padding as zeros, so the bytes are the numbers), with the numerics it ran on."""

CROSSING = os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir, "ros_ws", "config", "crossing_swap.yaml")


def fresh_interpreter(code: str, *args: str, **env: str) -> str:
    environment = {k: v for k, v in os.environ.items() if k not in (*numerics.PINNED, numerics.OPT_OUT)}
    return subprocess.run([sys.executable, "-c", code, *args], env={**environment, **env}, check=True,
                          capture_output=True, text=True).stdout.strip()


def test_the_venv_writes_the_pin_as_the_module_says():
    import sysconfig

    pth = os.path.join(sysconfig.get_paths()["purelib"], numerics.PTH_FILE)
    assert os.path.exists(pth), f"{pth} is missing: run scripts/install.sh (make test does)"
    with open(pth) as f:
        assert f.read() == numerics.pth_line()


def test_every_interpreter_runs_the_pinned_numerics_whatever_the_host_asks_for():
    for asks in HOST_ASKS:
        assert fresh_interpreter(SAYS_NUMERICS, **asks) == PINNED, asks


def test_the_opt_out_leaves_the_host_its_kernels():
    said = fresh_interpreter(SAYS_NUMERICS,
                             OPENBLAS_CORETYPE="Sandybridge", **{numerics.OPT_OUT: "1"})
    assert said.startswith("OpenBLAS Sandybridge"), said


def test_a_recording_is_the_same_whatever_kernel_the_host_asks_for_and_differs_without_the_pin():
    """crossing_swap (six aircraft, the collision-cone filter): its 3-vector dot products and norms
    are rounded differently in the last bit by OpenBLAS's Haswell and Nehalem kernels, so without
    the pin its recording differs between them (the second half: the first could fail)."""
    pinned = {fresh_interpreter(RECORDING_DIGEST, CROSSING, **asks) for asks in HOST_ASKS}
    assert len(pinned) == 1 and pinned.pop().startswith(PINNED + "|")
    unpinned = {fresh_interpreter(RECORDING_DIGEST, CROSSING, OPENBLAS_CORETYPE=core, **{numerics.OPT_OUT: "1"})
                for core in ("Haswell", "Nehalem")}
    assert len({said.split("|")[1] for said in unpinned}) == 2, unpinned
