"""ament_python package hopper_planner (colcon build; pip install for a virtual environment)."""
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "hopper_planner"


def tree(folder: str) -> list[tuple[str, list[str]]]:
    """data_files entries installing `folder` under share/hopper_planner, keeping sub-folders."""
    out = []
    for directory in sorted({p.parent for p in Path(folder).rglob("*") if p.is_file()}):
        files = sorted(str(p) for p in directory.iterdir() if p.is_file())
        out.append((f"share/{PACKAGE}/{directory}", files))
    return out


setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        *tree("config"),
        *tree("msg_docs"),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="hopper_planner developers",
    maintainer_email="hopper-planner@example.com",
    description="Dynamic maneuver planner for a 3D one-leg hopper (discrete variational "
                "mechanics NLP, CasADi + IPOPT) with ROS 2 nodes",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "planner_node = hopper_planner.ros.planner_node:main",
            "simulator_node = hopper_planner.ros.simulator_node:main",
            "hopper-plan = hopper_planner.cli:plan_main",
            "hopper-validate = hopper_planner.cli:validate_main",
            "hopper-demo = hopper_planner.ros.demo:main",
        ],
    },
)
