from glob import glob

from setuptools import setup

PACKAGE = "drillstring_monitor"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=["drillstring_sim", "drillstring_observer"],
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
            "drillstring_sim = drillstring_sim.entry:simulator",
            "drillstring_analyze = drillstring_sim.entry:analyze",
            "drillstring_observer = drillstring_sim.entry:observer",
            "drillstring_record = drillstring_sim.entry:record",
            "drillstring_replay = drillstring_sim.entry:replay",
            "drillstring_monitor = drillstring_sim.entry:monitor",
        ],
    },
)
