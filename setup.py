import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "drillstring_monitor"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(
        include=["drillstring_sim", "drillstring_sim.*", "drillstring_observer", "drillstring_observer.*"]
    ),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        # everything a rig needs without the source tree: parameter files, scenarios, maps, the Foxglove layout
        # (drillstring_sim.io.share.share_file finds them here through ament_index_python)
        (f"share/{PACKAGE}/config", sorted(f for f in glob("config/*") if os.path.isfile(f))),
    ],
    # Every third-party distribution the installed code imports (test/test_dependencies.py scans the imports);
    # exact pins of these and of what they pull in: requirements.txt. rclpy and the message packages are the
    # "ros" extra, not install_requires: on a rig they come from the ROS 2 install (apt, rosdep: package.xml),
    # which pip cannot see, and pip would lay a second rclpy over the sourced one. Without ROS,
    # pip install "drillstring_monitor[ros]" takes them from PyPI's ros-jazzy-* wheels.
    install_requires=[
        "numpy",
        "scipy",
        "PyYAML",
        "matplotlib",
        "mcap",
        "rosbags",
        "pyarrow",
        "lxml",
        "lasio",
        "dask",
        "distributed",
        "tqdm",
        "lz4",
        "zstandard",
    ],
    extras_require={"ros": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces"]},
    zip_safe=True,
    maintainer="drillstring_monitor developers",
    maintainer_email="drillstring-monitor@example.com",
    description="Stick-slip monitoring of drill strings: simulator, PI observer, detector, recorder, log analysis.",
    license="Apache-2.0",
    python_requires=">=3.11",
    entry_points={
        "console_scripts": [
            "drillstring_sim = drillstring_sim.cli.entry:simulator",
            "drillstring_map = drillstring_sim.cli.entry:stickslip_map",
            "drillstring_analyze = drillstring_observer.cli.entry:analyze",
            "drillstring_observer = drillstring_observer.cli.entry:observer",
            "drillstring_record = drillstring_observer.cli.entry:record",
            "drillstring_replay = drillstring_observer.cli.entry:replay",
            "drillstring_monitor = drillstring_observer.cli.entry:monitor",
            "drillstring_calibrate = drillstring_observer.cli.entry:calibrate",
            "drillstring_fleet = drillstring_observer.cli.entry:fleet",
            "drillstring_import = drillstring_observer.cli.entry:importer",
        ],
    },
)
