"""End-effector goals with a free final configuration, IK guesses, via points, their Jacobians."""

import numpy as np
import pinocchio as pin
import pytest

import robots
from planner import InvalidInputError, Problem, solve
from planner.dynamics.kinematics import inverse_kinematics
from planner.io import load_result
from planner.model.targets import FrameTarget, ViaPoint
from planner.nlp.assembly import problem_equalities
from planner.nlp.costs import Posture
from planner.nlp.program import NLP
from tests.constraint_cases import PANDA_Q0, SAMPLES, TERMS, UR5_Q0, fd_jacobian

UR5_TARGET_Q = np.array([0.4, -1.0, 1.2, -1.6, -1.4, 0.3])  # a posture whose tool0 placement is the target
PANDA_TARGET_Q = np.array([0.5, -0.2, 0.2, -1.6, 0.2, 1.8, 0.5])
BASE = dict(tf=1.5, terms=TERMS, samples=SAMPLES, accel_weight=1e-3)


def placement(robot, q, frame):
    """World placement of ``frame`` at joint values q, by plain Pinocchio forward kinematics."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(q)[0])
    return data.oMf[robot.model.getFrameId(frame)].copy()


@pytest.fixture(scope="module")
def ur5():
    return robots.load("ur5")


@pytest.fixture(scope="module")
def goal_plans(ur5):
    target = placement(ur5, UR5_TARGET_Q, "tool0")
    position = solve(Problem(ur5, UR5_Q0, goal=FrameTarget("tool0", target.translation), **BASE))
    pose = solve(Problem(ur5, UR5_Q0, goal=FrameTarget.from_se3("tool0", target), **BASE))
    return target, position, pose


def test_position_goal_reached_to_a_micrometre(ur5, goal_plans):
    target, res, _ = goal_plans
    assert res.success, res.message
    tr = res.trajectory
    final = placement(ur5, tr(tr.tf)[0], "tool0")  # the closed form at tf, not a stored sample
    assert np.linalg.norm(final.translation - target.translation) < 1e-6
    np.testing.assert_allclose(tr(tr.tf, 1)[0], 0.0, atol=1e-9)  # final velocity stays as given (round-off)
    assert -1e-6 <= res.margins["goal_position"] <= 0.0
    # The final configuration is free: redundancy lets it settle away from the IK guess.
    assert np.linalg.norm(tr.qf - res.extra["ik"]["q"]) > 1e-3
    assert res.extra["frame"] == "tool0"
    assert res.extra["ik"]["converged"]


def test_pose_goal_reached_to_a_micrometre_and_microradian(ur5, goal_plans):
    target, _, res = goal_plans
    assert res.success, res.message
    tr = res.trajectory
    final = placement(ur5, tr(tr.tf)[0], "tool0")
    assert np.linalg.norm(final.translation - target.translation) < 1e-6
    assert np.linalg.norm(pin.log3(target.rotation.T @ final.rotation)) < 1e-6
    assert set(res.margins) >= {"goal_position", "goal_orientation"}


def test_pose_goal_on_a_redundant_arm():
    panda = robots.load("panda")
    target = placement(panda, PANDA_TARGET_Q, "panda_hand_tcp")
    res = solve(Problem(panda, PANDA_Q0, goal=FrameTarget.from_se3("panda_hand_tcp", target), tf=1.5,
                        terms=TERMS, samples=SAMPLES, accel_weight=1.0))  # fmt: skip
    assert res.success, res.message
    final = placement(panda, res.trajectory.qf, "panda_hand_tcp")
    assert np.linalg.norm(final.translation - target.translation) < 1e-6
    assert np.linalg.norm(pin.log3(target.rotation.T @ final.rotation)) < 1e-6
    assert res.margins["position_limits"] >= -1e-6


def test_goal_frame_survives_the_trajectory_file(goal_plans, tmp_path):
    _, res, _ = goal_plans
    res.save(tmp_path / "goal.json")
    back = load_result(tmp_path / "goal.json")
    assert back.extra["frame"] == "tool0"
    np.testing.assert_allclose(back.extra["goal"]["position"], res.extra["goal"]["position"])
    np.testing.assert_allclose(back.trajectory.qf, res.trajectory.qf)


def test_posture_cost_pulls_the_final_configuration(ur5, goal_plans):
    target, free_posture, _ = goal_plans
    preferred = UR5_TARGET_Q
    p = Problem(ur5, UR5_Q0, goal=FrameTarget("tool0", target.translation), posture=preferred,
                posture_weight=100.0, **BASE)  # fmt: skip
    res = solve(p)
    assert res.success, res.message
    assert res.cost_terms["posture"] > 0
    before = np.linalg.norm(free_posture.trajectory.qf - preferred)
    after = np.linalg.norm(res.trajectory.qf - preferred)
    assert after < 0.5 * before
    final = placement(ur5, res.trajectory.qf, "tool0")
    assert np.linalg.norm(final.translation - target.translation) < 1e-6


def test_via_points_are_passed_at_their_times(ur5):
    qv = np.array([0.0, -1.1, 1.3, -1.7, -1.5, 0.1])
    pv = placement(ur5, np.array([0.2, -1.05, 1.25, -1.65, -1.45, 0.2]), "tool0").translation
    vias = [ViaPoint(0.5, q=qv), ViaPoint(1.0, target=FrameTarget("tool0", pv))]
    res = solve(Problem(ur5, UR5_Q0, UR5_TARGET_Q, via_points=vias, **BASE))
    assert res.success, res.message
    tr = res.trajectory
    np.testing.assert_allclose(tr(0.5)[0], qv, atol=1e-6)
    assert np.linalg.norm(placement(ur5, tr(1.0)[0], "tool0").translation - pv) < 1e-6
    assert res.margins["via_joints"] >= -1e-6 and res.margins["via_position"] >= -1e-6


def test_inverse_kinematics_reaches_reachable_targets_within_limits(ur5):
    panda = robots.load("panda")
    for robot, q, frame, seed in (
        (ur5, UR5_TARGET_Q, "tool0", UR5_Q0),
        (panda, PANDA_TARGET_Q, "panda_hand_tcp", PANDA_Q0),
    ):
        target = placement(robot, q, frame)
        ik = inverse_kinematics(robot, frame, target.translation, target.rotation, np.array(seed))
        assert ik.converged and ik.position_error < 1e-9 and ik.orientation_error < 1e-9
        reached = placement(robot, ik.q, frame)
        assert np.linalg.norm(reached.translation - target.translation) < 1e-9
        assert np.all(ik.q >= robot.lower) and np.all(ik.q <= robot.upper)
        again = inverse_kinematics(robot, frame, target.translation, target.rotation, np.array(seed))
        np.testing.assert_array_equal(again.q, ik.q)  # seeded: reproducible


def test_unreachable_goal_is_reported_not_raised(ur5):
    far = FrameTarget("tool0", [3.0, 0.0, 0.5])  # the ur5 reaches about 0.85 m
    ik = inverse_kinematics(ur5, "tool0", far.position, seed=np.array(UR5_Q0), restarts=2)
    assert not ik.converged and ik.position_error > 1.5
    res = solve(Problem(ur5, UR5_Q0, goal=far, **BASE))
    assert not res.success
    assert res.status == "infeasible"
    assert "goal_position: frame tool0 misses its target position by" in res.message
    assert res.margins["goal_position"] < -1.5


def test_free_final_configuration_columns_and_equality_jacobians(ur5):
    target = placement(ur5, UR5_TARGET_Q, "tool0")
    pv = placement(ur5, np.array([0.2, -1.05, 1.25, -1.65, -1.45, 0.2]), "tool0")
    vias = [ViaPoint(0.6, q=UR5_TARGET_Q), ViaPoint(0.9, target=FrameTarget.from_se3("tool0", pv))]
    goal = FrameTarget.from_se3("tool0", target)
    for tf_range in (None, (1.0, 2.0)):
        extra = dict(via_points=vias) if tf_range is None else dict(tf_range=tf_range)
        p = Problem(ur5, UR5_Q0, goal=goal, posture=UR5_TARGET_Q, tf=1.5, terms=TERMS, samples=25, **extra)
        check_free_final_jacobians(p)


def check_free_final_jacobians(p):
    """Every Jacobian of a free-final-configuration NLP against central differences, seeded."""
    nlp = NLP(p)
    assert nlp.free_final and nlp.nz == 2 + 1 + 2 * TERMS  # qdd0, qddf, qf, then a and b
    x = nlp.initial_guess() + 0.1 * np.random.default_rng(7).normal(size=nlp.nx)
    if nlp.free_time:
        x[-1] = 1.5

    def close(analytic, numeric, what):
        # Smooth in x: central differences with h = 1e-6 are good to ~1e-7 relative.
        np.testing.assert_allclose(
            analytic, numeric, atol=1e-6 * max(1.0, np.abs(numeric).max()), err_msg=what
        )

    smp = nlp.evaluate(x)
    for name in ("q", "qd", "qdd", "qddd", "tau"):
        close(
            smp.jacobian(name),
            fd_jacobian(lambda y, n=name: nlp.evaluate(y, derivatives=False).value(n), x),
            name,
        )
    events = nlp.evaluate(x, grid="events", dynamics=False)

    def on_events(y):
        return nlp.evaluate(y, derivatives=False, grid="events", dynamics=False)

    for e in problem_equalities(p):
        close(e.jacobian(events), fd_jacobian(lambda y, e=e: e.residuals(on_events(y)), x), e.name)
    term = Posture(2.0, UR5_TARGET_Q)
    numeric = fd_jacobian(lambda y: term.value(nlp, nlp.evaluate(y, derivatives=False)), x)
    close(term.gradient(nlp, smp), numeric, "posture")


def test_pack_and_trajectory_round_trip_with_a_free_final_configuration(ur5):
    p = Problem(ur5, UR5_Q0, goal=FrameTarget("tool0", [0.3, 0.3, 0.4]), **BASE)
    nlp = NLP(p)
    x = np.random.default_rng(1).normal(size=nlp.nx)
    np.testing.assert_array_equal(nlp.pack(nlp.trajectory(x)), x)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(), r"give qf \(final joint positions\) or goal"),
        (
            dict(goal=FrameTarget("hand", [0, 0, 0])),
            "robot 'ur5' has no frame 'hand'; its link frames end with",
        ),
        (dict(goal=FrameTarget("tool0", [0.3, 0, 0.3]), state_box=True), "state_box needs a joint-space qf"),
        (dict(qf=UR5_TARGET_Q, posture=UR5_TARGET_Q), "posture needs an end-effector goal"),
        (dict(qf=UR5_TARGET_Q, via_points=[ViaPoint(2.0, q=UR5_TARGET_Q)]), "must lie strictly between t0"),
        (dict(qf=UR5_TARGET_Q, via_points=[ViaPoint(0.5, q=[0, 1])]), r"via_points\[0\].q has 2 values"),
        (
            dict(qf=UR5_TARGET_Q, tf_range=(1, 2), via_points=[ViaPoint(0.5, q=UR5_TARGET_Q)]),
            "need a fixed final",
        ),
        (
            dict(qf=UR5_TARGET_Q, via_points=[ViaPoint(0.5, q=UR5_Q0), ViaPoint(0.5, q=UR5_Q0)]),
            "distinct times",
        ),
    ],
)
def test_bad_goals_raise_invalid_input(ur5, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        Problem(ur5, UR5_Q0, tf=1.0, **kwargs)


def test_bad_targets_and_via_points_raise_invalid_input():
    with pytest.raises(InvalidInputError, match="target position must be 3 finite numbers"):
        FrameTarget("tool0", [0, 0])
    with pytest.raises(InvalidInputError, match="not a rotation matrix"):
        FrameTarget("tool0", [0, 0, 0], np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InvalidInputError, match="exactly one of q"):
        ViaPoint(0.5, q=[0.0], target=FrameTarget("tool0", [0, 0, 0]))
    with pytest.raises(InvalidInputError, match="exactly one of q"):
        ViaPoint(0.5)


def test_planar_arm_reaches_a_tip_position_despite_the_constant_z_row():
    # The two-link arm moves in z = 0: the z row of its position residual is identically zero,
    # which SLSQP cannot take as an equality (rank deficient); it is left out, yet checked.
    two_link = robots.load("two-link")
    q = np.deg2rad([120.0, 60.0])
    tip = np.array([np.cos(q[0]) + np.cos(q.sum()), np.sin(q[0]) + np.sin(q.sum()), 0.0])
    res = solve(Problem(two_link, np.deg2rad([0.0, 30.0]), goal=FrameTarget("tip", tip), samples=SAMPLES))
    assert res.success, res.message
    assert np.linalg.norm(placement(two_link, res.trajectory.qf, "tip").translation - tip) < 1e-6
    # A free final configuration can only do better than Example 1's fixed one (same samples);
    # 1e-6 relative is the solvers' stopping accuracy.
    fixed = solve(Problem(two_link, np.deg2rad([0.0, 30.0]), q, samples=SAMPLES))
    assert res.cost <= fixed.cost * (1 + 1e-6)
    unreachable = solve(Problem(two_link, np.deg2rad([0.0, 30.0]), goal=FrameTarget("tip", [1.0, 0.0, 0.3]),
                                samples=SAMPLES))  # fmt: skip
    assert unreachable.status == "infeasible"
    assert "goal_position: frame tip misses its target position by 0.3 m" in unreachable.message


def test_goal_with_obstacle_and_acceleration_limit_converges():
    """SLSQP's line search fails once on this curved constraint set; the restart recovers."""
    import robots
    from planner import Problem, solve
    from planner.model.obstacles import Sphere
    from planner.model.targets import FrameTarget

    ur5 = robots.load("ur5")
    target = np.array([0.50, 0.49, 0.27])
    problem = Problem(
        ur5, q0=UR5_Q0, goal=FrameTarget("tool0", target), obstacles=[Sphere([0.011, 0.012, 0.514], 0.06)],
        accel_limits=20.0, tf=1.5, samples=SAMPLES, terms=TERMS, accel_weight=1e-3,
    )  # fmt: skip
    res = solve(problem)
    assert res.success, res.message
    assert res.cost < res.initial_cost
    # Goal equality to 1e-6 m and clearance/limits certified on the dense grid (solver tolerance).
    assert res.margins["goal_position"] >= -1e-6
    assert min(res.margins.values()) >= -1e-6
