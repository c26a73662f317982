"""The :class:`Viewer`: a robot in Meshcat, served on 127.0.0.1 only, exportable as a static page.

A :class:`Viewer` starts its own Meshcat server process (:mod:`robokit.viewer.server`), connects a
``meshcat.Visualizer`` to it, and draws the robot with Pinocchio's own ``MeshcatVisualizer``. Both are
attributes (``viewer.vis``, ``viewer.viz``): anything Meshcat or Pinocchio can do stays one attribute away.

Scene layout (Meshcat paths under ``/meshcat``):

- ``pinocchio/visuals/<geometry name>``, ``pinocchio/collisions/<geometry name>``: the robot's geometries,
  placed at ``oMg`` (world placement of each geometry, Pinocchio's ``updateGeometryPlacements``);
- ``pinocchio/frames/<frame name>``: the triads of :meth:`Viewer.show_frames`, placed at ``oMf``;
- ``robokit/markers/<name>``, ``robokit/triads/<name>``, ``robokit/shapes/<name>``, ``robokit/paths/<name>``,
  ``robokit/segments/<name>``, ``robokit/points/<name>``: what :meth:`Viewer.add_marker`,
  :meth:`Viewer.add_triad`, :meth:`Viewer.add_shape`, :meth:`Viewer.add_path`, :meth:`Viewer.add_segments`
  and :meth:`Viewer.add_points` draw, in world coordinates;
- ``robokit/collisions/<k>/...``: the colliding geometries, witness points and normals of
  :meth:`Viewer.show_collisions`.

Nothing opens a browser unless ``open=True``: the viewer works headless (scripts, CI, static HTML export).

Example::

    import robokit
    from robokit.viewer import Viewer

    robot = robokit.load("panda")
    with Viewer(robot) as viewer:
        viewer.display(robot.q0)
        viewer.add_marker("target", [0.5, 0.2, 0.4])
        viewer.save_html("panda.html")   # a self-contained page, viewable offline
"""

from __future__ import annotations

import contextlib
import os
import pathlib
import warnings
import webbrowser
from collections.abc import Iterable, Sequence
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import zmq

from robokit import _validate
from robokit._io import write_text_atomic
from robokit.dynamics.integration import Trajectory
from robokit.errors import DimensionError, InvalidArgument, ViewerError
from robokit.robot import Robot
from robokit.viewer.server import MeshcatServer

with warnings.catch_warnings():  # meshcat 0.3.2 imports zmq.eventloop.ioloop, deprecated since pyzmq 17
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.animation
    import meshcat.geometry as mg
    import meshcat.transformations as tf
    import pinocchio.visualize.meshcat_visualizer as pin_meshcat
    from meshcat.commands import SetAnimation
    from meshcat.visualizer import ViewerWindow
    from pinocchio.visualize import MeshcatVisualizer

#: Seconds a request to the server may take before :class:`ViewerError` (the Panda's static page: ~0.3 s).
REQUEST_TIMEOUT_S = 30.0

#: Meshcat path (relative to ``/meshcat``) of robokit's own objects.
ROBOKIT_GROUP = "robokit"
#: Colour of the force arrows of :meth:`Viewer.animate` and :meth:`Viewer.add_arrow`.
ARROW_COLOR = 0xE8A33C
#: Server-side node that stores the animation of :meth:`Viewer.animate` (see :class:`_SetAnimationLast`).
ANIMATION_NODE = "/robokit-animation"


class _SetAnimationLast:
    """meshcat's ``SetAnimation`` command, stored by the server on its own top-level node.

    The server replays its scene tree (to a browser that connects, and in ``static_html``) root first.
    meshcat stores animations on the root, so the animation starts *before* the objects and their
    transforms arrive, and those later transforms overwrite the animated poses. A top-level node created at
    the first ``animate`` comes after the robot's ``/meshcat`` subtree. The browser ignores the command's
    path (only the tracks' paths matter), so nothing else changes.
    """

    def __init__(self, animation: meshcat.animation.Animation, play: bool, repetitions: int) -> None:
        self.command = SetAnimation(animation, play=play, repetitions=repetitions)

    def lower(self) -> dict[str, Any]:
        return {**self.command.lower(), "path": ANIMATION_NODE}


class _LoopbackWindow(ViewerWindow):
    """meshcat's ``ViewerWindow`` for a server robokit started, with timeouts and a working ``close()``.

    meshcat 0.3.2's window blocks forever when the server does not answer, opens two zmq sockets and leaks
    the first, prints the URL on stdout, and has no ``close`` (``Visualizer.close`` raises AttributeError).
    """

    def __init__(self, zmq_url: str, web_url: str, timeout_s: float = REQUEST_TIMEOUT_S) -> None:
        self.server_proc = None  # the process belongs to a MeshcatServer
        self.zmq_url, self.web_url = zmq_url, web_url
        self._timeout_ms = max(1, int(timeout_s * 1000))
        self.zmq_socket: Any = None
        self.connect_zmq()

    def connect_zmq(self) -> None:
        sock = self.context.socket(zmq.REQ)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.RCVTIMEO, self._timeout_ms)
        sock.setsockopt(zmq.SNDTIMEO, self._timeout_ms)
        sock.connect(self.zmq_url)
        self.zmq_socket = sock

    def _request(self, fn: Any, *args: Any) -> Any:
        if self.zmq_socket is None:
            raise ViewerError("the viewer is closed")
        try:
            return fn(*args)
        except zmq.Again:
            self.close()  # a REQ socket that missed its reply cannot send again: start afresh
            self.connect_zmq()
            raise ViewerError(
                f"the Meshcat server at {self.zmq_url} did not answer within {self._timeout_ms / 1000:g} s"
            ) from None
        except zmq.ZMQError as exc:
            raise ViewerError(f"zmq error talking to the Meshcat server at {self.zmq_url}: {exc}") from exc

    def send(self, command: Any) -> None:
        self._request(super().send, command)

    def get_scene(self) -> str:
        return str(self._request(super().get_scene))

    def get_image(self) -> Any:
        return self._request(super().get_image)

    def wait(self) -> str:
        return str(self._request(super().wait))

    def close(self) -> None:
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None


def _arrow_frames(arrows: Sequence[Any], count: int) -> list[np.ndarray]:
    """``arrows`` checked: one finite (k, 6) array per configuration."""
    if len(arrows) != count:
        raise DimensionError("arrows (one (k, 6) array per configuration)", (count,), (len(arrows),))
    out = []
    for k, F in enumerate(arrows):
        A = _validate._as_float_array(F, f"arrows[{k}]")
        A = A.reshape(0, 6) if A.size == 0 else A
        if A.ndim != 2 or A.shape[1] != 6:
            raise DimensionError(f"arrows[{k}] (rows [origin, vector])", (-1, 6), A.shape)
        _validate.check_finite(A, f"arrows[{k}]")
        out.append(A)
    return out


def _arrow_object(node: Any, color: int) -> None:
    """A unit arrow along the node's +y axis (shaft and head), from the node's origin to y = 1."""
    material = mg.MeshLambertMaterial(color=color)
    node["shaft"].set_object(mg.Cylinder(0.8, 0.012), material)
    node["shaft"].set_transform(tf.translation_matrix([0.0, 0.4, 0.0]))
    node["head"].set_object(mg.Cylinder(0.2, radiusTop=0.0, radiusBottom=0.03), material)
    node["head"].set_transform(tf.translation_matrix([0.0, 0.9, 0.0]))


def _arrow_transform(origin: np.ndarray, vector: np.ndarray) -> tuple[np.ndarray, float]:
    """(T, length): the placement that turns the node's +y axis along ``vector`` at ``origin``."""
    length = float(np.linalg.norm(vector))
    T = np.eye(4)
    T[:3, 3] = origin
    if length > 0.0:
        y = vector / length
        helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        x = np.cross(y, helper)
        x /= np.linalg.norm(x)
        T[:3, :3] = np.column_stack([x, y, np.cross(x, y)])
    return T, length


def _check_name(name: Any, what: str) -> str:
    if not isinstance(name, str) or not name or any(not part for part in name.split("/")):
        raise InvalidArgument(
            f"{what}: expected a non-empty name whose '/'-separated parts are non-empty, received {name!r}"
        )
    return name


def _unpack(qs: Any, dt: Any) -> tuple[Any, Any]:
    """(configurations, step) from a :class:`~robokit.dynamics.Trajectory` (its ``q`` and, unless ``dt`` is
    given, its ``dt``) or from a plain sequence, whose ``dt`` is then required."""
    if isinstance(qs, Trajectory):
        return qs.q, qs.dt if dt is None else dt
    if dt is None:
        raise InvalidArgument(
            "dt: expected the time step [s] between configurations (only a Trajectory carries its own)"
        )
    return qs, dt


def _color(color: Any) -> int:
    return _validate.integer(color, "color (an integer 0xRRGGBB)", minimum=0, maximum=0xFFFFFF)


def _placement(x: Any, name: str) -> np.ndarray:
    """A world placement as a 4×4 homogeneous matrix, from a ``pin.SE3``, a (4, 4) matrix or a (3,) point."""
    if not isinstance(x, pin.SE3) and not hasattr(x, "homogeneous"):
        arr = _validate._as_float_array(x, name)  # real numbers with a shape (ragged rows refused)
        if arr.shape == (3,):
            return tf.translation_matrix(_validate.vector(arr, 3, name))
        return _validate.homogeneous_matrix(arr, name)
    return _validate.homogeneous_matrix(x, name)  # a pin.SE3 or 4×4, its rotation block checked


#: Side [m] and thickness [m] of the square slab that stands for a half-space or a plane on screen.
UNBOUNDED_SIDE, UNBOUNDED_THICKNESS = 4.0, 0.01


def _drawable(shape: Any, M: pin.SE3) -> tuple[Any, pin.SE3]:
    """A finite stand-in for an unbounded shape, with its placement: a half-space {n·x ≤ d} or a plane
    {n·x = d} is drawn as a square slab whose top face lies on n·x = d (Pinocchio's visualizer cannot draw
    a Coal plane with meshcat 0.3.2, and draws half-spaces through the origin whatever d)."""
    if not isinstance(shape, (coal.Halfspace, coal.Plane)):
        return shape, M
    n = np.array(shape.n, dtype=float)
    R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), n).toRotationMatrix()
    slab = coal.Box(UNBOUNDED_SIDE, UNBOUNDED_SIDE, UNBOUNDED_THICKNESS)
    return slab, M * pin.SE3(R, (float(shape.d) - UNBOUNDED_THICKNESS / 2) * n)


def _displayable(gmodel: pin.GeometryModel) -> pin.GeometryModel:
    """``gmodel`` itself, or a copy in which half-spaces and planes are replaced by their slabs (every other
    field of each geometry object, its parent joint and frame, mesh file, scale and colour, is kept)."""
    if not any(isinstance(g.geometry, (coal.Halfspace, coal.Plane)) for g in gmodel.geometryObjects):
        return gmodel
    shown = pin.GeometryModel()
    for g in gmodel.geometryObjects:
        copy = g.copy()
        copy.geometry, copy.placement = _drawable(g.geometry, g.placement)
        shown.addGeometryObject(copy)
    return shown


class Viewer:
    """A robot drawn in Meshcat, served on 127.0.0.1 only (see the module docstring).

    Args:
        robot: the :class:`~robokit.Robot` to draw (its ``model``, ``collision_model``, ``visual_model``).
        open: open the page in the system's web browser (nothing is opened otherwise).
        collision: draw the collision geometry instead of the visual geometry.

    Attributes:
        robot: the robot.
        server: the :class:`~robokit.viewer.server.MeshcatServer` this viewer started (``pid``, URLs).
        vis: the ``meshcat.Visualizer`` connected to it.
        viz: Pinocchio's ``MeshcatVisualizer``; ``viz.data`` is its own ``pin.Data`` (``robot.data`` is left
            untouched).
        q: the configuration displayed last, ``(nq,)``.

    The viewer is a context manager: ``with Viewer(robot) as viewer: ...`` ends the server on exit, also
    when the body raises. :meth:`close` does the same; so do garbage collection and interpreter exit.

    Raises:
        ViewerError: the server could not start or does not answer.
    """

    def __init__(self, robot: Robot, *, open: bool = False, collision: bool = False) -> None:
        self.robot = robot
        self.server: MeshcatServer | None = None
        self._window: _LoopbackWindow | None = None
        # (frame ids, axis length) of the last show_frames, for reload
        self._frames: tuple[list[int], float] | None = None
        self.server = MeshcatServer.start()
        try:
            self._window = _LoopbackWindow(self.server.zmq_url, self.server.web_url)
            self.vis = meshcat.Visualizer(window=self._window)
            self.viz = self._visualizer()
            self.viz.initViewer(viewer=self.vis, open=False, loadModel=True)
            if collision:
                self.viz.displayCollisions(True)
                self.viz.displayVisuals(False)
            self.q = np.array(robot.q0, dtype=float)
            self.viz.display(self.q)
            if open:
                webbrowser.open(self.url, new=2)
        except BaseException:
            self.close()
            raise

    def _visualizer(self) -> MeshcatVisualizer:
        r = self.robot
        return MeshcatVisualizer(r.model, _displayable(r.collision_model), _displayable(r.visual_model))

    # -- lifetime -----------------------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._window is None

    def close(self) -> None:
        """Disconnect and end the server process (by its pid). Safe to call more than once."""
        window, self._window = self._window, None
        if window is not None:
            window.close()
        if self.server is not None:
            self.server.stop()

    def __enter__(self) -> Viewer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    def _check_open(self) -> _LoopbackWindow:
        if self._window is None:
            raise ViewerError("the viewer is closed")
        return self._window

    @property
    def url(self) -> str:
        """The page to open in a browser: ``http://127.0.0.1:<port>/static/``."""
        if self.server is None:
            raise ViewerError("the viewer has no server")
        return self.server.web_url

    def __repr__(self) -> str:
        state = "closed" if self.closed else self.url
        return f"Viewer({self.robot.name!r}, {state})"

    # -- the robot ----------------------------------------------------------------------------------------
    def display(self, q: Any) -> None:
        """Place every geometry (and the triads of :meth:`show_frames`) at configuration ``q`` ``(nq,)``.

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration: ``q`` is not a configuration of the robot.
        """
        self._check_open()
        q = _validate.configuration(self.robot, q)
        self._follow_placements()
        self.viz.display(q)
        self.q = np.array(q, dtype=float)

    def _follow_placements(self) -> None:
        """The copies of :func:`_displayable` (models with half-spaces or planes) keep the placements they were
        made with: give them the robot's current ones (``set_obstacle_placement`` moves obstacles)."""
        shown_models = (self.viz.visual_model, self.viz.collision_model)
        for shown, source in zip(
            shown_models, (self.robot.visual_model, self.robot.collision_model), strict=True
        ):
            if shown is not source:
                for copy, g in zip(shown.geometryObjects, source.geometryObjects, strict=False):
                    copy.placement = _drawable(g.geometry, g.placement)[1]

    def show_frames(self, frame_names: Sequence[str | int], axis_length: float = 0.1) -> None:
        """Draw a triad (x red, y green, z blue) of ``axis_length`` [m] at each frame; ``[]`` hides them all.

        The triads follow the robot: every :meth:`display` (and :meth:`play`, :meth:`animate`) moves them to
        the frames' world placements ``oMf``.

        Raises:
            FrameNotFound: an unknown frame name (the message lists the closest names).
        """
        self._check_open()
        if isinstance(frame_names, str):
            frame_names = [frame_names]
        ids = [self.robot.frame_id(name) for name in frame_names]
        length = _validate.scalar(axis_length, "axis_length", positive=True)
        if not ids:
            self.viz.displayFrames(False)
            self._frames = None
            return
        self.viz.displayFrames(True, frame_ids=ids, axis_length=length)
        self._frames = (ids, length)
        self.viz.display(self.q)

    def play(self, qs: Any, *, dt: float | None = None) -> None:
        """Show the configurations ``qs`` ``(T, nq)`` one after the other, ``dt`` [s] apart, in the live page.

        ``qs`` may be a :class:`robokit.dynamics.Trajectory`: its ``q`` is played every ``traj.dt`` unless
        ``dt`` is given. Blocks for about ``T·dt`` seconds. The exported page does not keep this motion: use
        :meth:`animate`.
        """
        self._check_open()
        qs, dt = _unpack(qs, dt)
        traj = self._trajectory(qs)
        step = _validate.scalar(dt, "dt", positive=True)
        self.viz.play(traj, step)
        self.q = traj[-1].copy()

    def animate(
        self,
        qs: Any,
        *,
        dt: float | None = None,
        repetitions: int = 1,
        play: bool = True,
        arrows: Sequence[Any] | None = None,
        arrow_scale: float | None = None,
        arrow_color: int = ARROW_COLOR,
    ) -> meshcat.animation.Animation:
        """Send the configurations ``qs`` ``(T, nq)``, ``dt`` [s] apart, as a Meshcat animation.

        ``qs`` may be a :class:`robokit.dynamics.Trajectory` (``viewer.animate(simulate(...))``): its ``q``,
        keyed every ``traj.dt``; an explicit ``dt`` wins (e.g. with ``traj.q[::k]``, pass ``k·traj.dt``).

        Unlike :meth:`play`, the motion is part of the scene: the live page and the page of :meth:`save_html`
        both play it (``repetitions`` times; the page's "Animations" panel replays and scrubs it). Frame ``k``
        sets the world placement ``oMg(q_k)`` of every displayed geometry and ``oMf(q_k)`` of every triad
        of :meth:`show_frames`. The robot is first displayed at ``qs[0]``. The scene keeps one animation: a
        new call replaces it, :meth:`clear_animation` drops it (a page that is opened or exported later
        replays it and ends at ``qs[-1]``, whatever :meth:`display` showed since).

        ``arrows`` draws vectors that move with the motion (contact forces): one entry per configuration, each
        an array ``(k, 6)`` of rows [origin (3,) [m], vector (3,)] in the world (k may change from frame to
        frame, 0 included), drawn ``arrow_scale`` metres per unit of the vectors (default: the longest vector
        of the whole motion is drawn 0.25 m long) in ``arrow_color``.

        Returns:
            the ``meshcat.animation.Animation`` that was sent.

        Raises:
            DimensionError: ``arrows`` of another length than ``qs``, or an entry not of shape (k, 6).
        """
        window = self._check_open()
        qs, dt = _unpack(qs, dt)
        traj = self._trajectory(qs)
        frames_arrows = None if arrows is None else _arrow_frames(arrows, len(traj))
        fps = 1.0 / _validate.scalar(dt, "dt", positive=True)
        repetitions = _validate.integer(repetitions, "repetitions", minimum=1)
        play = _validate.flag(play, "play")
        viz, model = self.viz, self.robot.model
        data = viz.data
        groups = []
        if viz.display_visuals:
            groups.append((viz.visual_model, viz.visual_data, pin.GeometryType.VISUAL))
        if viz.display_collisions:
            groups.append((viz.collision_model, viz.collision_data, pin.GeometryType.COLLISION))
        frame_ids = list(viz.frame_ids) if getattr(viz, "display_frames", False) else []
        self._follow_placements()
        anim = meshcat.animation.Animation(default_framerate=fps)
        for k, q in enumerate(traj):
            pin.forwardKinematics(model, data, q)
            frame = anim.at_frame(self.vis, k)
            for gmodel, gdata, gtype in groups:
                pin.updateGeometryPlacements(model, data, gmodel, gdata)
                for gid, gobj in enumerate(gmodel.geometryObjects):
                    # rigid part only: the mesh scale stays the one display() set on the node
                    frame[viz.getViewerNodeName(gobj, gtype)].set_transform(gdata.oMg[gid].homogeneous)
            if frame_ids:
                pin.updateFramePlacements(model, data)
                for fid in frame_ids:
                    node = f"{viz.viewerFramesGroupName}/{model.frames[fid].name}"
                    frame[node].set_transform(data.oMf[fid].homogeneous)
        if frames_arrows is not None:
            self._animate_arrows(anim, frames_arrows, arrow_scale, arrow_color)
        self.viz.display(traj[0])
        self.q = traj[0].copy()
        window.send(_SetAnimationLast(anim, play=play, repetitions=repetitions))
        return anim

    def _animate_arrows(
        self, anim: meshcat.animation.Animation, frames: list[np.ndarray], scale: float | None, color: int
    ) -> None:
        """A pool of arrows (as many as the busiest frame needs), keyed per frame; unused ones shrink to 0."""
        longest = max(
            (float(np.max(np.linalg.norm(F[:, 3:], axis=1))) for F in frames if len(F)), default=0.0
        )
        if scale is None:
            scale = 0.25 / longest if longest > 0.0 else 1.0
        scale = _validate.scalar(scale, "arrow_scale", positive=True)
        pool = max(len(F) for F in frames)
        paths = [f"{ROBOKIT_GROUP}/arrows/{j}" for j in range(pool)]
        for path in paths:
            _arrow_object(self.vis[path], _color(color))
        hidden = np.eye(4)
        for k, F in enumerate(frames):
            frame = anim.at_frame(self.vis, k)
            for j, path in enumerate(paths):
                node = frame[path]
                if j < len(F):
                    T, length = _arrow_transform(F[j, :3], F[j, 3:] * scale)
                    size = [1.0, max(length, 1e-9), 1.0]
                else:  # an arrow this frame does not use: shrunk to a point
                    T, size = hidden, [1e-9, 1e-9, 1e-9]
                node.set_transform(T)
                node.set_property("scale", "vector3", size)

    def add_arrow(self, name: str, origin: Any, vector: Any, *, color: int = ARROW_COLOR) -> None:
        """A fixed arrow from the world point ``origin`` ``(3,)`` along ``vector`` ``(3,)`` [m] (a force drawn
        at some scale, a normal). Calling again with the same ``name`` replaces it."""
        self._check_open()
        path = f"{ROBOKIT_GROUP}/arrows/{_check_name(name, 'name')}"
        T, length = _arrow_transform(
            _validate.vector(origin, 3, "origin"), _validate.vector(vector, 3, "vector")
        )
        node = self.vis[path]
        _arrow_object(node, _color(color))
        node.set_transform(T @ np.diag([1.0, max(length, 1e-9), 1.0, 1.0]))

    def clear_animation(self) -> None:
        """Drop the animation of :meth:`animate` (live page and export); the robot stays where it is."""
        window = self._check_open()
        window.send(_SetAnimationLast(meshcat.animation.Animation(), play=False, repetitions=1))

    def _trajectory(self, qs: Any) -> np.ndarray:
        traj = _validate._as_float_array(qs, "qs")
        nq = self.robot.nq
        if traj.ndim != 2 or traj.shape[1] != nq or traj.shape[0] == 0:
            raise DimensionError(
                f"qs (a sequence of T ≥ 1 configurations, shape (T, {nq}); for one configuration use display)",
                (-1, nq),
                traj.shape,
            )
        for k, q in enumerate(traj):
            _validate.configuration(self.robot, q, f"qs[{k}]")
        return traj

    # -- markers and camera -------------------------------------------------------------------------------
    def add_marker(
        self, name: str, placement_or_position: Any, *, radius: float = 0.03, color: int = 0xFF0000
    ) -> None:
        """A sphere of ``radius`` [m] at a world position ``(3,)`` or placement (``pin.SE3``, 4×4): a target.

        Calling again with the same ``name`` replaces the marker (move a target by re-adding it).
        """
        self._check_open()
        path = f"{ROBOKIT_GROUP}/markers/{_check_name(name, 'name')}"
        T = _placement(placement_or_position, "placement_or_position")
        r = _validate.scalar(radius, "radius", positive=True)
        node = self.vis[path]
        node.set_object(mg.Sphere(r), mg.MeshLambertMaterial(color=_color(color)))
        node.set_transform(T)

    def add_triad(self, name: str, placement: Any, scale: float = 0.1) -> None:
        """A fixed triad (x red, y green, z blue) of length ``scale`` [m] at a world placement (``pin.SE3``,
        4×4 or a (3,) position)."""
        self._check_open()
        path = f"{ROBOKIT_GROUP}/triads/{_check_name(name, 'name')}"
        T = _placement(placement, "placement")
        node = self.vis[path]
        node.set_object(mg.triad(_validate.scalar(scale, "scale", positive=True)))
        node.set_transform(T)

    def add_path(self, name: str, points: Any, *, color: int = 0xFF8C00, closed: bool = False) -> None:
        """A polyline through the world points ``points`` ``(N, 3)`` [m], N ≥ 2, in order: a trace (the path
        of a frame's origin, a desired curve). ``closed=True`` also joins the last point to the first.

        Calling again with the same ``name`` replaces it. The line is one pixel wide (WebGL ignores widths).

        Raises:
            DimensionError: ``points`` is not of shape (N, 3) with N ≥ 2. NonFiniteInput: a NaN or inf.
            InvalidArgument: a bad name, colour or ``closed``.
        """
        self._check_open()
        path = f"{ROBOKIT_GROUP}/paths/{_check_name(name, 'name')}"
        P = _validate._as_float_array(points, "points")
        if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 2:
            raise DimensionError("points (N ≥ 2 world points, shape (N, 3))", (-1, 3), P.shape)
        _validate.check_finite(P, "points")
        closed = _validate.flag(closed, "closed")
        rgb = _color(color)
        line = mg.LineLoop if closed else mg.Line
        node = self.vis[path]
        node.set_object(line(mg.PointsGeometry(np.ascontiguousarray(P.T)), mg.LineBasicMaterial(color=rgb)))
        node.set_transform(np.eye(4))

    def add_segments(self, name: str, starts: Any, ends: Any, *, color: int = 0x3C78D8) -> None:
        """Line segments from ``starts[k]`` to ``ends[k]`` (two (N, 3) arrays of world points [m], N ≥ 1), drawn
        as one object: the edges of a roadmap or a tree (§6.4.4, §6.4.5) mapped to the workspace, e.g. the
        end-effector positions of the two nodes of each edge.

        Calling again with the same ``name`` replaces them. The lines are one pixel wide (WebGL ignores
        widths); an edge whose image is not straight (a joint-space segment) is drawn as its chord.

        Raises:
            DimensionError: ``starts`` or ``ends`` is not of shape (N, 3) with N ≥ 1, or their shapes differ.
            NonFiniteInput: a NaN or inf. InvalidArgument: a bad name or colour.
        """
        self._check_open()
        path = f"{ROBOKIT_GROUP}/segments/{_check_name(name, 'name')}"
        A = _validate._as_float_array(starts, "starts")
        B = _validate._as_float_array(ends, "ends")
        if A.ndim != 2 or A.shape[1] != 3 or A.shape[0] < 1:
            raise DimensionError("starts (N ≥ 1 world points, shape (N, 3))", (-1, 3), A.shape)
        if B.shape != A.shape:
            raise DimensionError("ends (one end per start)", A.shape, B.shape)
        _validate.check_finite(A, "starts")
        _validate.check_finite(B, "ends")
        rgb = _color(color)
        vertices = np.empty((2 * len(A), 3))
        vertices[0::2], vertices[1::2] = A, B  # three.js LineSegments: vertex pairs
        geometry = mg.PointsGeometry(np.ascontiguousarray(vertices.T))
        node = self.vis[path]
        node.set_object(mg.LineSegments(geometry, mg.LineBasicMaterial(color=rgb)))
        node.set_transform(np.eye(4))

    def add_points(self, name: str, points: Any, *, color: int = 0x222222, size: float = 0.015) -> None:
        """World points ``points`` (N, 3) [m], N ≥ 1, drawn as square dots of side ``size`` [m] (one object,
        cheap for thousands): the nodes of a roadmap or a tree, samples.

        Calling again with the same ``name`` replaces them.

        Raises:
            DimensionError: ``points`` is not of shape (N, 3) with N ≥ 1. NonFiniteInput: a NaN or inf.
            InvalidArgument: a bad name, colour or size.
        """
        self._check_open()
        path = f"{ROBOKIT_GROUP}/points/{_check_name(name, 'name')}"
        P = _validate._as_float_array(points, "points")
        if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 1:
            raise DimensionError("points (N ≥ 1 world points, shape (N, 3))", (-1, 3), P.shape)
        _validate.check_finite(P, "points")
        rgb = _color(color)
        side = _validate.scalar(size, "size", positive=True)
        node = self.vis[path]
        node.set_object(
            mg.Points(mg.PointsGeometry(np.ascontiguousarray(P.T)), mg.PointsMaterial(size=side, color=rgb))
        )
        node.set_transform(np.eye(4))

    def add_shape(
        self, name: str, shape: Any, placement: Any, *, color: int = 0x4C9BE8, opacity: float = 1.0
    ) -> None:
        """Draw a Coal shape (any of :mod:`robokit.collision.shapes`, a mesh included) at a world placement.

        Calling again with the same ``name`` replaces it. Half-spaces and planes are drawn as a large square.
        """
        self._check_open()
        path = f"{ROBOKIT_GROUP}/shapes/{_check_name(name, 'name')}"
        self._draw_shape(path, shape, _placement(placement, "placement"), color, opacity)

    def _draw_shape(self, path: str, shape: Any, T: np.ndarray, color: int, opacity: float) -> None:
        if not isinstance(shape, coal.CollisionGeometry):
            raise InvalidArgument(f"shape: expected a Coal shape, received {type(shape).__name__}")
        alpha = _validate.scalar(opacity, "opacity", positive=True)
        if alpha > 1.0:
            raise InvalidArgument(f"opacity: expected a number in (0, 1], received {opacity!r}")
        shape, M = _drawable(shape, pin.SE3.Identity())
        if isinstance(shape, coal.BVHModelBase):
            geometry = pin_meshcat.loadMesh(shape)
        else:  # Pinocchio's own tessellation of every Coal primitive
            geometry = self.viz.loadPrimitive(pin.GeometryObject("shape", 0, pin.SE3.Identity(), shape))
        material = mg.MeshLambertMaterial(color=_color(color), opacity=alpha, transparent=alpha < 1.0)
        node = self.vis[path]
        node.set_object(geometry, material)
        node.set_transform(T @ M.homogeneous)

    def show_collisions(
        self,
        pairs: Sequence[Any],
        *,
        color: int = 0xFF2020,
        normal_length: float = 0.1,
        point_radius: float = 0.01,
    ) -> None:
        """Highlight pairs of :func:`robokit.collision.collisions` / ``distances`` / ``distance_to_collision``.

        For each pair (any object with ``geometry_ids``, ``points`` (2, 3) [m] and ``normal`` (3,), like
        :class:`robokit.collision.PairResult`), the two collision geometries are drawn over the robot in
        ``color`` (half transparent) at the configuration shown, the witness points as balls of
        ``point_radius`` [m], joined by a segment, and the normal (from geometry 1 to geometry 2) as a line of
        ``normal_length`` [m] from the first witness point (none when the normal is NaN: two mesh surfaces
        crossing have no direction). A new call replaces the previous highlight;
        ``show_collisions([])`` removes it. The highlight does not follow later :meth:`display` calls.
        """
        self._check_open()
        if hasattr(pairs, "geometry_ids"):
            pairs = [pairs]
        elif isinstance(pairs, (str, bytes)) or not isinstance(pairs, Iterable):
            raise InvalidArgument(
                f"pairs: expected a sequence of robokit.collision.PairResult, received {type(pairs).__name__}"
            )
        length = _validate.scalar(normal_length, "normal_length", positive=True)
        radius = _validate.scalar(point_radius, "point_radius", positive=True)
        rgb = _color(color)
        cmodel = self.robot.collision_model
        checked: list[tuple[tuple[int, ...], np.ndarray, np.ndarray | None]] = []  # all validated first
        for k, pair in enumerate(pairs):
            try:
                ids = tuple(int(i) for i in pair.geometry_ids)
                points, normal = pair.points, pair.normal
            except (AttributeError, TypeError, ValueError) as exc:
                raise InvalidArgument(
                    f"pairs[{k}]: expected a robokit.collision.PairResult, received {type(pair).__name__}"
                ) from exc
            if len(ids) != 2 or any(not 0 <= i < cmodel.ngeoms for i in ids):
                raise InvalidArgument(
                    f"pairs[{k}]: geometry ids {list(ids)} are not two geometries of this robot's collision "
                    f"model (0 … {cmodel.ngeoms - 1})"
                )
            P = _validate.matrix(points, (2, 3), f"pairs[{k}].points")
            n = _validate._as_float_array(normal, f"pairs[{k}].normal")
            if n.shape != (3,):
                raise DimensionError(f"pairs[{k}].normal", (3,), n.shape)
            if np.isnan(
                n
            ).all():  # no direction (two mesh surfaces crossing, PairResult.normal): no normal line
                checked.append((ids, P, None))
            else:
                _validate.check_finite(n, f"pairs[{k}].normal")
                checked.append((ids, P, n))
        group = self.vis[f"{ROBOKIT_GROUP}/collisions"]
        group.delete()
        data, gdata = self.robot.model.createData(), cmodel.createData()
        pin.updateGeometryPlacements(self.robot.model, data, cmodel, gdata, self.q)
        point = mg.MeshLambertMaterial(color=rgb)
        for k, (ids, P, direction) in enumerate(checked):
            for side, gid in enumerate(ids):
                # drawn from Coal's data, whose vertices already carry the mesh scale (no meshScale again)
                self._draw_shape(
                    f"{ROBOKIT_GROUP}/collisions/{k}/geometry{side + 1}",
                    cmodel.geometryObjects[gid].geometry,
                    gdata.oMg[gid].homogeneous,
                    rgb,
                    0.5,
                )
                node = group[f"{k}/point{side + 1}"]
                node.set_object(mg.Sphere(radius), point)
                node.set_transform(tf.translation_matrix(P[side]))
            ends = [P[0], P[1]] if direction is None else [P[0], P[1], P[0], P[0] + length * direction]
            segment = np.stack(ends).T
            group[f"{k}/witness"].set_object(
                mg.LineSegments(mg.PointsGeometry(segment), mg.LineBasicMaterial(color=rgb))
            )

    def reload(self) -> None:
        """Reload the robot's geometry, after :func:`robokit.collision.add_obstacle` or ``remove_obstacle``
        changed ``robot.visual_model`` / ``robot.collision_model``; the configuration shown stays."""
        self._check_open()
        self.vis["pinocchio"].delete()
        visuals, collisions = self.viz.display_visuals, self.viz.display_collisions
        self.viz = self._visualizer()
        self.viz.initViewer(viewer=self.vis, open=False, loadModel=True)
        self.viz.displayCollisions(collisions)
        self.viz.displayVisuals(visuals)
        if self._frames is not None:
            ids, length = self._frames
            self.viz.displayFrames(True, frame_ids=ids, axis_length=length)
        self.viz.display(self.q)

    def remove(self, name: str) -> None:
        """Delete the marker, triad, shape, path, segments or points called ``name`` (nothing happens if there
        is none)."""
        self._check_open()
        name = _check_name(name, "name")
        for group in ("markers", "triads", "shapes", "paths", "segments", "points"):
            self.vis[f"{ROBOKIT_GROUP}/{group}/{name}"].delete()

    def set_camera(self, position: Any, target: Any = (0.0, 0.0, 0.0)) -> None:
        """Look from ``position`` (3,) [m] at ``target`` (3,) [m], both in world (z-up) coordinates.

        Meshcat 0.3.2's orbit controls always aim at the origin of the page, whatever the camera's pivot, so
        the drawing (robot, markers, shapes, grid and axes) is shifted on the page by −target and the camera
        placed at position − target from the origin: on screen the target is in the middle. Coordinates
        given to the viewer's methods stay world coordinates. The camera's offset is expressed in three.js's
        y-up axes, so the world offset (x, y, z) is sent as (x, z, −y).
        """
        self._check_open()
        p = _validate.vector(position, 3, "position")
        t = _validate.vector(target, 3, "target")
        d = p - t
        if not np.linalg.norm(d) > 1e-9:
            raise InvalidArgument("set_camera: position and target coincide")
        shift = tf.translation_matrix(-t)
        for path in ("/meshcat", "/Grid", "/Axes"):
            self.vis[path].set_transform(shift)
        self.vis["/Cameras/default"].set_transform(np.eye(4))
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [d[0], d[2], -d[1]])

    # -- export -------------------------------------------------------------------------------------------
    def static_html(self) -> str:
        """The scene as one self-contained HTML page (three.js and meshes inlined; ~15 MB for the Panda)."""
        self._check_open()
        return str(self.vis.static_html())

    def save_html(self, path: str | os.PathLike[str]) -> pathlib.Path:
        """Write :meth:`static_html` to ``path`` (UTF-8, atomically) and return the absolute path.

        Raises :class:`~robokit.errors.OutputError` when the file cannot be written.
        """
        html = self.static_html()
        return write_text_atomic(pathlib.Path(path).expanduser().resolve(), html)
