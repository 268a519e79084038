"""Formation guidance: reference trajectories and the tracking laws that follow them (ROS-free)."""
from .references import LineReference, OrbitReference, Reference, ReferenceSample
from .tracking import ReferenceTracker, TrackingGains, saturate_norm

__all__ = ["LineReference", "OrbitReference", "Reference", "ReferenceSample", "ReferenceTracker", "TrackingGains", "saturate_norm"]
