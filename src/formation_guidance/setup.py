from setuptools import find_packages, setup

PACKAGE = "formation_guidance"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Formation guidance: reference trajectories and tracking laws",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["numpy", "pydantic>=2", "collision_avoidance", "event_comm"],
    python_requires=">=3.10",
    zip_safe=True,
)
