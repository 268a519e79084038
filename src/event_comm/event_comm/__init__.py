"""Event-triggered communication (ROS-free core): trigger policies, the broadcast gate, the
receiving side's neighbour estimates, and the `communication:` section of a scenario."""
from .config import (POLICIES, Communication, CommunicationConfig, CompleteGraph, DynamicTriggerConfig, ExplicitGraph,
                     PeriodicTriggerConfig, RingGraph, StaticTriggerConfig, TriggerConfig)
from .estimators import ESTIMATORS, ConstantVelocity, Estimator, ReferenceOffset, ZeroOrderHold, estimator_named
from .gate import BroadcastGate, GateCounters
from .neighbours import NeighbourEstimate, NeighbourTable
from .reports import NO_CORRECTION, BroadcastReport, Correction, ReportRejected, validate_report
from .triggers import (DynamicTrigger, EventCondition, PeriodicTrigger, StaticTrigger, TriggerFunction, TriggerPolicy,
                       measurement_errors)

__all__ = ["POLICIES", "Communication", "CommunicationConfig", "CompleteGraph", "DynamicTriggerConfig", "ExplicitGraph",
           "PeriodicTriggerConfig", "RingGraph", "StaticTriggerConfig", "TriggerConfig",
           "ESTIMATORS", "ConstantVelocity", "Estimator", "ReferenceOffset", "ZeroOrderHold", "estimator_named",
           "BroadcastGate", "GateCounters", "NeighbourEstimate", "NeighbourTable", "BroadcastReport", "Correction", "NO_CORRECTION",
           "ReportRejected", "EventCondition",
           "validate_report", "DynamicTrigger", "PeriodicTrigger", "StaticTrigger", "TriggerFunction", "TriggerPolicy",
           "measurement_errors"]
