"""The sqp's row Jacobians in per-joint form give the dense Jacobian's products and rows."""

import numpy as np
import pytest

import robots
from planner import Problem
from planner.nlp.assembly import problem_constraints
from planner.nlp.coordinates import Whitening
from planner.nlp.program import NLP
from planner.solvers.row_blocks import JointRows, QuantityRows
from planner.solvers.sqp import scaled_rows

UR5_Q0, UR5_QF = [0.0, -1.2, 1.0, -1.4, -1.5, 0.0], [0.6, -1.0, 0.8, -1.2, -1.3, 0.3]


@pytest.fixture(scope="module")
def ur5():
    return robots.load("ur5")


def dense_rows(nlp: NLP, constraints: list, W: Whitening, u: np.ndarray) -> np.ndarray:
    """Every constraint's margin Jacobian in u, each column divided by its scale, stacked."""
    smp = nlp.evaluate(W.x(u), grid="constraints", columns=W.Wz)
    blocks = [
        (c.jacobian(smp).reshape(-1, c.columns, nlp.nx) / c.column_scale()[None, :, None]).reshape(-1, nlp.nx)
        for c in constraints
    ]
    return np.vstack(blocks)


@pytest.mark.parametrize(
    ("free_time", "forms"),
    [(False, ["JointRows"] * 4 + ["QuantityRows"]), (True, ["QuantityRows"] * 5)],
)
def test_per_joint_rows_match_the_dense_jacobian(ur5, free_time, forms):
    # URDF position, velocity and torque limits, a jerk limit and the state box (whose first and
    # last samples are fixed, so left out of the rows), on the samples plus two added points.
    problem = Problem(
        ur5, UR5_Q0, UR5_QF, tf=2.0, state_box=True, jerk_limits=[50.0] * 6,
        tf_range=(1.0, 3.0) if free_time else None,
    )  # fmt: skip
    nlp = NLP(problem).with_extra_points(np.array([0.0137, 0.5123]))
    constraints = problem_constraints(problem)
    W = Whitening.of(nlp)
    u = W.u(nlp.initial_guess() + 0.01 * np.linspace(-1.0, 1.0, nlp.nx))
    g, J = scaled_rows(nlp, constraints, W)(u, True)
    assert [type(b).__name__ for b in J.blocks] == forms
    dense = dense_rows(nlp, constraints, W, u)
    assert J.shape == dense.shape == (g.size, nlp.nx)
    d = np.random.default_rng(0).standard_normal(nlp.nx)
    # The same sums of the same products, in another order: rounding only.
    np.testing.assert_allclose(J @ d, dense @ d, rtol=0, atol=1e-13 * np.abs(dense @ d).max())
    rows = np.random.default_rng(1).choice(g.size, 200, replace=False)
    np.testing.assert_allclose(J[rows], dense[rows], rtol=0, atol=1e-13 * np.abs(dense).max())


def test_joint_rows_place_each_column_on_its_joint():
    D = np.arange(6.0).reshape(3, 2)  # 3 points, 2 variables per joint
    rows = JointRows(D, joints=np.array([2, 0]), coef=np.array([1.0, -0.5]), nx=7)  # 3 joints + 1
    expected = np.zeros((6, 7))
    for p in range(3):
        expected[2 * p, 4:6] = D[p]
        expected[2 * p + 1, 0:2] = -0.5 * D[p]
    np.testing.assert_array_equal(rows[np.arange(6)], expected)
    d = np.arange(7.0) - 3.0
    np.testing.assert_allclose(rows @ d, expected @ d, rtol=1e-15)


def test_quantity_rows_pick_one_joint_per_column():
    dQ = np.random.default_rng(2).standard_normal((4, 3, 5))  # 4 points, 3 joints, 5 variables
    rows = QuantityRows(dQ, joints=np.array([1, 1, 2]), coef=np.array([2.0, -2.0, 0.25]))
    expected = np.concatenate([dQ[p, [1, 1, 2]] * np.array([2.0, -2.0, 0.25])[:, None] for p in range(4)])
    np.testing.assert_array_equal(rows[np.arange(12)], expected)
    d = np.linspace(-1.0, 1.0, 5)
    np.testing.assert_allclose(rows @ d, expected @ d, rtol=1e-14, atol=1e-15)
