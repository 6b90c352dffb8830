"""rabbit_description is the robot only: none of its modules loads rclpy, and its package.xml
depends on nothing of ROS beyond what a description package needs."""
import subprocess
import sys
from pathlib import Path

PKG = Path(__file__).resolve().parents[1]


def test_no_module_of_rabbit_description_imports_rclpy():
    modules = sorted(p.stem for p in (PKG / "rabbit_description").glob("*.py") if p.stem != "__init__")
    assert {"model", "parameters", "dynamics", "urdf", "errors"} <= set(modules)
    code = ("import sys\n" + "".join(f"import rabbit_description.{m}\n" for m in modules)
            + "bad = [m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.')]\n"
            + "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr


def test_package_xml_has_no_ros_runtime_dependency():
    xml = (PKG / "package.xml").read_text()
    for dep in ("rclpy", "rcl_interfaces", "diagnostic_msgs", "std_msgs"):
        assert f"<exec_depend>{dep}</exec_depend>" not in xml, dep
