# uavswarm container image: the repository installed by the same step as `make`
# (scripts/install.sh: requirements.lock and the src/ packages, nothing listed here), with the
# aircraft process as entry point. Build from the repository root:
#
#   docker build -f docker/Dockerfile -t uavswarm .
#   docker run --rm uavswarm --scenario ros_ws/config/default.yaml --id uav1 --ros-args -p use_sim_time:=true
#
# The clock and the recorder are the same image with another module (see docker/compose.yaml).
FROM python:3.11-slim-bookworm
WORKDIR /opt/uavswarm
COPY requirements.lock ./
COPY scripts/install.sh scripts/
COPY src/ src/
COPY ros_ws/config/ ros_ws/config/
RUN scripts/install.sh /opt/uavswarm/.venv python3 && rm -rf /root/.cache/pip
# Between containers there is no shared memory: Fast DDS talks UDPv4 on the swarm network, and
# discovery reaches the subnet (the launcher's LOCALHOST default is for one host).
ENV ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET \
    FASTDDS_BUILTIN_TRANSPORTS=UDPv4 \
    PYTHONUNBUFFERED=1
ENTRYPOINT ["/opt/uavswarm/.venv/bin/python", "-m", "uav_sim_node.nodes.aircraft"]
