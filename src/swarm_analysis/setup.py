from setuptools import find_packages, setup

PACKAGE = "swarm_analysis"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Reading uavswarm recordings: metrics, report tables, run comparison, plots and the uavswarm command line",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["numpy", "mcap", "mcap-ros2-support", "matplotlib", "uav_sim_node", "planner", "dask", "distributed"],
    python_requires=">=3.10",
    zip_safe=True,
    entry_points={"console_scripts": ["uavswarm = swarm_analysis.cli:main"]},
)
