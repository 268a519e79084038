"""Formation guidance: reference trajectories, the tracking laws that follow them, and the
disturbance observers of paper 001 §3.1 (ROS-free)."""
from .observer import (FiniteTimeDisturbanceObserver, FuzzyWaveletNetwork, NeuralNetworkObserver, ObserverGains,
                       RadialBasisNetwork)
from .references import LineReference, OrbitReference, Reference, ReferenceSample
from .tracking import ReferenceTracker, TrackingGains, saturate_norm

__all__ = ["FiniteTimeDisturbanceObserver", "FuzzyWaveletNetwork", "NeuralNetworkObserver", "ObserverGains",
           "RadialBasisNetwork", "LineReference", "OrbitReference", "Reference", "ReferenceSample", "ReferenceTracker",
           "TrackingGains", "saturate_norm"]
