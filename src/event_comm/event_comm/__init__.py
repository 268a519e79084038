"""Event-triggered communication (ROS-free core): trigger policies, the broadcast gate and the
receiving side's neighbour estimates."""
from .gate import BroadcastGate, GateCounters
from .neighbours import ESTIMATORS, NeighbourEstimate, NeighbourTable
from .reports import BroadcastReport, ReportRejected, validate_report
from .triggers import PeriodicTrigger, TriggerPolicy

__all__ = ["BroadcastGate", "GateCounters", "ESTIMATORS", "NeighbourEstimate", "NeighbourTable",
           "BroadcastReport", "ReportRejected", "validate_report", "PeriodicTrigger", "TriggerPolicy"]
