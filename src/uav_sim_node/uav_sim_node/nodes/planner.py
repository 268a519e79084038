"""The route planner, node `planner` in the swarm's namespace: plans the scenario's routes once
at the start (paper 002, `planner.plan_scenario` through `Scenario.plan`) and publishes each
aircraft's flown route on `uavK/reference` (nav_msgs/Path) and the obstacles, threat zones and
zone clusters on `planner/markers` (visualization_msgs/MarkerArray), both latched
(`LATCHED_QOS`: transient local), so an aircraft or recorder that joins later still gets them.

    uavswarm-planner --scenario FILE [--aircraft N] [--duration S] [--ros-args -r __ns:=/fleet ...]

The aircraft fly what arrives here (they never plan), and each holds back its readiness until
its route has arrived, so no lockstep tick and no real-time start comes before every aircraft
has its route. The node serves its routes for the whole run: once every aircraft and the
recorder matched and acknowledged them, it waits until they have all left (the run is over),
then exits 0. Exit status: 1 if its readers do not appear within the discovery timeout, 2 on an
invalid scenario or one without planned routes or with no route for some aircraft, 130 when
interrupted.
"""
from __future__ import annotations


from .. import wire
from ..scenario import ScenarioError, add_arguments
from .runtime import EXIT_INVALID, LATCHED_QOS, NodeSession, exit_process, flush, matched, node_main

READERS_PER_ROUTE = 2
"""The aircraft that flies it and the recorder."""


class PlannerNode:
    def __init__(self, session: NodeSession, scenario):
        self.session, self.scenario = session, scenario
        node = session.node
        plan = scenario.plan
        self.routes = {node.create_publisher(wire.Path, f"{aircraft_id}/reference", LATCHED_QOS): msg
                       for aircraft_id, msg in wire.reference_messages(plan).items()}
        self.markers = node.create_publisher(wire.MarkerArray, "planner/markers", LATCHED_QOS)
        self.marker_message = wire.plan_markers(plan)
        for aircraft in plan.aircraft:
            session.logger.info(f"{aircraft.task.aircraft_id}: {aircraft.flown.length_m:.1f} m route (rank {aircraft.flown_rank} of "
                                f"{len(aircraft.ranked)}, suppression probability {aircraft.flown.suppression_probability:.3f}, "
                                f"deconfliction: {aircraft.resolution})")

    def readers(self) -> dict:
        return {**{publisher: READERS_PER_ROUTE for publisher in self.routes}, self.markers: 1}

    def run(self, discovery_timeout_s: float) -> None:
        """Publish, serve until every reader has come and gone."""
        for publisher, msg in self.routes.items():
            publisher.publish(msg)
        self.markers.publish(self.marker_message)
        readers = self.readers()
        if not self.session.spin_until(lambda: matched(readers, {}), discovery_timeout_s):
            counts = {p.topic_name: p.get_subscription_count() for p in readers}
            raise TimeoutError(f"planner: readers not discovered within {discovery_timeout_s} s (matched: {counts})")
        flush(readers)
        self.session.logger.info(f"routes delivered to {len(self.routes)} aircraft and the recorder")
        self.session.spin_until(lambda: all(p.get_subscription_count() == 0 for p in readers))


def add_planner_arguments(parser) -> None:
    add_arguments(parser, required=False)
    parser.add_argument("--discovery-timeout", type=float, default=60.0, help="parameter discovery_timeout_s (s)")


def run(session: NodeSession, args, scenario) -> int:
    timeout_s = session.parameter("discovery_timeout_s", float(args.discovery_timeout))
    try:
        if not scenario.flies_routes:
            raise ScenarioError("formation.type", scenario.formation.type, "planned_routes (the scenario plans no routes)")
        node = PlannerNode(session, scenario)
    except ScenarioError as err:
        session.logger.error(f"invalid input: {err}")
        return EXIT_INVALID
    node.run(timeout_s)
    return 0


def main(argv=None) -> int:
    return node_main("planner", argv, add_planner_arguments, run)


if __name__ == "__main__":
    exit_process(main())
