"""Replay: the self-contained HTML animation and the live meshcat server, in a real browser.

The browser is a system Chromium ($CHROMIUM, else chromium or chromium-browser on PATH,
Debian's /usr/bin/chromium as `make test` installs it) driven by playwright (never a
browser playwright downloads); WebGL comes from SwiftShader, so no GPU or display is
needed. Without a browser these tests fail with one line saying how to get one, unless
``--no-browser`` (or NO_BROWSER=1) skips them on purpose.
"""

from __future__ import annotations

import base64
import contextlib
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import umsgpack

import robots
from planner.cli import main
from planner.exceptions import InvalidInputError
from planner.io import load_result
from planner.viz import overlays
from planner.viz.html import animation_times, html_document, write_html
from planner.viz.live import replay
from planner.viz.scene import scene_of, skeleton_geometry
from tests.visual_fixtures import (
    OBSTACLES,
    QF_DEG,
    SIM_END_S,
    heavier_two_link,
    simulate_open_loop,
    tip_position,
    two_link_plan,
    with_overlays,
)


def find_chromium() -> str | None:
    """The system Chromium the browser tests drive, or None when this machine has none."""
    given = os.environ.get("CHROMIUM")
    if given and os.access(given, os.X_OK):
        return given
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
VIEWPORT = {"width": 480, "height": 360}
ROOT = Path(__file__).resolve().parents[2]


# -- fixtures --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def plan():
    return two_link_plan()


@pytest.fixture(scope="module")
def heavy(tmp_path_factory):
    return heavier_two_link(tmp_path_factory.mktemp("robot"))


@pytest.fixture(scope="module")
def shown(plan, heavy):
    """The plan with obstacles and the heavier arm's open-loop motion as its actual motion."""
    return with_overlays(plan, simulate_open_loop(plan, heavy))


@pytest.fixture(scope="module")
def files(shown, tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    shown.save(out / "plan.json")
    write_html(shown, out / "plan.html")
    return out


NO_BROWSER_HINT = (
    "no Chromium found: install one (apt-get install chromium, or `make test` as root does it; "
    "or set CHROMIUM=/path/to/chromium), or skip the browser tests with --no-browser / NO_BROWSER=1"
)


@pytest.fixture(scope="module")
def browser(request):
    """Headless system Chromium with SwiftShader WebGL and a fresh profile."""
    chromium = find_chromium()
    if chromium is None:
        if request.config.getoption("--no-browser"):
            pytest.skip(NO_BROWSER_HINT)
        pytest.fail(NO_BROWSER_HINT, pytrace=False)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw, tempfile.TemporaryDirectory() as profile:
        context = pw.chromium.launch_persistent_context(
            profile, executable_path=chromium, args=CHROMIUM_ARGS, headless=True, viewport=VIEWPORT
        )
        try:
            yield context
        finally:
            context.close()


def _commands(html: str) -> list[dict]:
    """The meshcat commands embedded in a static HTML page, decoded."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _floats(ext) -> np.ndarray:
    return np.frombuffer(ext.data, dtype=np.float32)


def _pixels(png: bytes) -> np.ndarray:
    from matplotlib.image import imread

    return imread(io.BytesIO(png), format="png")[..., :3]


def _children(pid: int) -> list[int]:
    """Pids of the live child processes of ``pid`` (Linux /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rindex(")") + 2 :].split()
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return state[state.rindex(")") + 2] != "Z"


# -- the scene ---------------------------------------------------------------------------------


def test_scene_reads_the_overlays(shown):
    scene = scene_of(shown)
    assert [type(o).__name__.lower() for o in scene.obstacles] == [o["type"] for o in OBSTACLES]
    assert scene.robot.model.frames[scene.frame].name == "tip"
    assert scene.simulated is not None and scene.simulated.label == "actual"
    assert scene.t_end == pytest.approx(SIM_END_S)  # the actual motion outlasts the plan


def test_bad_overlays_are_named():
    plan_extra = {"obstacles": [{"type": "cone", "center": [0, 0, 0]}]}
    with pytest.raises(
        InvalidInputError, match=r"obstacles\[0\] has type 'cone'; allowed: sphere, box, capsule"
    ):
        overlays.obstacles(plan_extra)
    with pytest.raises(InvalidInputError, match="radius"):
        overlays.obstacles({"obstacles": [{"type": "sphere", "center": [0, 0, 0], "radius": -1}]})
    with pytest.raises(InvalidInputError, match=r"shape \(N, 2\)"):
        overlays.simulated({"simulated": {"t": [0, 1], "q": [[0, 0, 0], [1, 1, 1]]}}, 2)
    model = robots.load("two-link").model
    with pytest.raises(InvalidInputError, match="'nope' is not a frame"):
        overlays.end_effector_frame(model, {"frame": "nope"})


def test_skeleton_for_a_robot_without_geometry():
    model = robots.load("two-link").model
    tip = model.getFrameId("tip")
    geom = skeleton_geometry(model, tip)
    names = [g.name for g in geom.geometryObjects]
    assert names == ["joint_1", "joint_2", "link_2", "tool"]
    rod = geom.geometryObjects[2]
    # joint2 sits 1 m along joint1's x axis: the rod between them is centred half-way
    np.testing.assert_allclose(rod.placement.translation, [0.5, 0.0, 0.0], atol=1e-12)
    assert rod.parentJoint == 1


def test_html_of_a_robot_without_geometry(plan, tmp_path):
    bare = re.sub(r"<(visual|collision)>.*?</\1>", "", robots.two_link_urdf(), flags=re.DOTALL)
    (tmp_path / "bare.urdf").write_text(bare)
    robot = robots.load(tmp_path / "bare.urdf")
    assert robot.visual_model.ngeoms == 0
    objects = {
        c["path"] for c in _commands(html_document(plan, robot=robot, fps=5)) if c["type"] == "set_object"
    }
    assert {"/meshcat/planned/visuals/joint_1", "/meshcat/planned/visuals/tool"} <= objects


# -- the HTML file -----------------------------------------------------------------------------


def test_html_is_self_contained(files):
    html = (files / "plan.html").read_text()
    assert html.lstrip().startswith("<!DOCTYPE html>")
    # no script, stylesheet or image fetched from anywhere: everything is inline or data:
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.IGNORECASE)
    assert not re.search(r"""\b(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", html, re.IGNORECASE)
    assert not re.search(r"""fetch\(\s*["'](?!data:)""", html)
    assert not re.search(r"""url\(\s*["']?https?:""", html, re.IGNORECASE)
    assert not list(files.glob(".*.tmp"))  # written through a temporary file and a rename


def test_html_scene_is_the_plan(shown, files):
    html = (files / "plan.html").read_text()
    commands = _commands(html)
    objects = {c["path"]: c for c in commands if c["type"] == "set_object"}
    for i in range(len(OBSTACLES)):
        assert f"/meshcat/overlays/obstacles/{i}" in objects
    assert objects["/meshcat/overlays/obstacles/0"]["object"]["geometries"][0]["radius"] == 0.2
    # The end-effector path starts and ends at the tip's forward kinematics; float32 in the file.
    geometry = objects["/meshcat/overlays/path/planned"]["object"]["geometries"][0]
    path = _floats(geometry["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    np.testing.assert_allclose(path[0], tip_position(shown.trajectory.q0), atol=1e-6)
    np.testing.assert_allclose(path[-1], tip_position(np.radians(QF_DEG)), atol=1e-6)
    visuals = [p for p in objects if p.startswith("/meshcat/planned/visuals/")]
    ghosts = [p for p in objects if p.startswith("/meshcat/simulated/visuals/")]
    assert len(visuals) == len(ghosts) == 4  # two links and two joint cylinders each
    [animation] = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert set(clips) == set(visuals) | set(ghosts)
    times = animation_times(scene_of(shown), 30)
    assert len(times) == 37 and times[-1] == pytest.approx(SIM_END_S)  # 1.2 s at 30 fps
    # Link 2's box is centred 0.5 m along link 2: at t = 0 (q = 0, 30 deg) that is
    # (1 + 0.5 cos 30, 0.5 sin 30); at the end of the plan (frame 30) q = qf.
    track = next(
        t for t in clips[next(p for p in visuals if "link2_0" in p)]["tracks"] if t["name"] == ".position"
    )
    keys = {k["time"]: np.array(k["value"]) for k in track["keys"]}
    assert len(keys) == 37
    np.testing.assert_allclose(keys[0], [1 + 0.5 * np.cos(np.pi / 6), 0.5 * np.sin(np.pi / 6), 0], atol=1e-12)
    q1, q12 = np.radians(QF_DEG[0]), np.radians(QF_DEG[0] + QF_DEG[1])
    np.testing.assert_allclose(
        keys[30], [np.cos(q1) + 0.5 * np.cos(q12), np.sin(q1) + 0.5 * np.sin(q12), 0], atol=1e-9
    )


def test_html_matches_meshcat_servers_own_export(shown, monkeypatch):
    """The in-process recording gives the very page a real meshcat server's static_html() does."""
    import meshcat

    import planner.viz.html as rp

    sent = []

    class Tee(rp._OfflineWindow):
        def send(self, command) -> None:
            sent.append(command)
            super().send(command)

    monkeypatch.setattr(rp, "_OfflineWindow", Tee)
    ours = html_document(shown, fps=10)
    with contextlib.redirect_stdout(io.StringIO()):
        server = meshcat.Visualizer()
    try:
        for command in sent:
            server.window.send(command)
        theirs = server.static_html()
    finally:
        server.window.server_proc.kill()
        server.window.server_proc.wait()
    assert ours == theirs


def test_html_renders_and_animates_in_chromium(browser, files):
    page = browser.new_page()
    requested: list[str] = []

    def only_local(route) -> None:  # the file must not need the network
        requested.append(route.request.url)
        if route.request.url.startswith(("file:", "data:")):
            route.continue_()
        else:
            route.abort()

    page.route("**/*", only_local)
    page.goto((files / "plan.html").as_uri())
    page.wait_for_function("window.viewer && viewer.animator.actions.length > 0", timeout=60_000)
    assert page.evaluate("viewer.animator.duration") == pytest.approx(SIM_END_S, abs=1e-6)
    assert page.evaluate("!!viewer.renderer.getContext()")  # WebGL
    page.evaluate("viewer.animator.pause()")
    shots = []
    for t in (0.0, 0.5):
        page.evaluate(f"viewer.animator.seek({t})")
        page.wait_for_timeout(250)
        shots.append(_pixels(page.locator("canvas").screenshot()))
    start, middle = shots
    # Not blank: a rendered scene has many shades (sky gradient, grid, shaded links).
    assert start.std() > 0.05
    assert len(np.unique((start * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 200
    # The arm moved between the two animation times: a visible part of the frame changed.
    changed = np.abs(start - middle).max(axis=2) > 0.1
    assert changed.mean() > 0.002
    assert all(u.startswith(("file:", "data:")) for u in requested)
    page.close()


def test_ur5_meshes_render_in_chromium(browser, tmp_path):
    """A spatial robot with its own meshes (example-robot-data's UR5 .dae files)."""
    from planner import Problem, solve

    robot = robots.load("ur5")
    plan = solve(Problem(robot, [0, -1, 1, 0, 0, 0], [1, -1.5, 1.5, 0.5, 0.5, 0.5], terms=1, samples=31))
    out = write_html(plan, tmp_path / "ur5.html", fps=10)
    assert out.stat().st_size > 1_000_000  # the seven UR5 meshes are embedded
    page = browser.new_page()
    page.goto(out.as_uri())
    page.wait_for_function("window.viewer && viewer.animator.actions.length > 0", timeout=60_000)
    page.evaluate("viewer.animator.pause(); viewer.animator.seek(0)")
    page.wait_for_timeout(500)
    start = _pixels(page.locator("canvas").screenshot())
    page.evaluate("viewer.animator.seek(0.6)")
    page.wait_for_timeout(250)
    later = _pixels(page.locator("canvas").screenshot())
    page.close()
    assert start.std() > 0.05
    assert (np.abs(start - later).max(axis=2) > 0.1).mean() > 0.002


# -- the live server ---------------------------------------------------------------------------


def _start_replay(path: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "planner", "replay", str(path), *extra],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        match = re.search(r"(http://127\.0\.0\.1:\d+/static/)", line)
        if match:
            return proc, match.group(1)
        if not line and proc.poll() is not None:
            break
    proc.kill()
    raise AssertionError(f"replay printed no URL: {proc.stderr.read()}")


def test_live_replay_serves_plays_and_stops(browser, files):
    proc, url = _start_replay(files / "plan.json", "--speed", "0.5")
    try:
        servers = _children(proc.pid)
        assert len(servers) == 1  # meshcat's server process
        with urllib.request.urlopen(url, timeout=10) as response:
            assert response.status == 200
            assert "meshcat" in response.read().decode().lower()
        page = browser.new_page()
        page.goto(url)
        page.wait_for_function(
            "window.viewer && viewer.scene_tree.find(['meshcat','planned']).object", timeout=30_000
        )
        page.wait_for_timeout(300)
        first = _pixels(page.locator("canvas").screenshot())
        moved = 0.0
        for _ in range(8):  # the robot moves in real time; a pass at half speed is 2.4 s + 0.5 s rest
            page.wait_for_timeout(300)
            later = _pixels(page.locator("canvas").screenshot())
            moved = max(moved, float((np.abs(first - later).max(axis=2) > 0.1).mean()))
            if moved > 0.001:
                break
        page.close()
        assert first.std() > 0.05
        assert moved > 0.001
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert not any(_alive(pid) for pid in servers)


def test_live_replay_stops_its_server_on_sigterm(files):
    proc, url = _start_replay(files / "plan.json")
    try:
        servers = _children(proc.pid)
        assert servers
        proc.terminate()
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert not any(_alive(pid) for pid in servers)
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=2)


def test_replay_api_plays_a_set_number_of_loops(shown, capsys):
    before = set(_children(os.getpid()))
    sent = replay(shown, speed=4.0, loops=1)
    # one pass: 1.2 s of motion at 4x plus the 0.5 s rest at 30 poses per second = 24 poses;
    # a loaded machine sends fewer (the pose shown is always the wall-clock one)
    assert 4 <= sent <= 25
    assert "meshcat viewer: http://127.0.0.1:" in capsys.readouterr().out
    assert set(_children(os.getpid())) <= before  # the server is gone


# -- the command line --------------------------------------------------------------------------


def test_cli_replay_html_with_robot_override(files, heavy, capsys, tmp_path):
    out = tmp_path / "heavy.html"
    assert (
        main(["replay", str(files / "plan.json"), "--robot", heavy.source, "--html", str(out), "--fps", "5"])
        == 0
    )
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    html = out.read_text()
    [animation] = [c for c in _commands(html) if c["type"] == "set_animation"]
    assert len(animation["animations"][0]["clip"]["tracks"][0]["keys"]) == 7  # 1.2 s at 5 fps


def test_cli_plan_writes_html(tmp_path, capsys):
    out = tmp_path / "plan.html"
    argv = ["plan", "two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees", "--samples", "31"]
    assert main([*argv, "--html", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    commands = _commands(out.read_text())
    assert any(c["type"] == "set_animation" for c in commands)


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--html", "{out}.txt"], "must end in .html or .htm"),
        (["--replay", "--speed", "-1"], "speed must be a finite number > 0"),
    ],
)
def test_cli_plan_checks_viewing_options_before_solving(option, message, tmp_path, capsys):
    argv = ["plan", "two-link", "--q0", "0", "30", "--qf", "120", "60", "--degrees", "--out", "{out}.json"]
    assert main([a.format(out=tmp_path / "out") for a in argv + option]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fourier-plan: error: ") and message in err
    assert list(tmp_path.iterdir()) == []  # not even the plan: it was never solved


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["replay", "{missing}"], "does not exist"),
        (["replay", "{plan}", "--html", "{out}.txt"], "must end in .html or .htm"),
        (["replay", "{plan}", "--speed", "0"], "speed must be a finite number > 0"),
        (["replay", "{plan}", "--speed", "nan"], "speed must be a finite number > 0"),
        (["replay", "{plan}", "--fps", "0", "--html", "{out}.html"], "fps must be"),
        (["replay", "{plan}", "--robot", "ur5", "--html", "{out}.html"], "unknown joint 'joint1'"),
        (["replay", "{bad}", "--html", "{out}.html"], "'extra.obstacles[0].type' must be one of sphere, box"),
        (["replay", "{plan}", "--html", "{nodir}/x.html"], "does not exist"),
    ],
)
def test_cli_replay_errors(args, message, files, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    doc = load_result(files / "plan.json")
    doc.extra["obstacles"] = [{"type": "cone", "center": [0, 0, 0]}]
    doc.save(bad)
    names = {
        "missing": tmp_path / "missing.json",
        "plan": files / "plan.json",
        "out": tmp_path / "out",
        "bad": bad,
        "nodir": tmp_path / "nodir",
    }
    argv = [a.format(**names) for a in args]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("fourier-plan: error: ") and message in err
    assert len(err.strip().splitlines()) == 1
    assert not list(tmp_path.glob("out*")) and not list(tmp_path.glob(".*.tmp"))
