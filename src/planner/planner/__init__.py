"""Route planning (ROS-free): Dubins and Pythagorean-hodograph routes, obstacle re-planning,
threat zones and the route graph of paper 002. The package exists so the workspace layout is
complete; its algorithms arrive with the planner issue."""
