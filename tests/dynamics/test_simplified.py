"""Simplified inverse dynamics: each neglected part against the paper's eqs. (15)-(16)."""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner.dynamics.simplified import EFFECTS, SimplifiedDynamics, describe, parse_neglect
from planner.exceptions import InvalidInputError

# Paper, Figure 1: M1 = M2 = 1 kg, I1 = I2 = 0.1 kg m^2, D1 = D2 = 1 m, d1 = d2 = 0.5 m.
M1 = M2 = 1.0
I1 = I2 = 0.1
D1 = 1.0
# Pinocchio and the closed forms agree to rounding (~1e-15 N m for torques of ~10 N m);
# 1e-9 leaves room for any summation order yet catches any wrong term (>= 1e-3 here).
TOL = 1e-9


def paper_terms(q, qd, qdd, d1=0.5, d2=0.5):
    """Parts of eqs. (15)-(16) at samples (N, 2): inertia, coupling, centrifugal, coriolis.

    H11 is written with d2 in the bracket, M2 (D1^2 + d2^2 + 2 D1 d2 cos q2): the paper
    prints d1 there, but link 2's centre of mass is d2 from joint 2, and the URDF model
    (see test_h11_bracket_holds_d2_not_d1) confirms d2.
    """
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    H11 = M1 * d1**2 + I1 + M2 * (D1**2 + d2**2 + 2 * D1 * d2 * c2) + I2
    H22 = M2 * d2**2 + I2
    H12 = M2 * D1 * d2 * c2 + M2 * d2**2 + I2
    H = M2 * D1 * d2 * s2
    inertia = np.stack([H11 * qdd[:, 0], H22 * qdd[:, 1]], axis=1)
    coupling = np.stack([H12 * qdd[:, 1], H12 * qdd[:, 0]], axis=1)
    centrifugal = np.stack([-H * qd[:, 1] ** 2, H * qd[:, 0] ** 2], axis=1)
    coriolis = np.stack([-2 * H * qd[:, 0] * qd[:, 1], np.zeros(len(q))], axis=1)
    return {"inertia": inertia, "coupling": coupling, "centrifugal": centrifugal, "coriolis": coriolis}


def random_states(n: int, samples: int, seed: int):
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (samples, n)),
        rng.uniform(-3, 3, (samples, n)),
        rng.uniform(-10, 10, (samples, n)),
    )


@pytest.fixture(scope="module")
def two_link():
    return robots.load("two-link")


@pytest.fixture(scope="module")
def ur5():
    return robots.load("ur5")


def test_each_part_equals_the_paper_term(two_link):
    q, qd, qdd = random_states(2, 20, seed=0)
    terms = SimplifiedDynamics(two_link).components(q, qd, qdd)
    expected = paper_terms(q, qd, qdd)
    for name, value in expected.items():
        np.testing.assert_allclose(getattr(terms, name), value, rtol=0, atol=TOL, err_msg=name)
    # Gravity acts along -z, perpendicular to the plane of motion: no joint torque.
    np.testing.assert_allclose(terms.gravity, 0.0, rtol=0, atol=TOL)


def test_every_combination_is_eqs_15_16_minus_the_neglected_terms(two_link):
    q, qd, qdd = random_states(2, 10, seed=1)
    expected = paper_terms(q, qd, qdd)
    full = sum(expected.values())
    for k in range(len(EFFECTS) + 1):
        for combo in itertools.combinations(EFFECTS, k):
            tau = SimplifiedDynamics(two_link, combo).torques(q, qd, qdd)
            dropped = sum((expected[e] for e in combo if e != "gravity"), np.zeros_like(full))
            np.testing.assert_allclose(tau, full - dropped, rtol=0, atol=TOL, err_msg=str(combo))


def test_h11_bracket_holds_d2_not_d1(tmp_path):
    # With d1 = d2 (the paper's values) the printed d1 and the physical d2 coincide;
    # unequal centres of mass tell them apart.
    d1, d2 = 0.3, 0.7
    path = tmp_path / "two_link_unequal.urdf"
    path.write_text(robots.two_link_urdf(com_m=(d1, d2)))
    robot = robots.load(path)
    q, qd, qdd = random_states(2, 10, seed=2)
    terms = SimplifiedDynamics(robot).components(q, qd, qdd)
    physical = paper_terms(q, qd, qdd, d1=d1, d2=d2)["inertia"]
    np.testing.assert_allclose(terms.inertia, physical, rtol=0, atol=TOL)
    c2 = np.cos(q[:, 1])
    printed_h11 = M1 * d1**2 + I1 + M2 * (D1**2 + d1**2 + 2 * D1 * d1 * c2) + I2
    assert np.max(np.abs(terms.inertia[:, 0] - printed_h11 * qdd[:, 0])) > 0.1


def test_parts_sum_to_rnea_and_separate_on_ur5(ur5):
    n = ur5.n
    q, qd, qdd = random_states(n, 8, seed=3)
    model = SimplifiedDynamics(ur5)
    terms = model.components(q, qd, qdd)
    data = ur5.model.createData()
    config = ur5.configuration(q)
    rnea = np.array([pin.rnea(ur5.model, data, config[k], qd[k], qdd[k]) for k in range(len(q))])
    # Torques reach ~100 N m; rounding of the five-way split stays near 1e-13 N m.
    np.testing.assert_allclose(terms.total(), rnea, rtol=0, atol=1e-9)
    np.testing.assert_allclose(model.torques(q, qd, qdd), rnea, rtol=0, atol=1e-9)
    gravity = np.array([pin.rnea(ur5.model, data, c, np.zeros(n), np.zeros(n)) for c in config])
    np.testing.assert_allclose(terms.gravity, gravity, rtol=0, atol=1e-9)
    # One joint moving: no cross products qd_j qd_k, so no Coriolis part, and the
    # centrifugal part scales with qd_j^2.
    single = np.zeros_like(qd)
    single[:, 2] = qd[:, 2]
    one = model.components(q, single, qdd)
    np.testing.assert_allclose(one.coriolis, 0.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        model.components(q, 3 * single, qdd).centrifugal, 9 * one.centrifugal, rtol=0, atol=1e-9
    )
    # Coupling: only off-diagonal inertia, so a single joint's acceleration leaves its own row alone.
    acc = np.zeros_like(qdd)
    acc[:, 1] = qdd[:, 1]
    np.testing.assert_allclose(model.components(q, qd, acc).coupling[:, 1], 0.0, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["two-link", "ur5"])
def test_derivatives_match_central_differences(name, request):
    robot = request.getfixturevalue("two_link" if name == "two-link" else "ur5")
    n = robot.n
    q, qd, qdd = random_states(n, 3, seed=4)
    h = 1e-6
    for k in range(1, len(EFFECTS) + 1):
        for combo in itertools.combinations(EFFECTS, k):
            model = SimplifiedDynamics(robot, combo)
            tau, *partials = model.derivatives(q, qd, qdd)
            np.testing.assert_allclose(tau, model.torques(q, qd, qdd), rtol=0, atol=1e-12)
            for which, analytic in enumerate(partials):
                numeric = np.empty_like(analytic)
                for j in range(n):
                    plus = [q.copy(), qd.copy(), qdd.copy()]
                    minus = [q.copy(), qd.copy(), qdd.copy()]
                    plus[which][:, j] += h
                    minus[which][:, j] -= h
                    numeric[:, :, j] = (model.torques(*plus) - model.torques(*minus)) / (2 * h)
                # Central differences: truncation ~h^2 (1e-12), rounding ~1e-16 |tau| / h
                # (<= 1e-8 N m for |tau| ~ 100 N m): 1e-6 relative to the largest entry.
                scale = 1.0 + np.max(np.abs(analytic))
                assert np.max(np.abs(numeric - analytic)) < 1e-6 * scale, (combo, which)


def test_parse_neglect_names_and_errors():
    assert parse_neglect("Coriolis, centrifugal") == {"coriolis", "centrifugal"}
    assert parse_neglect(["gravity"]) == {"gravity"}
    assert parse_neglect(None) == frozenset()
    assert describe({"centrifugal", "coriolis"}) == "neglecting coriolis and centrifugal"
    assert describe(()) == "full model"
    with pytest.raises(InvalidInputError, match=r"unknown effect 'friction'.*allowed: coriolis, centrifugal"):
        parse_neglect("coriolis,friction")


def test_bad_shapes_raise(two_link):
    with pytest.raises(InvalidInputError, match="one shape"):
        SimplifiedDynamics(two_link).torques(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((2, 2)))
