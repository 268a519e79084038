"""A bystander of a lockstep run: hears the clock's ticks and every aircraft's acks, and writes
what it heard, with the wall time it heard it, as JSON lines.

    python tests/witness.py --scenario FILE --out FILE.jsonl [--ros-args -r __ns:=/fleet]

Line kinds: {"wall_s": ..., "tick": k} and {"wall_s": ..., "ack": "uavK", "step": k, "broadcasts_sent": n}.
An ack of step k says what its sender sent up to step k: k + 1 states and commands and
n broadcasts (`lockstep.py`); so the witness knows what was sent without the recorder's word,
and its tick times show when the lockstep stalled. It runs until SIGINT/SIGTERM (exit 0) or it has
heard every aircraft's ack of the last step and the end tick (k = K + 1; either alone is not
enough: DDS does not order messages of different writers, so the end tick may overtake an ack, and
the clock sends it only after the last acks), and takes no part in the protocol: the clock counts
only its own acknowledgers.
"""
from __future__ import annotations

import json
import sys
import time

from uav_sim_node import wire
from uav_sim_node.nodes.runtime import SWARM_QOS, Interrupted, node_main
from uav_sim_node.scenario import add_arguments
from uav_sim_node.topics import READY_STEP


def add_witness_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--out", required=True, help="JSON-lines file to write")


def run(session, args, scenario) -> int:
    heard: list[dict] = []
    final = scenario.final_step
    finished: set[str] = set()
    ended = []

    def on_tick(msg) -> None:
        heard.append({"wall_s": time.time(), "tick": int(msg.data[0])})
        if msg.data[0] > final:
            ended.append(True)

    def on_ack(aircraft: str, msg) -> None:
        if msg.data[0] == final:
            finished.add(aircraft)
        if msg.data[0] != READY_STEP:
            heard.append({"wall_s": time.time(), "ack": aircraft, "step": int(msg.data[0]), "broadcasts_sent": int(msg.data[1])})

    node = session.node
    subscriptions = [node.create_subscription(wire.UInt64MultiArray, "lockstep/tick", on_tick, SWARM_QOS)]
    subscriptions += [node.create_subscription(wire.UInt64MultiArray, f"{a}/ack", lambda m, a=a: on_ack(a, m), SWARM_QOS)
                      for a in scenario.ids]
    announced = []

    def done() -> bool:
        if not announced and all(sub.get_publisher_count() >= 1 for sub in subscriptions[1:]):
            announced.append(True)
            print("witnessing: every aircraft's acks matched", flush=True)  # the harness starts the clock after this
        return len(finished) == len(scenario.ids) and bool(ended)

    try:
        session.spin_until(done)
    except Interrupted:
        pass
    with open(args.out, "w") as out:
        out.writelines(json.dumps(h) + "\n" for h in heard)
    return 0


def read(path) -> list[dict]:
    with open(path) as f:
        return [json.loads(line) for line in f]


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
