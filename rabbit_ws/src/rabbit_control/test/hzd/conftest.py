"""Shared fixtures of the HZD tests: the nominal model and the shipped 0.75 m/s gait."""
import pytest

from rabbit_description.model import RabbitModel
from rabbit_control.hzd.analysis import analyze_gait, geometry_of
from rabbit_control.hzd.gait import library_gait_path, load_gait


@pytest.fixture(scope="session")
def rabbit():
    return RabbitModel()


@pytest.fixture(scope="session")
def geometry(rabbit):
    return geometry_of(rabbit)


@pytest.fixture(scope="session")
def gait(rabbit):
    """The seed's gait (0.75 m/s, 0.39 m), verified against the model on loading."""
    return load_gait(library_gait_path("walk_0p75"), model=rabbit)


@pytest.fixture(scope="session")
def analysis(rabbit, gait):
    return analyze_gait(gait, rabbit, n_grid=64)
