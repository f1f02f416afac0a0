import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def problems():
    return ROOT / "problems"


@pytest.fixture(scope="session")
def results():
    """The committed results/<name>.json: written by `psc batch problems --out results`."""
    return ROOT / "results"
