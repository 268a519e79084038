"""A writer that is not part of the run: publishes malformed and foreign broadcasts on a running
swarm's `/<sender>/broadcast` (one of every kind `uav_sim_node.wire.broadcast_rejection` knows,
`--copies` times each), then prints what it sent as JSON: reason → count.

    python tests/foreign_writer.py --sender uav1 --subscribers 3 [--copies 3] [--linger S]

It waits until `--subscribers` readers matched its writer (the sender's out-neighbours and the
recorder), so every message reaches them, and until they acknowledged everything."""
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


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sender", required=True)
    parser.add_argument("--subscribers", type=int, required=True)
    parser.add_argument("--copies", type=int, default=3)
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--linger", type=float, default=0.0, help="stay this long after sending (s), visible in the ROS graph")
    args = parser.parse_args()
    configure_environment()
    import rclpy
    from rclpy.duration import Duration
    from rclpy.experimental import EventsExecutor

    rclpy.init()
    node = rclpy.create_node("intruder")
    executor = EventsExecutor()
    executor.add_node(node)
    publisher = node.create_publisher(wire.Odometry, f"/{args.sender}/broadcast", SWARM_QOS)
    deadline = time.monotonic() + args.timeout
    while publisher.get_subscription_count() < args.subscribers:
        if time.monotonic() > deadline:
            print(f"only {publisher.get_subscription_count()} readers matched", file=sys.stderr)
            return 1
        executor.spin_once(timeout_sec=0.05)
    sent: dict[str, int] = {}
    for _ in range(args.copies):
        for kind, msg in messages(args.sender).items():
            publisher.publish(msg)
            sent[kind] = sent.get(kind, 0) + 1
    publisher.wait_for_all_acked(Duration(seconds=10.0))
    print(json.dumps(sent), flush=True)
    end = time.monotonic() + args.linger
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
