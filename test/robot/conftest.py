import numpy as np
import pytest

from vistamp_ros.robot import load_robot


@pytest.fixture(scope="session")
def mobile():
    return load_robot("ur5_mobile")


@pytest.fixture(scope="session")
def fixed():
    return load_robot("ur5_fixed")


@pytest.fixture(params=["ur5_mobile", "ur5_fixed"], scope="session")
def robot(request):
    return load_robot(request.param)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
