import numpy as np
import pytest

from flexarm.config import load_preset


@pytest.fixture
def table3():
    return load_preset("paper-table3")


@pytest.fixture
def table2():
    return load_preset("paper-table2")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
