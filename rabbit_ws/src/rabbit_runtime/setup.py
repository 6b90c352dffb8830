from glob import glob

from setuptools import find_packages, setup

package_name = "rabbit_runtime"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.xml")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="RABBIT HZD maintainers",
    maintainer_email="maintainers@rabbit-hzd.org",
    description="The runtime every RABBIT node shell shares.",
    license="BSD-3-Clause",
)
