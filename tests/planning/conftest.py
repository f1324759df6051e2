import pytest

from flexarm.config import load_preset


@pytest.fixture(scope="session")
def table3():
    return load_preset("paper-table3")
