"""Figures: every kind renders to a real, non-blank image file without a screen."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import robots
from planner import Trajectory
from planner.cli import main
from planner.exceptions import InvalidInputError
from planner.viz.plot import (
    DPI,
    KINDS,
    Motion,
    exposure_times,
    figure,
    plane_basis,
    plot_files,
    save_figure,
)
from tests.visual_fixtures import (
    OBSTACLES,
    Q0_DEG,
    QF_DEG,
    heavier_two_link,
    simulate_open_loop,
    tip_position,
    two_link_plan,
    with_overlays,
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def plan():
    return two_link_plan()


@pytest.fixture(scope="module")
def shown(plan, tmp_path_factory):
    heavy = heavier_two_link(tmp_path_factory.mktemp("robot"))
    return with_overlays(plan, simulate_open_loop(plan, heavy))


@pytest.fixture(scope="module")
def cubic():
    robot = robots.load("two-link")
    q0, qf = np.radians(Q0_DEG), np.radians(QF_DEG)
    return Motion.from_trajectory(
        robot, Trajectory.cubic(0.0, 1.0, q0, qf, np.zeros(2), np.zeros(2), 2), "cubic"
    )


@pytest.fixture(scope="module")
def files(plan, shown, tmp_path_factory):
    out = tmp_path_factory.mktemp("plot")
    plan.save(out / "optimal.json")
    shown.save(out / "actual.json")
    return out


def _exit_code(argv: list[str]) -> int:
    """fourier-plan's exit code; argparse's own errors exit through SystemExit."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _check_png(path: Path, min_std: float = 0.05) -> np.ndarray:
    """A PNG that is an image of something: several shades, not one flat colour."""
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = imread(path)[..., :3]
    assert pixels.shape[0] > 200 and pixels.shape[1] > 300
    assert pixels.std() > min_std
    assert (pixels.min(axis=2) < 0.5).mean() > 0.01  # at least 1 % of the pixels are drawn ink
    return pixels


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_renders_a_png(kind, plan, shown, cubic, tmp_path):
    fig = figure([cubic, plan, shown], kind, labels=["cubic", "optimal", "with overlays"])
    path = save_figure(fig, tmp_path / f"{kind}.png")
    pixels = _check_png(path)
    width, height = fig.get_size_inches()
    assert pixels.shape[:2] == (round(height * DPI), round(width * DPI))
    assert [p.name for p in tmp_path.iterdir()] == [f"{kind}.png"]  # no temporary file left


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_vector_formats_are_reproducible(fmt, plan, cubic, tmp_path):
    first = save_figure(figure([cubic, plan], "history"), tmp_path / f"a.{fmt}")
    second = save_figure(figure([cubic, plan], "history"), tmp_path / f"b.{fmt}")
    data = first.read_bytes()
    assert data.startswith(b"%PDF") if fmt == "pdf" else b"<svg" in data[:2000]
    assert len(data) > 10_000
    assert data == second.read_bytes()  # no timestamps: the same plans give the same file


def test_spatial_strobe_is_drawn_in_3d(tmp_path):
    from planner import Problem, solve

    robot = robots.load("ur5")
    q0, qf = np.array([0, -1, 1, 0, 0, 0.0]), np.array([1, -1.5, 1.5, 0.5, 0.5, 0.5])
    plan = solve(Problem(robot, q0, qf, terms=1, samples=31))
    fig = figure([plan], "strobe", labels=["ur5"])
    [ax] = fig.axes
    assert ax.name == "3d"
    assert "6 instants" in ax.get_title()
    path = ax.lines[6]  # after the six arm exposures
    end = np.array([line[-1] for line in path.get_data_3d()])
    model = robot.model
    data = model.createData()
    import pinocchio as pin

    pin.framesForwardKinematics(model, data, robot.configuration(qf[None])[0])
    np.testing.assert_allclose(end, data.oMf[model.getFrameId("tool0")].translation, atol=1e-9)
    _check_png(save_figure(fig, tmp_path / "ur5.png"))


def test_planar_arm_is_recognised():
    basis, names = plane_basis(robots.load("two-link"))
    np.testing.assert_array_equal(basis, [[1, 0, 0], [0, 1, 0]])
    assert names == ("x", "y")
    assert plane_basis(robots.load("ur5")) is None
    # the UR5's shoulder-lift, elbow and wrist-1 axes are parallel: a planar arm of its own
    basis, _ = plane_basis(robots.load("ur5", joints=["shoulder_lift_joint", "elbow_joint", "wrist_1_joint"]))
    assert basis.shape == (2, 3)


def test_strobe_exposures_are_the_arm_at_each_instant(plan):
    fig = figure([plan], "strobe", interval=0.1)
    ax = fig.axes[0]
    arms = ax.lines[:11]  # 0, 0.1, ..., 1.0 s
    times = np.linspace(0.0, 1.0, 11)
    for line, t in zip(arms, times):
        q = plan.trajectory(np.array([t]))[0]
        elbow = np.array([np.cos(q[0]), np.sin(q[0])])
        expected = np.array([[0.0, 0.0], elbow, tip_position(q)[:2]])
        np.testing.assert_allclose(np.column_stack(line.get_data()), expected, atol=1e-12)
    assert ax.get_title() == "plan 1, every 0.1 s"


def test_obstacles_and_actual_path_in_the_strobe(shown):
    ax = figure([shown], "strobe").axes[0]
    assert len(ax.patches) == len(OBSTACLES)
    sphere = ax.patches[0].get_xy()  # the shadow of a ball is a disc of its radius
    np.testing.assert_allclose(np.linalg.norm(sphere - [0.2, 1.5], axis=1), 0.2, atol=1e-12)
    labels = [line.get_label() for line in ax.lines]
    assert "actual path" in labels and "end-effector path" in labels


def test_exposure_times():
    np.testing.assert_allclose(exposure_times(0.0, 1.0, 0.1), np.linspace(0, 1, 11))
    np.testing.assert_allclose(exposure_times(0.0, 1.0, 0.3), [0, 0.3, 0.6, 0.9, 1.0])
    with pytest.raises(InvalidInputError, match="interval must be"):
        exposure_times(0.0, 1.0, 0.0)
    with pytest.raises(InvalidInputError, match="at most"):
        exposure_times(0.0, 1.0, 1e-4)


def test_effort_integral_is_the_plans_cost(plan):
    # Same composite Simpson rule on the same samples as the solver's Effort term with unit
    # weights: equal up to rounding to the cost on the samples; the reported cost is the
    # dense-grid integral, within the quadrature error of the samples.
    motion = Motion.from_result(plan, "optimal")
    assert motion.effort() == pytest.approx(plan.extra["cost_on_samples"], rel=1e-10)
    assert motion.effort() == pytest.approx(plan.cost_terms["effort"], rel=1e-3)
    ax = figure([plan], "effort", labels=["optimal"]).axes[0]
    assert ax.get_legend().get_texts()[0].get_text() == f"optimal: J = {motion.effort():.4g} N² m² s"


def test_planned_and_actual_are_overlaid(shown):
    fig = figure([shown], "position", labels=["plan"])
    top = fig.axes[0]
    [actual] = [line for line in top.lines if line.get_label() == "plan (actual)"]
    sim = shown.extra["simulated"]
    np.testing.assert_allclose(actual.get_ydata(), np.degrees(np.asarray(sim["q"])[:, 0]), atol=1e-12)
    assert actual.get_linestyle() == "--"
    # boundary values are marked: the dotted lines at 0 and 120 degrees for joint 1
    levels = sorted(line.get_ydata()[0] for line in top.lines if line.get_linestyle() == ":")
    np.testing.assert_allclose(levels, [0.0, 120.0], atol=1e-9)


def test_overlaid_histories_need_the_same_joints(plan, tmp_path):
    from planner import Problem, solve

    ur5 = robots.load("ur5")
    other = solve(Problem(ur5, np.zeros(6), np.full(6, 0.1), terms=0, samples=11))
    with pytest.raises(InvalidInputError, match="need the same joints"):
        figure([plan, other], "position")


def test_cli_plot_writes_a_figure(files, capsys, tmp_path):
    out = tmp_path / "fig.png"
    args = ["plot", str(files / "optimal.json"), str(files / "actual.json"), "--out", str(out)]
    assert main([*args, "--labels", "optimal", "with overlays", "--kind", "all", "--interval", "0.25"]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    _check_png(out)


def test_plot_files_labels_default_to_file_names(files, tmp_path):
    path = plot_files([files / "optimal.json"], tmp_path / "p.svg", kind="effort")
    assert "optimal: J =" in path.read_text()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["{missing}", "--out", "{out}.png"], "does not exist"),
        (["{plan}", "--out", "{out}.gif"], "has extension '.gif'; allowed: .png, .pdf, .svg"),
        (["{plan}", "--out", "{out}"], "has no extension"),
        (["{plan}", "--out", "{out}.png", "--kind", "bars"], "invalid choice: 'bars'"),
        (["{plan}", "--out", "{out}.png", "--labels", "a", "b"], "2 label(s) for 1 trajectories"),
        (["{plan}", "--out", "{out}.png", "--kind", "strobe", "--interval", "-1"], "interval must be"),
        (["{plan}", "--out", "{nodir}/x.png"], "does not exist"),
    ],
)
def test_cli_plot_errors(extra, message, files, tmp_path, capsys):
    names = {
        "missing": tmp_path / "missing.json",
        "plan": files / "optimal.json",
        "out": tmp_path / "out",
        "nodir": tmp_path / "nodir",
    }
    assert _exit_code(["plot", *(a.format(**names) for a in extra)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fourier-plan") and "error: " in err and message in err
    assert len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # nothing written, not even a temporary file


def test_paper_figures_example(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("paper_figures", ROOT / "examples" / "paper_figures.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main([str(tmp_path)]) == 0
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == [
        "figure2_displacements.png",
        "figure3_effort.png",
        "figure4_strobe.png",
        "figure5_displacements.png",
        "figure6_effort.png",
    ]
    for path in tmp_path.iterdir():
        _check_png(path)
    table = capsys.readouterr().out
    # The cubic needs no optimisation: its effort matches the paper's 387.5 to the 4 digits
    # printed there (Simpson on 101 samples of a smooth integrand is exact to ~1e-6).
    assert "cubic                      387.49    387.5" in table
