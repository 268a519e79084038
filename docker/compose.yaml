# A lockstep swarm of the default scenario (4 aircraft) as containers on one network, each
# aircraft its own host, as in the namespace test (tests/test_multihost.py runs these very
# commands, one network namespace per service). From the repository root:
#
#   ROS_DOMAIN_ID=42 docker compose -f docker/compose.yaml up --build --abort-on-container-exit
#
# The recording lands in ./runs/compose/ on the host. For N aircraft, give uavK for K = 5..N a
# service like uav4's and pass `--aircraft N` to every service. The network is `internal`: the
# swarm's DDS traffic has no route off it.
x-swarm: &swarm
  image: uavswarm:latest
  build: {context: .., dockerfile: docker/Dockerfile}
  environment:
    ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-42}"
  networks: [swarm]
  init: true  # SIGTERM from `docker compose stop` reaches the process, which closes cleanly

services:
  recorder:
    <<: *swarm
    entrypoint: [/opt/uavswarm/.venv/bin/python, -m, uav_sim_node.nodes.recorder]
    command: [--scenario, ros_ws/config/default.yaml, --out, runs/compose]
    volumes: [../runs:/opt/uavswarm/runs]
  clock:
    <<: *swarm
    entrypoint: [/opt/uavswarm/.venv/bin/python, -m, uav_sim_node.nodes.clock]
    command: [--scenario, ros_ws/config/default.yaml]
  uav1:
    <<: *swarm
    hostname: uav1
    command: [--scenario, ros_ws/config/default.yaml, --id, uav1, --ros-args, -p, use_sim_time:=true]
  uav2:
    <<: *swarm
    hostname: uav2
    command: [--scenario, ros_ws/config/default.yaml, --id, uav2, --ros-args, -p, use_sim_time:=true]
  uav3:
    <<: *swarm
    hostname: uav3
    command: [--scenario, ros_ws/config/default.yaml, --id, uav3, --ros-args, -p, use_sim_time:=true]
  uav4:
    <<: *swarm
    hostname: uav4
    command: [--scenario, ros_ws/config/default.yaml, --id, uav4, --ros-args, -p, use_sim_time:=true]

networks:
  swarm:
    driver: bridge
    internal: true
