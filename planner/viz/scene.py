"""The meshcat scene of a plan: the robot's own meshes, the end-effector path, obstacles, a simulated motion.

Drawn through Pinocchio's ``MeshcatVisualizer`` (the reduced model of the planned joints);
the overlays follow :mod:`planner.viz.overlays`. Positions in [m], joint values [rad],
times [s]. meshcat is imported only inside the functions that draw.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from planner.exceptions import InvalidInputError
from planner.model.basis import Trajectory
from planner.viz import overlays

if TYPE_CHECKING:
    from planner.model.result import Result
    from robots import Robot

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


def import_meshcat():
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
    """A meshcat Phong material of an 0xRRGGBB colour."""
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
            pose[:3, :3], pose[:3, 3] = ob.rotation(), ob.center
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


def load_scene(vis, scene: Scene, collisions: bool) -> dict:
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


def display_at(shown: dict, scene: Scene, t: float) -> None:
    """Move every shown robot to its pose at time t [s]."""
    for name, viz in shown.items():
        viz.display(scene.robot.configuration(scene.positions(name, np.array([t])))[0])
