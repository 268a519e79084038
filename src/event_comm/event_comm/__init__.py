"""Event-triggered communication (ROS-free core): trigger policies, the broadcast gate, and the
receiving side's neighbour estimates."""
from .estimators import ESTIMATORS, ConstantVelocity, Estimator, ReferenceOffset, ZeroOrderHold, estimator_named
from .gate import BroadcastGate, GateCounters
from .neighbours import NeighbourEstimate, NeighbourTable
from .reports import BroadcastReport, ReportRejected, validate_report
from .triggers import DynamicTrigger, PeriodicTrigger, StaticTrigger, TriggerFunction, TriggerPolicy, measurement_errors

__all__ = ["ESTIMATORS", "ConstantVelocity", "Estimator", "ReferenceOffset", "ZeroOrderHold", "estimator_named",
           "BroadcastGate", "GateCounters", "NeighbourEstimate", "NeighbourTable", "BroadcastReport", "ReportRejected",
           "validate_report", "DynamicTrigger", "PeriodicTrigger", "StaticTrigger", "TriggerFunction", "TriggerPolicy",
           "measurement_errors"]
