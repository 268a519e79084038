from setuptools import find_packages, setup

PACKAGE = "planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    description="Route planning: Dubins and Pythagorean-hodograph routes, obstacle re-planning, threat zones, route graph, deconfliction",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["numpy", "scipy", "networkx", "pydantic>=2"],
    extras_require={"map": ["matplotlib"], "test": ["pytest", "hypothesis", "ompl"]},
    python_requires=">=3.10",
    zip_safe=True,
)
