"""``Viewer.animate`` and ``Viewer.play`` take a :class:`robokit.dynamics.Trajectory` directly: its ``q``
every ``traj.dt``, an explicit ``dt`` winning. Read back from the exported page, as in test_viewer_scene
(no browser)."""

from __future__ import annotations

import base64
import re

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from conftest import cached_robot

from robokit import dynamics
from robokit.errors import DimensionError, InvalidArgument
from robokit.viewer import Viewer

_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


def animation_clips(html: str) -> dict[str, dict]:
    """Meshcat path → clip of the one ``set_animation`` command of a static page."""
    commands = [umsgpack.unpackb(base64.b64decode(blob)) for blob in _COMMAND.findall(html)]
    [cmd] = [c for c in commands if c["type"] == "set_animation"]
    return {a["path"]: a["clip"] for a in cmd["animations"]}


@pytest.fixture(scope="module")
def pendulum():
    return cached_robot("planar_double_pendulum")


@pytest.fixture(scope="module")
def fall(pendulum) -> dynamics.Trajectory:
    """The double pendulum released from rest at θ = (1, −0.5) rad: 0.2 s at Δt = 20 ms (11 samples)."""
    th = np.array([1.0, -0.5])
    q0 = np.array([np.cos(th[0]), np.sin(th[0]), np.cos(th[1]), np.sin(th[1])])
    return dynamics.simulate(pendulum, q0, np.zeros(2), None, dt=0.02, duration=0.2)


def test_animate_a_trajectory_keys_its_configurations_every_dt(pendulum, fall):
    assert len(fall) == 11 and fall.success
    with Viewer(pendulum) as viewer:
        anim = viewer.animate(fall)
        from_traj = animation_clips(viewer.static_html())
        np.testing.assert_array_equal(viewer.q, fall.q[0])  # the robot is shown at the first sample
        viewer.animate(fall.q, dt=fall.dt)
        from_array = animation_clips(viewer.static_html())
    assert from_traj == from_array  # the same animation as the explicit call
    assert len(anim.clips) == pendulum.visual_model.ngeoms == len(from_traj)
    data, gdata = pendulum.model.createData(), pendulum.visual_model.createData()
    for k in (0, 5, 10):
        pin.forwardKinematics(pendulum.model, data, fall.q[k])
        pin.updateGeometryPlacements(pendulum.model, data, pendulum.visual_model, gdata)
        for gid, g in enumerate(pendulum.visual_model.geometryObjects):
            clip = from_traj[f"/meshcat/pinocchio/visuals/{g.name}"]
            assert clip["fps"] == pytest.approx(1.0 / fall.dt) == pytest.approx(50.0)
            position = {t["name"]: t for t in clip["tracks"]}[".position"]["keys"]
            assert [key["time"] for key in position] == list(range(len(fall)))
            np.testing.assert_allclose(position[k]["value"], gdata.oMg[gid].translation, atol=1e-12)
    # the pendulum moved: the keyframes are not all the same placement
    tip = from_traj[f"/meshcat/pinocchio/visuals/{pendulum.visual_model.geometryObjects[1].name}"]
    keys = {t["name"]: t for t in tip["tracks"]}[".position"]["keys"]
    assert np.linalg.norm(np.subtract(keys[-1]["value"], keys[0]["value"])) > 0.05


def test_an_explicit_dt_wins(pendulum, fall):
    with Viewer(pendulum) as viewer:
        viewer.animate(fall, dt=0.1)
        clips = animation_clips(viewer.static_html())
        viewer.animate(fall.q[::2], dt=2 * fall.dt)  # a subsampled trajectory, real time kept
        halved = animation_clips(viewer.static_html())
    assert [clip["fps"] for clip in clips.values()] == pytest.approx([10.0] * len(clips))
    assert [clip["fps"] for clip in halved.values()] == pytest.approx([25.0] * len(halved))
    for clip in halved.values():
        position = {t["name"]: t for t in clip["tracks"]}[".position"]["keys"]
        assert len(position) == 6


def test_play_a_trajectory_ends_at_its_last_sample(pendulum, fall):
    with Viewer(pendulum) as viewer:
        viewer.play(fall, dt=0.001)  # blocks ~11 ms instead of 0.2 s
        np.testing.assert_array_equal(viewer.q, fall.q[-1])
        short = dynamics.simulate(pendulum, fall.q[-1], fall.v[-1], None, dt=0.005, duration=0.01)
        viewer.play(short)  # traj.dt = 5 ms: blocks ~15 ms
        np.testing.assert_array_equal(viewer.q, short.q[-1])
    assert not np.allclose(fall.q[-1], fall.q[0])


def test_a_plain_sequence_still_needs_its_dt(pendulum, fall):
    with Viewer(pendulum) as viewer:
        for method in (viewer.animate, viewer.play):
            with pytest.raises(InvalidArgument, match="dt"):
                method(fall.q)
            with pytest.raises(InvalidArgument):
                method(fall, dt=0.0)  # an explicit dt is checked like any other
        np.testing.assert_array_equal(viewer.q, pendulum.q0)  # nothing was shown


def test_a_trajectory_of_another_robot_is_rejected(panda, fall):
    with Viewer(panda) as viewer:
        with pytest.raises(DimensionError):
            viewer.animate(fall)
        with pytest.raises(DimensionError):
            viewer.play(fall)
