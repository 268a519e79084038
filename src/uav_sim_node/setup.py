from setuptools import find_packages, setup

PACKAGE = "uav_sim_node"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Aircraft plants, the aircraft process, lockstep clock, MCAP recorder, replay and run statistics",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["data/*.yaml"]},  # data/zagi.yaml: Beard & McLain App. E, read by flying_wing.zagi_parameters
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["numpy", "pydantic>=2", "pyyaml", "mcap", "mcap-ros2-support", "formation_guidance", "event_comm", "collision_avoidance",
                      "planner", "foxglove-sdk"],
    python_requires=">=3.10",
    zip_safe=True,
    entry_points={"console_scripts": [
        "uavswarm-aircraft = uav_sim_node.nodes.aircraft:main",
        "uavswarm-clock = uav_sim_node.nodes.clock:main",
        "uavswarm-recorder = uav_sim_node.nodes.recorder:main",
        "uavswarm-planner = uav_sim_node.nodes.planner:main",
        "uavswarm-foxglove = uav_sim_node.nodes.foxglove_bridge:main",
    ]},
)
