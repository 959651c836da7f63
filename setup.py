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
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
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
