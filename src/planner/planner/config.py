"""The `planner:` section of a scenario, and the planning problem built from it.

    planner:
      area: {x_min_m, x_max_m, y_min_m, y_max_m, cell_m}        the zone grid (ENU, m)
      safety_radius_m: 30.0          r_s of eq. 21: what the flight keeps from every obstacle
      following_margin_m: 1.5        kept on top of r_s and of the zones by the routes, for the
                                     path follower's cross-track error (the loader checks it
                                     against the follower's bound)
      separation_m: 100.0            aircraft apart at equal times (eq. 23)
      routes_per_aircraft: 3         k ranked routes per aircraft
      obstacles:  [{type: cylinder, center_m: [x, y], radius_m} | {type: polygon, vertices_m: [[x, y], ...]}]
      air_defence: [{name, center_m: [x, y], radius_m}]                           never entered
      ew_zones:   [{name, center_m: [x, y], radius_m, suppression_probability, model: per_entry | per_km}]
      aircraft:
        uav1: {start: {position_m: [x, y], yaw_deg}, goal: {...}, airspeed_mps, max_bank_deg, altitude_m}

Poses are the planner's own (its public API's): ENU position and yaw in degrees counter-clockwise
from east (`yaw_deg`), not the course from north of `aircraft[].initial`. Each aircraft flies at
its own altitude (the routes are planar, eq. 22); its turn radius is R = V²/(g tan φ_max).
Aircraft are planned in roster order: each keeps clear of those before it (deconfliction).
Validators raise `name = value: expected ...`; the scenario loader prefixes the section's path.
"""
from __future__ import annotations

import math
import re
from typing import Annotated, Literal, Optional, Union

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator, model_validator

from .deconfliction import DeconflictionSettings
from .dubins import turn_radius_m
from .obstacles import Cylinder, Polygon
from .planning import ALTERNATIVES, SMOOTHINGS, AircraftTask, PlannerSettings, PlanningProblem
from .threats import EW_MODELS, AirDefenceZone, EWZone
from .zone_graph import ClusterSettings, FlightArea


class Config(BaseModel):
    """A scenario-file section: numbers are numbers (no strings, no booleans), finite, and no key
    is unknown."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


Point2 = Annotated[tuple[float, float], Strict(False)]
AIRCRAFT_ID = re.compile(r"^uav[1-9][0-9]*$")


class AreaConfig(Config):
    """The flight area, cut into square cells: the zones and the nodes of the route graph."""

    x_min_m: float = Field(description="west edge (ENU x, m)")
    x_max_m: float = Field(description="east edge, > x_min_m (m)")
    y_min_m: float = Field(description="south edge (ENU y, m)")
    y_max_m: float = Field(description="north edge, > y_min_m (m)")
    cell_m: float = Field(gt=0.0, description="side of a zone cell (m)")

    @model_validator(mode="after")
    def _ordered(self):
        for low, high in (("x_min_m", "x_max_m"), ("y_min_m", "y_max_m")):
            if not getattr(self, high) > getattr(self, low):
                raise ValueError(f"{high} = {getattr(self, high)}: expected a number > {low} = {getattr(self, low)}")
        return self

    def build(self) -> FlightArea:
        return FlightArea(self.x_min_m, self.x_max_m, self.y_min_m, self.y_max_m, self.cell_m)

    def holds(self, point) -> bool:
        return self.x_min_m <= point[0] <= self.x_max_m and self.y_min_m <= point[1] <= self.y_max_m


class CylinderConfig(Config):
    """A vertical cylinder (a disc footprint, unbounded in height): the aircraft fly around it."""

    type: Literal["cylinder"]
    center_m: Point2 = Field(description="centre of the footprint (ENU x, y; m)")
    radius_m: float = Field(gt=0.0, description="radius of the footprint (m)")

    def build(self) -> Cylinder:
        return Cylinder(self.center_m, self.radius_m)


class PolygonConfig(Config):
    """A vertical prism over a simple polygon (paper 002: "polygons, the areas and coordinates of
    which are known")."""

    type: Literal["polygon"]
    vertices_m: list[Point2] = Field(min_length=3, description="vertices in either winding (ENU x, y; m)")

    @field_validator("vertices_m")
    @classmethod
    def _has_area(cls, vertices):
        if Polygon.signed_area(np.asarray(vertices, dtype=float)) == 0.0:
            raise ValueError("expected a polygon of non-zero area (not all vertices on one line)")
        return vertices

    def build(self) -> Polygon:
        return Polygon(tuple(self.vertices_m))


ObstacleConfig = Annotated[Union[CylinderConfig, PolygonConfig], Field(discriminator="type")]


class AirDefenceConfig(Config):
    """An air-defence zone: a disc no route enters ("completely excluded from consideration")."""

    name: str = Field("", description="label on the map")
    center_m: Point2 = Field(description="centre (ENU x, y; m)")
    radius_m: float = Field(gt=0.0, description="reach of the system (m)")

    def build(self) -> AirDefenceZone:
        return AirDefenceZone(self.center_m, self.radius_m, self.name)


class EWZoneConfig(Config):
    """An electronic-warfare zone: a disc where the control link is suppressed with a probability."""

    name: str = Field("", description="label on the map")
    center_m: Point2 = Field(description="centre (ENU x, y; m)")
    radius_m: float = Field(gt=0.0, description="reach of the jammer (m)")
    suppression_probability: float = Field(ge=0.0, lt=1.0, description="p: once per entry (per_entry) or per km flown inside (per_km)")
    model: Literal["per_entry", "per_km"] = Field("per_entry", description=f"how p accrues: one of {', '.join(EW_MODELS)}")

    def build(self) -> EWZone:
        return EWZone(self.center_m, self.radius_m, self.suppression_probability, self.model, self.name)


class PoseConfig(Config):
    position_m: Point2 = Field(description="horizontal position (ENU x, y; m); the altitude is the aircraft's altitude_m")
    yaw_deg: float = Field(description="ENU yaw, counter-clockwise from east (deg): the planner's convention, not a course")

    @property
    def pose(self) -> tuple[float, float, float]:
        return (self.position_m[0], self.position_m[1], math.radians(self.yaw_deg))


class TaskConfig(Config):
    """One aircraft's task: from `start` to `goal` at its airspeed, banking no more than max_bank_deg."""

    start: PoseConfig = Field(description="where the route begins: the aircraft's initial pose unless aircraft[].initial says otherwise")
    goal: PoseConfig = Field(description="where the route ends")
    airspeed_mps: float = Field(gt=0.0, description="V: the route is timed and flown at it (m/s)")
    max_bank_deg: float = Field(gt=0.0, lt=90.0, description="φ_max: the turn radius is R = V²/(g tan φ_max) (deg)")
    altitude_m: float = Field(description="the altitude the aircraft flies its planar route at (ENU z, m)")

    @property
    def turn_radius_m(self) -> float:
        return turn_radius_m(self.airspeed_mps, math.radians(self.max_bank_deg))

    def build(self, aircraft_id: str) -> AircraftTask:
        return AircraftTask(aircraft_id, self.start.pose, self.goal.pose, self.airspeed_mps, self.turn_radius_m, self.altitude_m)


class ClusteringConfig(Config):
    """Hierarchical clustering of the zone cells by threat (Lance-Williams, scipy linkage)."""

    method: Literal["single", "complete"] = Field("complete", description="linkage: single or complete (their merge heights do not depend on cluster sizes)")
    distance_threshold: float = Field(0.1, gt=0.0, lt=1.0, description="cophenetic distance the tree is cut at (signature units)")
    impaired_per_km: float = Field(0.05, gt=0.0, lt=1.0, description="EW suppression per km from which a cluster is 'impaired control'")

    def build(self) -> ClusterSettings:
        return ClusterSettings(self.method, self.distance_threshold, self.impaired_per_km)


class DeconflictionConfig(Config):
    """How a route that comes too close to an earlier aircraft's is re-planned (eq. 23)."""

    delay_step_s: float = Field(2.0, gt=0.0, description="departure delays are tried in steps of this (s)")
    max_delay_s: float = Field(120.0, gt=0.0, description="the longest departure delay tried (s)")
    resolution_m: float = Field(1.0, gt=0.0, description="relative motion between separation samples (m)")
    delays: bool = Field(True, description="whether a departure delay may resolve a conflict (false: only an intermediate "
                                           "point, as for aircraft airborne from the start)")

    def build(self) -> DeconflictionSettings:
        return DeconflictionSettings(self.delay_step_s, self.max_delay_s, self.resolution_m, delays=self.delays)


class PlannerConfig(Config):
    """Paper 002's planner for the scenario's aircraft: see the module docstring."""

    area: AreaConfig = Field(description="the flight area and its zone grid")
    safety_radius_m: float = Field(ge=0.0, description="r_s of eq. 21: the clearance the flight keeps from every obstacle (m)")
    following_margin_m: float = Field(0.0, ge=0.0, description="added to r_s and to zone_margin_m by the routes, for the path "
                                                               "follower's cross-track error (m)")
    zone_margin_m: float = Field(0.0, ge=0.0, description="the clearance the flight keeps from air-defence zones (m; 0: never inside)")
    separation_m: float = Field(gt=0.0, description="the distance aircraft keep at equal times along their routes (m, eq. 23)")
    routes_per_aircraft: int = Field(3, ge=1, description="k: ranked routes found per aircraft")
    candidate_paths: int = Field(12, ge=1, description="the most graph paths drawn to find them")
    length_weight_per_m: float = Field(1e-6, ge=0.0, description="tie-break weight per metre on graph edges (per m)")
    smoothing: Literal["dubins", "ph"] = Field("dubins", description=f"legs: one of {', '.join(SMOOTHINGS)}")
    alternatives: Literal["corridors", "yen"] = Field("corridors", description=f"candidate cell paths: one of {', '.join(ALTERNATIVES)}")
    clustering: ClusteringConfig = Field(ClusteringConfig(), description="zone clustering")
    deconfliction: DeconflictionConfig = Field(DeconflictionConfig(), description="multi-aircraft deconfliction")
    obstacles: list[ObstacleConfig] = Field([], description="obstacles (vertical prisms) the routes clear by safety_radius_m")
    air_defence: list[AirDefenceConfig] = Field([], description="air-defence zones no route enters")
    ew_zones: list[EWZoneConfig] = Field([], description="electronic-warfare zones, scored by suppression probability")
    aircraft: dict[str, TaskConfig] = Field(min_length=1, description="per aircraft id, its start, goal, airspeed, bank limit and altitude")

    @model_validator(mode="after")
    def _tasks_inside_the_area(self):
        if not self.routes_per_aircraft <= self.candidate_paths:
            raise ValueError(f"routes_per_aircraft = {self.routes_per_aircraft}: expected at most candidate_paths = {self.candidate_paths}")
        area = self.area
        for aircraft_id, task in self.aircraft.items():
            if not AIRCRAFT_ID.match(aircraft_id):
                raise ValueError(f"aircraft.{aircraft_id} = {aircraft_id!r}: expected a task under an aircraft id uavK")
            for end in ("start", "goal"):
                position = getattr(task, end).position_m
                if not area.holds(position):
                    raise ValueError(f"aircraft.{aircraft_id}.{end}.position_m = {list(position)}: expected a point inside the area "
                                     f"[{area.x_min_m:g}, {area.x_max_m:g}] × [{area.y_min_m:g}, {area.y_max_m:g}] m")
        return self

    def settings(self) -> PlannerSettings:
        """The routes keep r_s + following margin from obstacles and the zone margin + following
        margin from air-defence zones."""
        return PlannerSettings(self.safety_radius_m + self.following_margin_m, self.separation_m,
                               self.zone_margin_m + self.following_margin_m, self.routes_per_aircraft, self.candidate_paths,
                               self.length_weight_per_m, self.smoothing, self.alternatives, self.clustering.build(),
                               deconfliction=self.deconfliction.build())

    def problem(self, aircraft_ids) -> PlanningProblem:
        """The planning problem for the aircraft `aircraft_ids` (the roster, in priority order)."""
        tasks = tuple(self.aircraft[a].build(a) for a in aircraft_ids)
        return PlanningProblem(tasks, self.area.build(), self.settings(), tuple(o.build() for o in self.obstacles),
                               tuple(z.build() for z in self.air_defence), tuple(z.build() for z in self.ew_zones))

    def task(self, aircraft_id: str) -> Optional[TaskConfig]:
        return self.aircraft.get(aircraft_id)
