"""uav_sim_node: aircraft plants (ROS-free), the per-aircraft step both runners share, the
in-process runner, recordings and their statistics; `uav_sim_node.ros` and the process modules
(`aircraft`, `clock`, `recorder`) are the thin ROS 2 layer around them."""
