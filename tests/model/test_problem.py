"""Problem validation: bad input raises at once with a message naming the value."""

import numpy as np
import pytest

import robots
from planner import InvalidInputError, Problem


@pytest.fixture(scope="module")
def two_link():
    return robots.load("two-link")


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(q0=[0.0]), "q0 has 1 values; robot has 2 planned joints"),
        (dict(qf=[0.0, np.nan]), "qf must be finite"),
        (dict(tf=0.0), "tf must be a finite number of seconds > 0"),
        (dict(tf=-1.0), "tf must be"),
        (dict(tf=np.inf), "tf must be"),
        (dict(terms=-1), "terms .K. must be >= 0"),
        (dict(terms=1.5), "whole number"),
        (dict(samples=10), "odd whole number"),
        (dict(tf_range=(0.0, 2.0)), "lower bound must be a finite number of seconds > 0"),
        (dict(tf_range=(2.0, 1.0)), "upper bound must be >= lower bound"),
        (dict(tf=3.0, tf_range=(1.0, 2.0)), "outside tf_range"),
        (dict(weights=[1.0, -1.0]), "weights must be >= 0"),
        (dict(accel_weight=-1.0), "accel_weight"),
    ],
)
def test_bad_values(two_link, kwargs, pattern):
    args = dict(q0=[0.0, 0.5], qf=[1.0, 1.0]) | kwargs
    with pytest.raises(InvalidInputError, match=pattern):
        Problem(two_link, **args)


def test_outside_joint_limits():
    ur5 = robots.load("ur5")
    with pytest.raises(InvalidInputError, match=r"qf\[2\] = 4 for joint 'elbow_joint' is outside"):
        Problem(ur5, np.zeros(6), [0, 0, 4, 0, 0, 0])
    Problem(ur5, np.zeros(6), [0, 0, 4, 0, 0, 0], position_limits=False)  # opting out is allowed


def test_defaults(two_link):
    p = Problem(two_link, [0, 0], [1, 1])
    assert p.tf == 1.0 and not p.free_time and p.terms == 2 and p.samples == 101
    np.testing.assert_array_equal(p.qd0, 0)
    p = Problem(two_link, [0, 0], [1, 1], tf_range=(0.5, 2.0))
    assert p.free_time and p.tf == 2.0
