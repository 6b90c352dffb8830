"""Every node's example params file (installed under share/<package>/config/) is what its setting()
declarations say, and builds that node's configuration as a params file would."""
from pathlib import Path

import yaml

from rabbit_control.nodes.specs import example_path, example_specs
from rabbit_runtime.settings import example_params_yaml

SRC = Path(__file__).resolve().parents[2]   # rabbit_ws/src


def test_each_example_equals_the_generator_output():
    for node, (package, spec) in example_specs().items():
        path = example_path(SRC, package, node)
        assert path.is_file(), f"{path} missing: python -m rabbit_control.nodes.specs rabbit_ws/src"
        assert path.read_text() == example_params_yaml(spec), \
            f"{path} is stale: python -m rabbit_control.nodes.specs rabbit_ws/src"


def test_each_example_is_a_valid_params_file_of_its_node():
    for node, (package, spec) in example_specs().items():
        doc = yaml.safe_load(example_path(SRC, package, node).read_text())
        assert list(doc) == [node] and list(doc[node]) == ["ros__parameters"]
        values = doc[node]["ros__parameters"]
        built = spec.build(values)
        declared = {fs.name for fs in spec.fields()}
        assert set(values) <= declared
        assert len(built) == len(spec.configs)


def test_examples_are_installed_where_ros_tools_look():
    from ament_index_python.packages import get_package_share_directory
    for node, (package, _) in example_specs().items():
        assert (Path(get_package_share_directory(package)) / "config" / f"{node}.params.yaml").is_file(), node
