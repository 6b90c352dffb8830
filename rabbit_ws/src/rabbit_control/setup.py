from glob import glob

from setuptools import find_packages, setup

package_name = "rabbit_control"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={"rabbit_control": ["gaits/*.yaml", "view/layout.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/gaits", glob("rabbit_control/gaits/*.yaml")),
        ("share/" + package_name + "/studies", glob("rabbit_control/studies/*.yaml")),
        ("share/" + package_name + "/view", ["rabbit_control/view/layout.json"]),
        ("share/" + package_name + "/config", glob("config/*.params.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="RABBIT HZD maintainers",
    maintainer_email="maintainers@rabbit-hzd.org",
    description="RABBIT's walking-control graph and tools.",
    license="BSD-3-Clause",
    entry_points={
        "console_scripts": [
            "encoder_driver = rabbit_control.nodes.encoder_driver:main",
            "estimator = rabbit_control.nodes.estimator:main",
            "leg_commutation = rabbit_control.nodes.leg_commutation:main",
            "hzd_controller = rabbit_control.nodes.hzd_controller:main",
            "recorder = rabbit_control.nodes.recorder:main",
            "replayer = rabbit_control.nodes.replayer:main",
            "control_container = rabbit_control.nodes.container:main",
            "transport_relay = rabbit_control.graph.relay:main",
            "live_view = rabbit_control.nodes.live_view:main",
            "rabbit = rabbit_control.cli:main",
        ]
    },
)
