"""Obstacle avoidance on URDF collision geometry, checked with coal independently of the solver."""

import re
import warnings

import coal
import numpy as np
import pinocchio as pin
import pytest

import robots
from planner import InvalidInputError, Problem, solve
from planner.geometry.scene import CollisionScene
from planner.io import load_result
from planner.model.obstacles import Box, Capsule, Sphere, load_obstacles, obstacle_from_dict, parse_obstacle
from planner.nlp.distances import DISTANCE_TOLERANCE_M, DistanceConstraint, distance_constraints
from planner.nlp.program import NLP
from tests.constraint_cases import OBSTACLE_CASE, OBSTACLE_SPHERE, SAMPLES, TERMS, dense_times, fd_jacobian


def mesh_distances(robot, result, obstacle_shape, obstacle_placement, times):
    """Smallest coal distance [m] from any moving collision mesh of the URDF to the obstacle,
    at each time, from the closed-form trajectory: pinocchio.updateGeometryPlacements plus
    coal.distance on the robot's own collision model (meshes, not the planner's hulls).
    """
    model, gmodel = robot.model, robot.collision_model
    data, gdata = model.createData(), gmodel.createData()
    obs_tf = coal.Transform3s(obstacle_placement.rotation, obstacle_placement.translation)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    out = []
    for q in robot.configuration(result.trajectory(times)):
        pin.updateGeometryPlacements(model, data, gmodel, gdata, q)
        best = np.inf
        for k, obj in enumerate(gmodel.geometryObjects):
            if obj.parentJoint == 0:
                continue
            res.clear()
            M = gdata.oMg[k]
            tf = coal.Transform3s(M.rotation, M.translation)
            best = min(best, coal.distance(obj.geometry, tf, obstacle_shape, obs_tf, req, res))
        out.append(best)
    return np.array(out)


@pytest.fixture(scope="module")
def ur5_plans():
    name, q0, qf, kwargs = OBSTACLE_CASE
    robot = robots.load(name)
    sphere = Sphere(**OBSTACLE_SPHERE)
    base = dict(terms=TERMS, samples=SAMPLES, **kwargs)
    free = solve(Problem(robot, q0, qf, **base))
    avoided = solve(Problem(robot, q0, qf, obstacles=[sphere], **base))
    return robot, sphere, free, avoided


def test_unconstrained_plan_passes_through_the_sphere(ur5_plans):
    robot, sphere, free, _ = ur5_plans
    assert free.success, free.message
    d = mesh_distances(
        robot, free, coal.Sphere(sphere.radius), pin.SE3(np.eye(3), sphere.center), dense_times(free)
    )
    assert d.min() < 0.0  # the elbow's mesh enters the ball


def test_constrained_plan_keeps_the_clearance_at_every_dense_sample(ur5_plans):
    robot, sphere, _, res = ur5_plans
    assert res.success, res.message
    t = dense_times(res)  # 10x the samples, from the closed form
    d = mesh_distances(robot, res, coal.Sphere(sphere.radius), pin.SE3(np.eye(3), sphere.center), t)
    clearance = 0.02
    # The planner keeps convex hulls of the meshes clear; the meshes lie inside, so they are at
    # least as far. 1e-6 m is the certified tolerance (coal's GJK is converged to 1e-9 here).
    assert d.min() >= clearance - 1e-6
    # Active: the hulls touch the clearance, within the certified tolerance.
    assert -1e-6 <= res.margins["obstacles"] < 1e-4
    assert res.extra["collision_geometry"].startswith("URDF collision geometry")


def test_obstacles_are_in_the_result_with_the_shared_schema(ur5_plans, tmp_path):
    _, _, _, res = ur5_plans
    expected = [{"type": "sphere", "center": OBSTACLE_SPHERE["center"], "radius": OBSTACLE_SPHERE["radius"]}]
    assert res.extra["obstacles"] == expected
    assert res.extra["clearance"] == 0.02
    path = tmp_path / "plan.json"
    res.save(path)
    assert load_result(path).extra["obstacles"] == expected
    assert load_obstacles(path) == [Sphere(**OBSTACLE_SPHERE)]


def random_point(nlp: NLP, seed: int, size: float = 0.1) -> np.ndarray:
    return nlp.initial_guess() + size * np.random.default_rng(seed).normal(size=nlp.nx)


CENTER = np.array(OBSTACLE_SPHERE["center"])


@pytest.mark.parametrize(
    "obstacle",
    [
        Sphere(CENTER, 0.06),
        Box(CENTER, [0.08, 0.06, 0.1], [0.3, -0.2, 0.5]),
        Capsule(CENTER - np.array([0.05, 0.0, 0.05]), CENTER + np.array([0.05, 0.0, 0.05]), 0.04),
    ],
    ids=["sphere", "box", "capsule"],
)
def test_distance_jacobian_matches_finite_differences(obstacle):
    name, q0, qf, kwargs = OBSTACLE_CASE
    p = Problem(robots.load(name), q0, qf, terms=TERMS, samples=25, obstacles=[obstacle], **kwargs)
    nlp = NLP(p)
    (c,) = distance_constraints(p)
    x = random_point(nlp, 5)
    jac = c.jacobian(nlp.evaluate(x))
    numeric = fd_jacobian(lambda y: c.margins(nlp.evaluate(y, derivatives=False)), x, h=1e-5)
    # Distances are C1 between witness-feature switches; GJK/EPA are converged to 1e-9 m, so
    # differences with h = 1e-5 carry ~1e-4 noise: compare to 1e-3 of the largest entry.
    np.testing.assert_allclose(jac, numeric, atol=1e-3 * max(1.0, np.abs(numeric).max()))
    assert np.abs(jac).max() > 0.1  # the rows depend on x: not a vacuous comparison


def test_self_collision_jacobian_matches_finite_differences():
    name, q0, qf, kwargs = OBSTACLE_CASE
    pair = ("wrist_3_link", "upper_arm_link")
    p = Problem(
        robots.load(name), q0, qf, terms=TERMS, samples=25, self_collision=[pair], clearance=0.0, **kwargs
    )
    nlp = NLP(p)
    (c,) = distance_constraints(p)
    assert c.name == "self_collision" and c.columns == 1  # one mesh each
    x = random_point(nlp, 6)
    jac = c.jacobian(nlp.evaluate(x))
    numeric = fd_jacobian(lambda y: c.margins(nlp.evaluate(y, derivatives=False)), x, h=1e-5)
    np.testing.assert_allclose(jac, numeric, atol=1e-3 * max(1.0, np.abs(numeric).max()))
    assert np.abs(jac).max() > 1e-2


def two_link_without_collision(tmp_path):
    text = re.sub(r"<collision>.*?</collision>", "", robots.two_link_urdf(), flags=re.S)
    path = tmp_path / "two_link_no_collision.urdf"
    path.write_text(text)
    return robots.load(str(path))


def test_robot_without_collision_geometry_gets_fallback_capsules_and_avoids_a_sphere(tmp_path):
    robot = two_link_without_collision(tmp_path)
    assert robot.collision_model is None or robot.collision_model.ngeoms == 0
    q0, qf = np.deg2rad([0.0, 30.0]), np.deg2rad([120.0, 60.0])
    free = solve(Problem(robot, q0, qf, samples=SAMPLES))
    q = free.trajectory(0.2)[0]
    # Where the tip is at t = 0.2 s: 1.38 m from the base, out of link 1's reach, and clear of
    # the start and end postures; the effort-optimal motion folds the elbow through it.
    point = np.array([np.cos(q[0]) + np.cos(q.sum()), np.sin(q[0]) + np.sin(q.sum()), 0.0])
    sphere = Sphere(point, 0.1)
    with pytest.warns(UserWarning, match="no collision geometry: using capsules of radius 0.05 m"):
        res = solve(Problem(robot, q0, qf, samples=SAMPLES, obstacles=[sphere]))
    assert res.success, res.message
    assert res.extra["collision_geometry"] == "fallback capsules (radius 0.05 m)"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = CollisionScene(robot, (sphere,))
    names = [g.name for g in scene.geometry_model.geometryObjects]
    assert names == ["joint1_capsule0", "joint2_capsule0", "obstacle_0"]
    pairs = np.arange(scene.n_obstacle_pairs)
    before = scene.distances(free.trajectory(dense_times(free)), pairs)[0].min()
    after = scene.distances(res.trajectory(dense_times(res)), pairs)[0].min()
    assert before < 0.0 <= after - 0.02 + 1e-6


def test_capsule_placement_matches_its_end_points():
    # A tiny sphere at each end point of a capsule is at distance -(radius + r) from it.
    cap = Capsule([0.1, 0.2, 0.3], [0.4, -0.1, 0.5], 0.05)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    M = cap.placement()
    for end in (cap.a, cap.b):
        res.clear()
        d = coal.distance(
            cap.shape(), coal.Transform3s(M.rotation, M.translation),
            coal.Sphere(1e-3), coal.Transform3s(np.eye(3), end), req, res,
        )  # fmt: skip
        assert d == pytest.approx(-(0.05 + 1e-3), abs=1e-6)
    box = Box([0, 0, 0], [0.2, 0.4, 0.6], [0, 0, np.pi / 2])  # turned: x extent 0.4, y extent 0.2
    Mb = box.placement()
    res.clear()
    d = coal.distance(
        box.shape(), coal.Transform3s(Mb.rotation, Mb.translation),
        coal.Sphere(1e-3), coal.Transform3s(np.eye(3), np.array([0.5, 0.0, 0.0])), req, res,
    )  # fmt: skip
    assert d == pytest.approx(0.5 - 0.2 - 1e-3, abs=1e-6)


def test_obstacle_forms_and_dicts_round_trip():
    assert parse_obstacle("sphere:0.4,0,0.3,0.1") == Sphere([0.4, 0, 0.3], 0.1)
    assert parse_obstacle("box:1,2,3,0.1,0.2,0.3") == Box([1, 2, 3], [0.1, 0.2, 0.3])
    assert parse_obstacle("box:1,2,3,0.1,0.2,0.3,0,0,1.5") == Box([1, 2, 3], [0.1, 0.2, 0.3], [0, 0, 1.5])
    assert parse_obstacle("capsule:0,0,0,0,0,1,0.2") == Capsule([0, 0, 0], [0, 0, 1], 0.2)
    for o in (
        Sphere([1, 2, 3], 0.5),
        Box([1, 2, 3], [1, 1, 2], [0.1, 0.2, 0.3]),
        Capsule([0, 0, 0], [1, 0, 0], 0.1),
    ):
        assert obstacle_from_dict(o.to_dict()) == o


@pytest.mark.parametrize(
    "spec, match",
    [
        ("cube:1,2,3,4", "is not one of sphere"),
        ("sphere:1,2,3", "has 3 values; sphere takes 4"),
        ("sphere:1,2,3,-1", "sphere radius must be a finite number of metres > 0"),
        ("box:0,0,0,1,0,1", r"box size must be 3 edge lengths > 0"),
        ("capsule:0,0,0,1,1,1,x", "values must be numbers"),
    ],
)
def test_bad_obstacle_forms_raise_invalid_input(spec, match):
    with pytest.raises(InvalidInputError, match=match):
        parse_obstacle(spec)


def test_obstacle_touching_the_start_or_the_base_is_rejected():
    name, q0, qf, kwargs = OBSTACLE_CASE
    robot = robots.load(name)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.array(q0))
    elbow = data.oMf[robot.model.getFrameId("forearm_link")].translation
    with pytest.raises(InvalidInputError, match=r"q0 puts link .* apart, less than the clearance 0.02 m"):
        solve(Problem(robot, q0, qf, obstacles=[Sphere(elbow, 0.05)], **kwargs))
    with pytest.raises(InvalidInputError, match="from the robot's fixed geometry base_link_0"):
        solve(Problem(robot, q0, qf, obstacles=[Sphere([0.0, 0.0, -0.05], 0.06)], **kwargs))


def test_bad_self_collision_pairs_raise_invalid_input():
    name, q0, qf, kwargs = OBSTACLE_CASE
    robot = robots.load(name)
    with pytest.raises(InvalidInputError, match="self-collision link 'hand' has no collision geometry"):
        distance_constraints(Problem(robot, q0, qf, self_collision=[("hand", "upper_arm_link")], **kwargs))
    with pytest.raises(InvalidInputError, match="both move with joint 'wrist_3_joint'"):
        distance_constraints(Problem(robot, q0, qf, self_collision=[("wrist_3_link", "ee_link")], **kwargs))
    with pytest.raises(InvalidInputError, match="must be two link names"):
        Problem(robot, q0, qf, self_collision=["wrist_3_link"], **kwargs)
    with pytest.raises(InvalidInputError, match="clearance must be a finite distance >= 0"):
        Problem(robot, q0, qf, clearance=-0.1, **kwargs)


def test_distance_constraint_names_the_bodies_in_messages(ur5_plans):
    robot, sphere, free, _ = ur5_plans
    _, q0, qf, kwargs = OBSTACLE_CASE
    p = Problem(robot, q0, qf, terms=TERMS, samples=SAMPLES, obstacles=[sphere], **kwargs)
    nlp = NLP(p)
    (c,) = distance_constraints(p)
    assert isinstance(c, DistanceConstraint)
    dense = nlp.evaluate(free.x, derivatives=False, grid="dense")
    assert c.worst(dense) < 0
    assert re.match(
        r"obstacles: link \w+ and obstacle 0 \(sphere r=0.06 at .*\) come [\d.e-]+ m closer",
        c.describe(dense),
    )


def mesh_pair_distances(robot, result, first: str, second: str, times):
    """coal distance [m] between two links' URDF collision meshes at each time (independent check)."""
    model, gmodel = robot.model, robot.collision_model
    data, gdata = model.createData(), gmodel.createData()
    a, b = gmodel.getGeometryId(first), gmodel.getGeometryId(second)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    out = []
    for q in robot.configuration(result.trajectory(times)):
        pin.updateGeometryPlacements(model, data, gmodel, gdata, q)
        Ma, Mb = gdata.oMg[a], gdata.oMg[b]
        res.clear()
        out.append(
            coal.distance(
                gmodel.geometryObjects[a].geometry, coal.Transform3s(Ma.rotation, Ma.translation),
                gmodel.geometryObjects[b].geometry, coal.Transform3s(Mb.rotation, Mb.translation), req, res,
            )
        )  # fmt: skip
    return np.array(out)


def test_self_collision_pair_is_kept_apart():
    # The ur5 turning about its base swings its wrist through its upper arm (effort-optimal:
    # the wrist has almost no inertia). accel_weight 0.1 keeps SLSQP's wrist steps tame here.
    name, q0, qf, kwargs = OBSTACLE_CASE
    robot = robots.load(name)
    base = dict(terms=TERMS, samples=SAMPLES, **{**kwargs, "accel_weight": 0.1})
    free = solve(Problem(robot, q0, qf, **base))
    kept = solve(Problem(robot, q0, qf, self_collision=[("wrist_3_link", "upper_arm_link")], **base))
    assert free.success and kept.success, kept.message
    before = mesh_pair_distances(robot, free, "wrist_3_link_0", "upper_arm_link_0", dense_times(free))
    after = mesh_pair_distances(robot, kept, "wrist_3_link_0", "upper_arm_link_0", dense_times(kept))
    assert before.min() < 0.02  # the free plan comes closer than the clearance
    assert after.min() >= 0.02 - DISTANCE_TOLERANCE_M  # meshes inside the planner's hulls: as far
    assert -DISTANCE_TOLERANCE_M <= kept.margins["self_collision"] < 1e-4  # active, certified
