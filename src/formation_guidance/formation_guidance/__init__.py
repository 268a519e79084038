"""Formation guidance: reference trajectories, the tracking laws that follow them, the graph they
run over, and the disturbance observers of paper 001 §3.1 (ROS-free)."""
from .graph import laplacian_plus_pinning, unreached_from_pinned
from .observer import (FiniteTimeDisturbanceObserver, FuzzyWaveletNetwork, NeuralNetworkObserver, ObserverGains,
                       RadialBasisNetwork)
from .references import FormationChangeReference, LineReference, OrbitReference, Reference, ReferenceSample
from .sliding_mode import NeighbourError, SlidingModeGains, SlidingModeTracker, consensus_errors
from .tracking import ReferenceTracker, TrackingGains, saturate_norm

__all__ = ["FiniteTimeDisturbanceObserver", "FormationChangeReference", "FuzzyWaveletNetwork", "LineReference",
           "NeighbourError", "NeuralNetworkObserver", "ObserverGains", "OrbitReference", "RadialBasisNetwork", "Reference",
           "ReferenceSample", "ReferenceTracker", "SlidingModeGains", "SlidingModeTracker", "TrackingGains",
           "consensus_errors", "laplacian_plus_pinning", "saturate_norm", "unreached_from_pinned"]
