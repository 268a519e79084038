"""A writer that is not part of the run: publishes malformed and foreign broadcasts on a running
swarm's `/<sender>/broadcast` (one of every kind `uav_sim_node.wire.broadcast_rejection` knows,
`--copies` times each), then prints what it sent as JSON: reason → count.

    python tests/foreign_writer.py --sender uav1 --subscribers 3 --aircraft uav1,uav2,uav3,uav4 \
        [--copies 3] [--seen-by uav2,uav3]

It waits until `--subscribers` readers matched its writer (the sender's out-neighbours and the
recorder), so every message reaches them, and until they acknowledged everything. It also reads
every aircraft's acks and the clock's ticks, so a run launched with `--witnesses 1` starts only
once those writers have matched it; and it stays in the ROS graph until each aircraft of
`--seen-by` has published a timing diagnostics status counting it among the foreign writers
(`foreign_writers` ≥ 1): heard, not assumed from a linger time."""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from event_comm import BroadcastReport, Correction
from uav_sim_node import wire
from uav_sim_node.nodes.runtime import SWARM_QOS, configure_environment


def messages(sender: str) -> dict[str, wire.Odometry]:
    """Every kind of bad broadcast. A foreign writer knows no run token: all carry 0, so the
    well-formed one is rejected as foreign and the others by their first defect."""
    def odometry(position=(500.0, 0.0, 150.0), velocity=(0.0, 40.0, 0.0), t=0.0):
        report = BroadcastReport(sender, 1, t, np.array(position, float), np.array(velocity, float), Correction.none())
        return wire.broadcast_message(report)

    wrong_sender, nan, zero_q = odometry(), odometry(), odometry()
    wrong_sender.child_frame_id = "uav9/base_link"
    nan.pose.pose.position.y = float("nan")
    q = zero_q.pose.pose.orientation
    q.x = q.y = q.z = q.w = 0.0
    return {"sender_mismatch": wrong_sender, "non_finite": nan, "foreign": odometry(),
            "foreign_speed": odometry(velocity=(5000.0, 0.0, 0.0)), "foreign_position": odometry(position=(0.0, 9e6, 0.0)),
            "foreign_orientation": zero_q, "foreign_stamp": odometry(t=1e6)}


def timing_foreign_writers(msg) -> list[int]:
    """The `foreign_writers` of every timing status in a DiagnosticArray."""
    return [int(kv.value) for status in msg.status if status.name.endswith("/timing")
            for kv in status.values if kv.key == "foreign_writers"]


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sender", required=True)
    parser.add_argument("--subscribers", type=int, required=True)
    parser.add_argument("--aircraft", required=True, help="the run's roster, comma-separated: whose acks it reads")
    parser.add_argument("--copies", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=120.0)
    parser.add_argument("--seen-by", default="", help="aircraft (comma-separated) whose diagnostics must count it before it leaves")
    args = parser.parse_args()
    configure_environment()
    import rclpy
    from rclpy.duration import Duration
    from rclpy.experimental import EventsExecutor

    rclpy.init()
    node = rclpy.create_node("intruder")
    executor = EventsExecutor()
    executor.add_node(node)
    witnessed = [node.create_subscription(wire.UInt64MultiArray, topic, lambda _m: None, SWARM_QOS)
                 for topic in ["/lockstep/tick", *(f"/{a}/ack" for a in args.aircraft.split(","))]]
    unseen = set(filter(None, args.seen_by.split(",")))
    seen_by = [node.create_subscription(wire.DiagnosticArray, f"/{a}/diagnostics",
                                        lambda m, a=a: unseen.discard(a) if any(n >= 1 for n in timing_foreign_writers(m)) else None,
                                        SWARM_QOS) for a in sorted(unseen)]
    publisher = node.create_publisher(wire.Odometry, f"/{args.sender}/broadcast", SWARM_QOS)
    deadline = time.monotonic() + args.timeout

    def spin_until(done, what: str) -> bool:
        while not done():
            if time.monotonic() > deadline:
                print(f"waited {args.timeout:g} s for {what}", file=sys.stderr)
                return False
            executor.spin_once(timeout_sec=0.05)
        return True

    if not spin_until(lambda: publisher.get_subscription_count() >= args.subscribers,
                      f"{args.subscribers} readers of its writer (matched: {publisher.get_subscription_count()})"):
        return 1
    sent: dict[str, int] = {}
    for _ in range(args.copies):
        for kind, msg in messages(args.sender).items():
            publisher.publish(msg)
            sent[kind] = sent.get(kind, 0) + 1
    publisher.wait_for_all_acked(Duration(seconds=10.0))
    print(json.dumps(sent), flush=True)
    if not spin_until(lambda: not unseen, f"timing diagnostics counting it from {sorted(unseen)}"):
        return 1
    del witnessed, seen_by
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
