"""Executables sit where `ros2 run` looks, and run from there."""
import os
import subprocess

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from rabbit_description.parameters import load_parameters
from rabbit_description.urdf import generate_urdf

EXECUTABLES = {
    "rabbit_description": ["generate_urdf"],
    "rabbit_sim_bridge": ["sim_bridge"],
    "rabbit_control": ["encoder_driver", "estimator", "leg_commutation", "hzd_controller", "recorder", "replayer",
                       "control_container", "rabbit"],
}


def ros2_run_path(package: str, executable: str) -> str:
    """ros2cli's rule: <prefix from the ament index>/lib/<package>/<executable>."""
    return os.path.join(get_package_prefix(package), "lib", package, executable)


@pytest.mark.parametrize("package, executable", [(p, e) for p, es in EXECUTABLES.items() for e in es])
def test_executable_is_installed_where_ros2_run_looks(package, executable):
    path = ros2_run_path(package, executable)
    assert os.path.isfile(path) and os.access(path, os.X_OK), path
    # ros2 run finds the package through its marker in the ament index, under the same prefix
    marker = os.path.join(get_package_prefix(package), "share", "ament_index", "resource_index", "packages", package)
    assert os.path.isfile(marker), marker
    assert os.path.isfile(os.path.join(get_package_share_directory(package), "package.xml"))


def test_ros2_run_resolves_and_runs_generate_urdf():
    out = subprocess.run([ros2_run_path("rabbit_description", "generate_urdf")], capture_output=True, text=True,
                         timeout=60, check=True).stdout
    assert out == generate_urdf(load_parameters())
    # The same through the `ros2 run` command on the PATH (real ros2cli, or the project's stand-in).
    out2 = subprocess.run(["ros2", "run", "rabbit_description", "generate_urdf"], capture_output=True, text=True,
                          timeout=60, check=True).stdout
    assert out2 == out
