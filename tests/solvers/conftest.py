"""Fixtures shared by the solver tests."""

import pytest

import robots
from robots.three_link import three_link_urdf

# The multi-start tests' move of ``arm``: its cubic start ends in a worse local optimum.
Q0_DEG, QF_DEG = (-45.0, -180.0, 90.0), (0.0, 135.0, 0.0)


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    """A 3-link arm in a vertical plane (gravity), loaded from a real URDF file."""
    path = tmp_path_factory.mktemp("arm") / "three_link.urdf"
    path.write_text(three_link_urdf())
    return robots.load(str(path))
