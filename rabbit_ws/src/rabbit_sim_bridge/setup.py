from glob import glob

from setuptools import find_packages, setup

package_name = "rabbit_sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.params.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="RABBIT HZD maintainers",
    maintainer_email="maintainers@rabbit-hzd.org",
    description="Simulator bridge standing in for RABBIT and its dSPACE board.",
    license="BSD-3-Clause",
    entry_points={"console_scripts": ["sim_bridge = rabbit_sim_bridge.node:main"]},
)
