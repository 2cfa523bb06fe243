"""Package definition of tifs_vss (ament_python).

`ros2 run tifs_vss <node>` runs `<prefix>/lib/tifs_vss/<node>`; setup.cfg puts the console scripts there
under colcon. The bootstrap (scripts/bootstrap.sh) does the same for the development venv.
"""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "tifs_vss"

# One executable per node of the VSS graph (report Section II.3 and Fig. 6.1), named as users type them.
NODES = {
    "feel_system": "tifs_vss.nodes.feel_system:main",
    "model_computer": "tifs_vss.nodes.model_computer:main",
    "model_following": "tifs_vss.nodes.model_following:main",
    "gust_estimator": "tifs_vss.nodes.gust_estimator:main",
    "servo_emulator": "tifs_vss.nodes.servo_emulator:main",
    "safety_trip": "tifs_vss.nodes.safety_trip:main",
    "airframe": "tifs_vss.nodes.airframe:main",
    "pilot_source": "tifs_vss.nodes.pilot_source:main",
    # Zenoh links (docs/zenoh.md): the VSS side of the remote servo box, and the ground telemetry downlink
    "zenoh_servo_bridge": "tifs_vss.nodes.zenoh_servo_bridge:main",
    "telemetry_downlink": "tifs_vss.nodes.telemetry_downlink:main",
    # several nodes in one process on one executor (composition; config/rig.yaml layouts)
    "vss_container": "tifs_vss.nodes.container:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, f"{PACKAGE}.*"]),
    package_data={
        PACKAGE: ["py.typed"],
        f"{PACKAGE}.stations.cockpit": ["static/*"],
        f"{PACKAGE}.io": ["fastdds_profile.xml"],
    },
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/models", glob("config/models/*.yaml")),
        (f"share/{PACKAGE}/config/conditions", glob("config/conditions/*.yaml")),
        (f"share/{PACKAGE}/config/gains", glob("config/gains/*.yaml")),
        (f"share/{PACKAGE}/config/scenarios", glob("config/scenarios/*.yaml")),
        (f"share/{PACKAGE}/config/zenoh", glob("config/zenoh/*.json5")),
        (f"share/{PACKAGE}/launch", glob("launch/*.py")),
        # the message definitions the core reads without ROS (core/contract/msgdef.py), for `pip install .`
        ("share/tifs_msgs/msg", glob("tifs_msgs/msg/*.msg")),
        ("share/tifs_msgs/srv", glob("tifs_msgs/srv/*.srv")),
    ],
    python_requires=">=3.11,<3.12",
    # what `tifs` and the nodes import (ROS 2 itself comes from requirements-ros.txt or the distribution);
    # exact pins for the development venv are in requirements.txt
    install_requires=[
        "numpy",
        "scipy",
        "PyYAML",
        "matplotlib",
        "mcap",
        "mcap-ros2-support",
        "eclipse-zenoh",
        "cryptography",
        "tqdm",
        "argcomplete",
    ],
    extras_require={
        # the live views: the evaluation cockpit's server and the Foxglove WebSocket server
        "live": ["aiohttp", "foxglove-sdk"],
        # optional inputs and outputs: a joystick as the pilot, zstd-compressed bags
        "joystick": ["pygame"],
        "zstd": ["zstandard"],
        # Monte Carlo campaigns on Dask (tifs campaign, tifs sim --ensemble --workers)
        "campaign": ["dask", "distributed"],
    },
    zip_safe=False,
    maintainer="TIFS VSS maintainers",
    maintainer_email="maintainers@tifs-vss.example.org",
    description="TIFS variable-stability system on ROS 2 (AFFDL-TR-72-39).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [f"{name} = {target}" for name, target in NODES.items()] + ["tifs = tifs_vss.cli:main"],
    },
)
