"""A plan as one self-contained HTML animation (meshcat's own static-HTML export), no network needed.

:func:`write_html` records the scene of :mod:`planner.viz.scene` plus a meshcat
``Animation`` (``fps`` frames per second of motion time) into one file that embeds
meshcat's JavaScript.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner._checks import whole
from planner._files import check_output_path, write_text_atomic
from planner.exceptions import InvalidInputError
from planner.viz.scene import Scene, display_at, import_meshcat, load_scene, scene_of

if TYPE_CHECKING:
    from planner.model.result import Result
    from robots import Robot

DEFAULT_FPS = 30
MAX_FPS = 240
HTML_SUFFIXES = (".html", ".htm")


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


def check_fps(fps: int) -> int:
    """Frames per second, a whole number in 1..MAX_FPS."""
    return whole(fps, "fps", 1, maximum=MAX_FPS, detail=f" of frames per second in 1..{MAX_FPS}")


def animation_times(scene: Scene, fps: int) -> np.ndarray:
    """Frame times [s] from the start to the end of the shown motion, 1/fps apart."""
    frames = int(np.ceil((scene.t_end - scene.t0) * fps - 1e-9)) + 1
    return scene.t0 + np.arange(frames) / fps


def html_document(result: Result, robot: Robot | str | None = None, fps: int = DEFAULT_FPS) -> str:
    """The self-contained HTML page of an animated replay (meshcat's static HTML)."""
    meshcat = import_meshcat()
    from meshcat.animation import Animation

    fps = check_fps(fps)
    scene = scene_of(result, robot)
    vis = meshcat.Visualizer(window=_OfflineWindow())
    shown = load_scene(vis, scene, collisions=False)
    display_at(shown, scene, scene.t0)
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
    path = check_html_path(path)
    write_text_atomic(html_document(result, robot, fps), path)
    return path


def check_html_path(path: str | Path) -> Path:
    """``path`` if it can take the HTML file (.html/.htm in an existing folder), else raise."""
    path = check_output_path(path, "HTML output")
    if path.suffix.lower() not in HTML_SUFFIXES:
        raise InvalidInputError(f"HTML output '{path}' must end in {' or '.join(HTML_SUFFIXES)}")
    return path
