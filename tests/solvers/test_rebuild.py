"""A worker rebuilds problems from their documents and loads each robot once (planner.solvers.rebuild)."""

from __future__ import annotations

import os

import numpy as np

import robots
from planner import Problem
from planner.solvers.rebuild import cached_robot, problem_of
from robots.three_link import three_link_urdf


def test_two_moves_of_one_arm_share_one_loaded_robot():
    ur5 = robots.load("ur5")
    a = Problem(ur5, np.zeros(6), np.full(6, 0.3), tf=2.0)
    b = Problem(ur5, np.full(6, 0.1), np.full(6, -0.2), tf=1.5)
    pa, pb = problem_of(a.to_dict()), problem_of(b.to_dict())
    assert pa.robot is pb.robot  # loaded once
    np.testing.assert_array_equal(pb.qf, b.qf)
    assert pb.tf == 1.5
    assert problem_of(a.to_dict()) is pa  # the same document: the same rebuilt problem


def test_the_rebuilt_problem_has_the_same_document_and_dynamics():
    ur5 = robots.load("ur5")
    problem = Problem(ur5, np.zeros(6), np.full(6, 0.3), tf=2.0, terms=3)
    rebuilt = problem_of(problem.to_dict())
    assert rebuilt.to_dict() == problem.to_dict()
    q, qd, qdd = np.full((1, 6), 0.2), np.full((1, 6), 0.5), np.full((1, 6), -1.0)
    theirs, ours = rebuilt.robot.inverse_dynamics(q, qd, qdd), ur5.inverse_dynamics(q, qd, qdd)
    np.testing.assert_array_equal(theirs, ours)


def test_other_joints_or_another_locked_posture_are_other_robots():
    full = cached_robot("ur5")
    fewer = cached_robot("ur5", joints=list(full.joints[:3]))
    locked = cached_robot("ur5", joints=list(full.joints[:3]), reference=full.locked_configuration + 0.1)
    assert fewer.n == 3 and full.n == 6
    assert locked is not fewer
    np.testing.assert_allclose(locked.locked_configuration, full.locked_configuration + 0.1)
    assert cached_robot("ur5", joints=list(full.joints[:3])) is fewer


def test_an_edited_urdf_file_is_read_again(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(three_link_urdf())
    first = cached_robot(str(path))
    assert cached_robot(str(path)) is first
    path.write_text(three_link_urdf(masses_kg=(3.0, 1.0, 1.0)))  # as many bytes as before
    os.utime(path, ns=(1, 1))  # a new modification time even where the clock's resolution is coarse
    second = cached_robot(str(path))
    assert second is not first
    assert (first.model.inertias[1].mass, second.model.inertias[1].mass) == (1.0, 3.0)
