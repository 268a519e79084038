"""Angle helpers of the planner's tests. (The planner sits below uav_sim_node, whose frames module
has the same wrap: its tests may not depend on the simulator, which depends on the planner.)"""
import math


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [−π, π)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi
