"""A bystander of a lockstep run: hears the clock's ticks and every aircraft's acks, and writes
what it heard, with the wall time it heard it, as JSON lines, each as it is heard.

    python tests/witness.py --scenario FILE --out FILE.jsonl [--ros-args -r __ns:=/fleet]

Line kinds: {"wall_s": ..., "tick": k} and {"wall_s": ..., "ack": "uavK", "step": k, "broadcasts_sent": n}.
An ack of step k says what its sender sent up to step k: k + 1 states and commands and
n broadcasts (`lockstep.py`); so the witness knows what was sent without the recorder's word,
and its tick times show when the lockstep stalled.

It is heard, not just matched: the run counts it as a reader before step 0 (`swarm.sh --witnesses 1`,
or the clock's and the aircraft's `--witnesses 1`), so every ack and tick writer sends to it from
the first; and it prints `witnessing` only once it has *heard* an ack (readiness included) from
every aircraft, which no reader-side match count can promise. It takes no part in the protocol:
the clock counts only its own acknowledgers.

It runs until SIGINT/SIGTERM (exit 0) or it has heard the end tick (k = K + 1) and, of every
aircraft, its ack of the last step or a tick marking it lost (the end tick alone is not enough:
DDS does not order messages of different writers, so it may overtake an ack).
"""
from __future__ import annotations

import json
import sys
import time

from uav_sim_node import wire
from uav_sim_node.lockstep import parse_tick
from uav_sim_node.nodes.runtime import SWARM_QOS, Interrupted, node_main
from uav_sim_node.scenario import add_arguments
from uav_sim_node.topics import READY_STEP

WITNESSING = "witnessing: an ack heard from every aircraft"


def add_witness_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--out", required=True, help="JSON-lines file to write")


def run(session, args, scenario) -> int:
    final = scenario.final_step
    heard_from: set[str] = set()
    finished: set[str] = set()  # its last ack heard, or marked lost by the clock
    ended = []

    with open(args.out, "w", buffering=1) as out:
        def note(line: dict) -> None:
            out.write(json.dumps({"wall_s": time.time(), **line}) + "\n")

        def on_tick(msg) -> None:
            k, announced = parse_tick(msg.data, scenario.ids)
            finished.update(announced.lost)
            note({"tick": k})
            if k > final:
                ended.append(True)

        def on_ack(aircraft: str, msg) -> None:
            heard_from.add(aircraft)
            step = int(msg.data[0])
            if step == final:
                finished.add(aircraft)
            if step != READY_STEP:
                note({"ack": aircraft, "step": step, "broadcasts_sent": int(msg.data[1])})

        node = session.node
        subscriptions = [node.create_subscription(wire.UInt64MultiArray, "lockstep/tick", on_tick, SWARM_QOS)]
        subscriptions += [node.create_subscription(wire.UInt64MultiArray, f"{a}/ack", lambda m, a=a: on_ack(a, m), SWARM_QOS)
                          for a in scenario.ids]
        announced = []

        def done() -> bool:
            if not announced and len(heard_from) == len(scenario.ids):
                announced.append(True)
                print(WITNESSING, flush=True)
            return len(finished) == len(scenario.ids) and bool(ended)

        try:
            session.spin_until(done)
        except Interrupted:
            pass
    return 0


def read(path) -> list[dict]:
    with open(path) as f:
        return [json.loads(line) for line in f if line.endswith("\n")]  # a line being written is not read yet


def ack_steps(heard: list[dict], aircraft: str) -> list[int]:
    """The steps of `aircraft`'s acks in the order heard (every step from 0 on, for a witness the run waited for)."""
    return [h["step"] for h in heard if h.get("ack") == aircraft]


def latest_tick(heard: list[dict]) -> int:
    return max((h["tick"] for h in heard if "tick" in h), default=-1)


def sent_counts(heard: list[dict], ids) -> dict[str, dict[str, int]]:
    """aircraft → {'states': k + 1, 'broadcasts': n} from its latest ack heard (nothing heard: 0)."""
    out = {}
    for aircraft in ids:
        acks = [h for h in heard if h.get("ack") == aircraft]
        last = max(acks, key=lambda h: h["step"], default=None)
        out[aircraft] = {"states": last["step"] + 1 if last else 0, "broadcasts": last["broadcasts_sent"] if last else 0}
    return out


def longest_tick_gap_s(heard: list[dict]) -> float:
    """The longest wall time between consecutive ticks heard: how long the lockstep stood still."""
    times = [h["wall_s"] for h in heard if "tick" in h]
    return max((b - a for a, b in zip(times, times[1:])), default=0.0)


if __name__ == "__main__":
    sys.exit(node_main("witness", None, add_witness_arguments, run))
