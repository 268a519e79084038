"""Collision avoidance (ROS-free): APFfCM (paper 000), the standard APF baseline and the APF-CBF
safety QP (paper 001 §3.2). The package exists so the workspace layout is complete; its
algorithms arrive with the paper-001 controller issue."""
