"""Look at a plan in a browser: a live meshcat replay and a self-contained HTML animation.

Both draw the robot's own visual meshes through Pinocchio's ``MeshcatVisualizer`` (the
reduced model of the planned joints), the path of the end-effector frame, the obstacles
of ``result.extra`` and, when the result carries one, the simulated motion as a second,
translucent robot with its own path (conventions in :mod:`planner.overlays`).

:func:`replay` starts meshcat's server on localhost and moves the robot in real time,
evaluating the closed-form trajectory at the wall-clock time. :func:`write_html` records
the same scene plus a meshcat ``Animation`` into one HTML file that embeds meshcat's
JavaScript (its own static-HTML export), so it opens anywhere without a network.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np
import pinocchio as pin

from planner import overlays
from planner.basis import Trajectory
from planner.exceptions import InvalidInputError

if TYPE_CHECKING:  # robots imports planner.exceptions: avoid the cycle at run time
    from planner.result import Result
    from robots import Robot

DEFAULT_FPS = 30
MAX_FPS = 240
END_HOLD_S = 0.5  # a live replay rests this long [s] at the final pose before it loops
HTML_SUFFIXES = (".html", ".htm")
PLANNED_PATH_COLOUR = 0x1F77B4
SIMULATED_PATH_COLOUR = 0xD62728
SIMULATED_RGBA = (0.85, 0.25, 0.2, 0.35)
OBSTACLE_COLOUR = 0xB03030
OBSTACLE_OPACITY = 0.45
SKELETON_RADIUS_M = 0.03  # links drawn when a robot has no geometry at all [m]
PLANNED, SIMULATED = "planned", "simulated"


@dataclass(frozen=True)
class Scene:
    """What is drawn for one result: the robot, its planned motion and the overlays.

    ``frame`` is the id of the frame whose path is drawn; times are in [s].
    """

    robot: Robot
    trajectory: Trajectory
    frame: int
    obstacles: tuple[overlays.Obstacle, ...]
    simulated: overlays.Simulated | None

    @property
    def t0(self) -> float:
        """Start of the motion [s]."""
        return self.trajectory.t0

    @property
    def t_end(self) -> float:
        """End of what is shown [s]: the plan's final time, or the simulation's if later."""
        end = self.trajectory.tf
        return end if self.simulated is None else max(end, float(self.simulated.t[-1]))

    def motions(self) -> dict[str, np.ndarray]:
        """Joint positions (N, n) [rad] per shown motion at the 200 path-drawing instants."""
        t = np.linspace(self.t0, self.t_end, 200)
        out = {PLANNED: self.trajectory(t)}
        if self.simulated is not None:
            out[SIMULATED] = self.simulated.at(t)
        return out

    def positions(self, name: str, t: np.ndarray) -> np.ndarray:
        """Joint positions (N, n) [rad] of motion ``name`` at times t [s]."""
        if name == SIMULATED and self.simulated is not None:
            return self.simulated.at(t)
        return self.trajectory(t)


def load_robot(result: Result, robot: Robot | str | None = None) -> Robot:
    """The robot of ``result`` (its spec and joints), or ``robot`` (a Robot or a spec) instead."""
    import robots

    if isinstance(robot, robots.Robot):
        loaded = robot
    else:
        spec = result.robot if robot is None else robot
        loaded = robots.load(spec, joints=list(result.joints))
    if tuple(loaded.joints) != tuple(result.joints):
        raise InvalidInputError(
            f"robot '{loaded.name}' plans joints {', '.join(loaded.joints)}; "
            f"the trajectory is for {', '.join(result.joints)}"
        )
    return loaded


def scene_of(result: Result, robot: Robot | str | None = None) -> Scene:
    """Gather and check everything :func:`replay` and :func:`write_html` draw."""
    loaded = load_robot(result, robot)
    extra = result.extra or {}
    return Scene(
        robot=loaded,
        trajectory=result.trajectory,
        frame=overlays.end_effector_frame(loaded.model, extra),
        obstacles=tuple(overlays.obstacles(extra)),
        simulated=overlays.simulated(extra, loaded.n),
    )


def skeleton_geometry(model: pin.Model, frame: int) -> pin.GeometryModel:
    """Spheres at the joints and rods between them, for robots without any geometry."""
    import coal

    geom = pin.GeometryModel()

    def rod(name: str, parent: int, start: np.ndarray, end: np.ndarray) -> None:
        length = float(np.linalg.norm(end - start))
        if length < 1e-9:
            return
        z = np.array([0.0, 0.0, 1.0])
        rotation = pin.Quaternion.FromTwoVectors(z, (end - start) / length).matrix()
        placement = pin.SE3(rotation, 0.5 * (start + end))
        geom.addGeometryObject(
            pin.GeometryObject(name, parent, placement, coal.Cylinder(SKELETON_RADIUS_M, length))
        )

    for j in range(1, model.njoints):
        ball = coal.Sphere(1.5 * SKELETON_RADIUS_M)
        geom.addGeometryObject(pin.GeometryObject(f"joint_{j}", j, pin.SE3.Identity(), ball))
        if model.parents[j] > 0:
            rod(f"link_{j}", model.parents[j], np.zeros(3), model.jointPlacements[j].translation)
    tool = model.frames[frame]
    rod("tool", tool.parentJoint, np.zeros(3), tool.placement.translation)
    for obj in geom.geometryObjects:
        obj.meshColor = np.array([0.55, 0.55, 0.6, 1.0])
    return geom


def _import_meshcat():
    """meshcat, without the pyzmq deprecation warning its server module triggers on import."""
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore", message="zmq.eventloop.ioloop is deprecated", category=DeprecationWarning
        )
        import meshcat
        import meshcat.servers.zmqserver
    return meshcat


def _geometry(robot: Robot, frame: int) -> pin.GeometryModel:
    """The geometry to show: visual, else collision, else a skeleton."""
    for geom in (robot.visual_model, robot.collision_model):
        if geom is not None and geom.ngeoms > 0:
            return geom
    return skeleton_geometry(robot.model, frame)


def _material(colour: int, opacity: float = 1.0):
    import meshcat.geometry as mg

    return mg.MeshPhongMaterial(color=colour, opacity=opacity, transparent=opacity < 1.0)


def _draw_obstacles(vis, obstacles: tuple[overlays.Obstacle, ...]) -> None:
    import meshcat.geometry as mg

    for i, ob in enumerate(obstacles):
        node = vis[f"overlays/obstacles/{i}"]
        material = _material(OBSTACLE_COLOUR, OBSTACLE_OPACITY)
        pose = np.eye(4)
        if isinstance(ob, overlays.Sphere):
            node.set_object(mg.Sphere(ob.radius), material)
            pose[:3, 3] = ob.center
        elif isinstance(ob, overlays.Box):
            node.set_object(mg.Box(ob.size.tolist()), material)
            pose[:3, :3], pose[:3, 3] = ob.rotation, ob.center
        else:  # a capsule: its triangle mesh is already in world coordinates
            vertices, faces = ob.mesh()
            node.set_object(mg.TriangularMeshGeometry(vertices, faces), material)
        node.set_transform(pose)


def _draw_path(vis, name: str, points: np.ndarray, colour: int) -> None:
    import meshcat.geometry as mg

    line = mg.Line(
        mg.PointsGeometry(np.asarray(points, dtype=np.float32).T),
        mg.LineBasicMaterial(color=colour, linewidth=2),
    )
    vis[f"overlays/path/{name}"].set_object(line)


def _aim_camera(vis, scene: Scene) -> None:
    """Orbit around the middle of the drawn paths, from far enough to see them all."""
    points = np.vstack(
        [
            overlays.chain_positions(scene.robot, scene.frame, q).reshape(-1, 3)
            for q in scene.motions().values()
        ]
    )
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    extent = max(float(np.max(hi - lo)), 0.5)
    target = np.eye(4)
    target[:3, 3] = centre
    vis["/Cameras/default"].set_transform(target)
    # The camera's own position is in meshcat's y-up frame: (x, z, -y) of the world.
    vis["/Cameras/default/rotated/<object>"].set_property(
        "position", [0.3 * extent, 1.0 * extent, 0.6 * extent]
    )


def _load(vis, scene: Scene, collisions: bool) -> dict:
    """Put the robot(s), paths and obstacles into meshcat; return the visualizers by motion."""
    from pinocchio.visualize import MeshcatVisualizer

    robot = scene.robot
    geom = _geometry(robot, scene.frame)
    collision = robot.collision_model if collisions else None
    shown = {}
    for name in (PLANNED, SIMULATED) if scene.simulated is not None else (PLANNED,):
        viz = MeshcatVisualizer(robot.model, collision, geom)
        viz.initViewer(viewer=vis)
        colour = list(SIMULATED_RGBA) if name == SIMULATED else None
        viz.loadViewerModel(rootNodeName=name, visual_color=colour)
        shown[name] = viz
    for name, q in scene.motions().items():
        colour = SIMULATED_PATH_COLOUR if name == SIMULATED else PLANNED_PATH_COLOUR
        _draw_path(vis, name, overlays.frame_positions(robot, scene.frame, q), colour)
    _draw_obstacles(vis, scene.obstacles)
    _aim_camera(vis, scene)
    return shown


def _display(shown: dict, scene: Scene, t: float) -> None:
    for name, viz in shown.items():
        viz.display(scene.robot.configuration(scene.positions(name, np.array([t])))[0])


# -- the self-contained HTML file ------------------------------------------------------------


class _OfflineWindow:
    """Stands in for meshcat's ViewerWindow: commands go to an in-process scene tree.

    The scene is kept by meshcat's own server-side bridge (its ``handle_zmq`` builds the
    tree and the static HTML), so the file is exactly what ``Visualizer.static_html()``
    returns, without starting a server process or opening a port.
    """

    def __init__(self) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree
        from meshcat.servers.zmqserver import ZMQWebSocketBridge

        class Bridge(ZMQWebSocketBridge):
            def __init__(self) -> None:  # no sockets, no ioloop: only the scene tree
                self.tree = SceneTree()
                self.websocket_pool = set()
                self.zmq_socket = self
                self.reply = b""

            def send(self, data: bytes) -> None:  # the reply the server would send back
                self.reply = data

        self._pack = umsgpack.packb
        self._bridge = Bridge()

    def send(self, command) -> None:
        data = command.lower()
        frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), self._pack(data)]
        self._bridge.handle_zmq(frames)

    def get_scene(self) -> str:
        self._bridge.handle_zmq([b"get_scene"])
        return self._bridge.reply.decode("utf-8")


def _check_fps(fps: int) -> int:
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or not 1 <= fps <= MAX_FPS:
        raise InvalidInputError(
            f"fps must be a whole number of frames per second in 1..{MAX_FPS}, got {fps!r}"
        )
    return int(fps)


def animation_times(scene: Scene, fps: int) -> np.ndarray:
    """Frame times [s] from the start to the end of the shown motion, 1/fps apart."""
    frames = int(np.ceil((scene.t_end - scene.t0) * fps - 1e-9)) + 1
    return scene.t0 + np.arange(frames) / fps


def html_document(result: Result, robot: Robot | str | None = None, fps: int = DEFAULT_FPS) -> str:
    """The self-contained HTML page of an animated replay (meshcat's static HTML)."""
    meshcat = _import_meshcat()
    from meshcat.animation import Animation

    fps = _check_fps(fps)
    scene = scene_of(result, robot)
    vis = meshcat.Visualizer(window=_OfflineWindow())
    shown = _load(vis, scene, collisions=False)
    _display(shown, scene, scene.t0)
    anim = Animation(default_framerate=fps)
    for i, t in enumerate(animation_times(scene, fps)):
        with anim.at_frame(vis, i) as frame:
            for name, viz in shown.items():
                config = scene.robot.configuration(scene.positions(name, np.array([t])))[0]
                pin.forwardKinematics(viz.model, viz.data, config)
                pin.updateGeometryPlacements(viz.model, viz.data, viz.visual_model, viz.visual_data)
                for gid, obj in enumerate(viz.visual_model.geometryObjects):
                    node = viz.getViewerNodeName(obj, pin.GeometryType.VISUAL)
                    frame[node].set_transform(viz.visual_data.oMg[gid].homogeneous)
    vis.set_animation(anim, play=True, repetitions=float("inf"))
    return vis.static_html()


def write_html(
    result: Result, path: str | Path, robot: Robot | str | None = None, fps: int = DEFAULT_FPS
) -> Path:
    """Write the animated replay as one self-contained HTML file, atomically."""
    from planner.io import write_text_atomic

    path = check_html_path(path)
    write_text_atomic(html_document(result, robot, fps), path)
    return path


def check_html_path(path: str | Path) -> Path:
    """``path`` if it can take the HTML file (.html/.htm in an existing folder), else raise."""
    path = Path(path)
    if path.suffix.lower() not in HTML_SUFFIXES:
        raise InvalidInputError(f"HTML output '{path}' must end in {' or '.join(HTML_SUFFIXES)}")
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise InvalidInputError(f"cannot write '{path}': directory '{directory}' does not exist")
    return path


# -- the live replay ------------------------------------------------------------------------


def check_replay_options(speed: float, loops: int | None) -> float:
    """The playback rate as a float; InvalidInputError for a bad speed or loop count."""
    try:
        speed = float(speed)
    except (TypeError, ValueError):
        raise InvalidInputError(f"speed must be a number > 0, got {speed!r}") from None
    if not (np.isfinite(speed) and speed > 0):
        raise InvalidInputError(f"speed must be a finite number > 0 (1 = real time), got {speed!r}")
    if loops is not None and (
        isinstance(loops, bool) or not isinstance(loops, (int, np.integer)) or loops < 1
    ):
        raise InvalidInputError(f"loops must be a whole number >= 1 (or None: until Ctrl-C), got {loops!r}")
    return speed


def _stop_server(vis) -> None:
    """Close our socket and end meshcat's server process (it runs in its own session)."""
    window = vis.window
    with contextlib.suppress(Exception):
        window.zmq_socket.close(linger=0)
    proc = getattr(window, "server_proc", None)
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def replay(
    result: Result,
    robot: Robot | str | None = None,
    speed: float = 1.0,
    loops: int | None = None,
    fps: int = DEFAULT_FPS,
    stream: TextIO | None = None,
) -> int:
    """Serve the robot on meshcat's local server and play the motion until Ctrl-C.

    Args:
        result: the plan to show.
        robot: a Robot or robot spec overriding the one the result names.
        speed: playback rate; 1 is real time, 2 twice as fast.
        loops: stop after this many passes; None loops until Ctrl-C (or SIGTERM).
        fps: display updates per second of wall-clock time.
        stream: where the viewer's URL is printed (default stdout).

    Returns the number of poses sent. The server process is stopped on every exit path.
    """
    meshcat = _import_meshcat()
    speed = check_replay_options(speed, loops)
    fps = _check_fps(fps)
    scene = scene_of(result, robot)
    stream = sys.stdout if stream is None else stream
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own banner
        vis = meshcat.Visualizer()
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_interrupt) if main else None
    sent = 0
    try:
        shown = _load(vis, scene, collisions=True)
        print(f"meshcat viewer: {vis.url()}", file=stream, flush=True)
        print("playing; press Ctrl-C to stop", file=stream, flush=True)
        span = scene.t_end - scene.t0
        cycle = span / speed + END_HOLD_S  # wall-clock seconds per pass
        start = time.monotonic()
        while True:
            wall = time.monotonic() - start
            if loops is not None and wall >= loops * cycle:
                break
            into = wall % cycle
            _display(shown, scene, scene.t0 + min(into * speed, span))
            sent += 1
            time.sleep(max(0.0, start + sent / fps - time.monotonic()))
    except KeyboardInterrupt:
        pass
    finally:
        _stop_server(vis)
        if main:
            signal.signal(signal.SIGTERM, previous)
    return sent
