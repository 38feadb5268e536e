"""Live replay: meshcat's server on localhost moves the robot in real time until Ctrl-C.

The closed-form trajectory is evaluated at the wall-clock time (times the ``speed``);
each pass rests END_HOLD_S [s] at the final pose before it loops.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys
import threading
import time
from typing import TYPE_CHECKING, TextIO

from planner._checks import real, whole
from planner.viz import server
from planner.viz.html import DEFAULT_FPS, check_fps
from planner.viz.scene import display_at, import_meshcat, load_scene, scene_of

if TYPE_CHECKING:
    from planner.model.result import Result
    from robots import Robot

END_HOLD_S = 0.5  # a live replay rests this long [s] at the final pose before it loops


def check_replay_options(speed: float, loops: int | None) -> float:
    """The playback rate as a float; InvalidInputError for a bad speed or loop count."""
    speed = real(speed, "speed", above=0.0, note=" (1 = real time)")
    whole(loops, "loops", 1, detail=" >= 1 (or None: until Ctrl-C)", optional=True)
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
    """SIGTERM handler: stop like Ctrl-C does."""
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

    Returns the number of poses sent. The server process is stopped on every exit path,
    and ends by itself if this process is killed (:mod:`planner.viz.server`).
    """
    meshcat = import_meshcat()
    speed = check_replay_options(speed, loops)
    fps = check_fps(fps)
    scene = scene_of(result, robot)
    stream = sys.stdout if stream is None else stream
    proc, zmq_url, _ = server.start()  # a server that ends with this process, even a killed one
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own banner
            vis = meshcat.Visualizer(zmq_url=zmq_url)
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    vis.window.server_proc = proc  # what _stop_server ends
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_interrupt) if main else None
    sent = 0
    try:
        shown = load_scene(vis, scene, collisions=True)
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
            display_at(shown, scene, scene.t0 + min(into * speed, span))
            sent += 1
            time.sleep(max(0.0, start + sent / fps - time.monotonic()))
    except KeyboardInterrupt:
        pass
    finally:
        _stop_server(vis)
        if main:
            signal.signal(signal.SIGTERM, previous)
    return sent
