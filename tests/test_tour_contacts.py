"""Chapter 5 (part 2) of the tour: every number it prints is computed in the run and agrees with the theory it
quotes; its images are PNGs, its scenes animate the simulations with their force arrows."""

from __future__ import annotations

import io
import itertools
import math
import re

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image as PILImage

from robokit.simulation import Simulator, scenes
from robokit.tour import Chapter
from robokit.tour import chapter5_contacts as ch

_N = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"


@pytest.fixture(scope="module")
def chapter() -> Chapter:
    return ch.build(quick=True)


@pytest.fixture(scope="module")
def text(chapter: Chapter) -> str:
    return "\n".join(chapter.lines)


def _floats(pattern: str, text: str) -> list[float]:
    match = re.search(pattern, text)
    assert match, pattern
    return [float(x) for x in match.groups()]


def _part(text: str, tag: str) -> str:
    """The lines of part ``tag`` ("(a)" … "(g)") up to the next part."""
    start = text.index(f"\n{tag} ")
    nxt = re.search(r"\n\([a-g]\) ", text[start + 1 :])
    return text[start : start + 1 + nxt.start()] if nxt else text[start:]


def test_heading_and_no_nan(chapter: Chapter, text: str) -> None:
    assert chapter.heading == "Chapter 5 — Dynamics (part 2): contact dynamics"
    assert "nan" not in text.lower().split()
    for tag in "abcdefg":
        assert f"\n({tag}) " in text


def test_soft_stable_step_shrinks_like_one_over_root_k(text: str) -> None:
    part = _part(text, "(a)")
    rows = re.findall(r"^\s+(\de\+\d\d)\s+" + r"\s+".join([_N] * 5) + r"\s+(\S+)$", part, re.M)
    assert [float(r[0]) for r in rows] == list(ch.SOFT_STIFFNESSES)
    predicted = [float(r[4]) for r in rows]
    assert all(b < a for a, b in itertools.pairwise(predicted))  # stiffer, shorter
    for _k, omega, _zeta, undamped, bound, corner, measured in rows:
        assert float(bound) <= float(undamped) + 1e-9  # damping lowers the bound
        assert float(omega) == pytest.approx(2e3 / float(undamped), rel=1e-3)  # 2/ω in ms
        if measured != "—":
            assert 0.98 * float(bound) <= float(measured) <= 1.05 * float(corner)
    assert sum(r[6] != "—" for r in rows) == len(ch.SOFT_MEASURED_QUICK)
    (slope,) = _floats(r"where ζ → 0\): " + _N, part)
    assert -0.52 < slope < -0.45


def test_bilateral_routes_agree(text: str) -> None:
    part = _part(text, "(b)")
    diffs = [float(x) for x in re.findall(r"(?:schur|pinocchio|primal_qp|dual_qp) (\S+?)/", part)]
    diffs += [float(x) for x in re.findall(r"(?:schur|pinocchio|primal_qp|dual_qp) \S+?/(\S+?)[,\n]", part)]
    assert len(diffs) == 16 and max(diffs) < 1e-9
    assert part.count("every route converged: True") == 2
    assert "redundant = True" in part
    normals = _floats(r"normal forces (\S+), (\S+), (\S+), (\S+) N", part)
    assert normals == pytest.approx([ch.CUBE_MASS * ch.GRAVITY / 4] * 4, abs=1e-4)
    assert all(float(x) < 1e-12 for x in re.findall(r"max \|ΔG\| = (\S+);", part))


def test_unilateral_solvers_follow_coulomb(text: str) -> None:
    part = _part(text, "(c)")
    rows = re.findall(
        r"^\s+(\w+)\s+" + _N + r" μmg\s+" + _N + r" \(" + _N + r"\)\s+" + _N + r"\s+(\d+)\s+" + _N, part, re.M
    )
    assert len(rows) == 2 * 5
    for solver, _ratio, ax, coulomb, az, iterations, comp in rows:
        if solver == "relaxed_qp":
            continue
        assert float(ax) == pytest.approx(float(coulomb), abs=1e-5)
        assert abs(float(az)) < 1e-8 and float(comp) < 1e-6 and int(iterations) >= 1
    relaxed_slip = next(r for r in rows if r[0] == "relaxed_qp" and float(r[1]) > 1)
    assert float(relaxed_slip[4]) > 0.1  # the relaxation lifts the sliding cube
    assert float(relaxed_slip[2]) < float(relaxed_slip[3])  # and slides it slower than Coulomb


def test_relaxed_gap_grows_with_r(text: str) -> None:
    part = _part(text, "(d)")
    rows = re.findall(r"^\s+(?:\S+ μmg\s+\S+\s+)?(\de-\d\d)\s+" + r"\s+".join([_N] * 5) + "$", part, re.M)
    assert len(rows) == 2 * len(ch.REGULARIZATIONS)
    stick, slide = rows[: len(ch.REGULARIZATIONS)], rows[len(ch.REGULARIZATIONS) :]
    slips = [float(r[2]) / float(r[0]) for r in stick]  # sliding at rest ∝ R
    assert max(slips) / min(slips) < 1.2 and all(float(r[3]) > 0 for r in stick)  # and sinking
    assert all(float(r[4]) > 0.5 for r in slide)  # the lift of a sliding contact, even as R → 0


def test_inverse_dynamics_sway(text: str) -> None:
    part = _part(text, "(e)")
    assert "success True" in part
    (err,) = _floats(r"CoM error ‖c − c\*‖: max " + _N + " mm", part)
    assert 0.0 < err < 2.0
    lo, hi, mg = _floats(r"their sum in \[" + _N + ", " + _N + r"\] N \(m g = " + _N, part)
    assert lo == pytest.approx(mg, rel=0.01) and hi == pytest.approx(mg, rel=0.01)
    (ratio,) = _floats(r"largest ‖λ_T‖/λ_n " + _N, part)
    assert ratio < ch.SOLO_MU
    y_min, y_max = _floats(r"the base's y in \[" + _N + ", " + _N + r"\] cm", part)
    assert y_min < -1.0 < 1.0 < y_max  # it sways


def test_model_comparison_table(text: str) -> None:
    part = _part(text, "(f)")
    rows = {
        m[0].strip(): [float(x) for x in m[1:]]
        for m in re.findall(r"^  ([A-Za-z].{26})\s+" + r"\s+".join([_N] * 7), part, re.M)
    }
    ncp = [v for k, v in rows.items() if k.startswith("NCP")]
    soft = [v for k, v in rows.items() if k.startswith("soft")]
    relaxed = [v for k, v in rows.items() if k.startswith("relaxed")]
    bilateral = rows["bilateral (from touchdown)"]
    assert len(ncp) == 2 and len(soft) == len(relaxed) == 2
    for depth, hop, _end, _x, speed, energy, rise in ncp:
        assert depth < 1e-3 and hop < 1e-3 and rise < 1e-6 and energy < 0.0 and speed < 1e-6
    for depth, *_ in soft:
        assert depth > 0.1  # the springs let it sink [mm]
    assert soft[0][0] > soft[1][0]  # deeper for the softer one
    assert bilateral[3] < ncp[0][3] - 0.05  # held from the touchdown: no slide
    assert all(r[1] > 1.0 for r in relaxed)  # the relaxed cube hops
    assert ncp[0][3] == pytest.approx(ncp[1][3], abs=1e-3)  # PGS and ADMM: the same slide


def test_scenes_lines(text: str) -> None:
    part = _part(text, "(g)")
    travel, acceleration = _floats(r"sticks\): down the slope " + _N + r" mm, acceleration " + _N, part)
    assert abs(travel) < 1e-3 and abs(acceleration) < 1e-4
    (delta,) = _floats(r"slides\).*\|Δ\| = " + _N, part)
    assert delta < 1e-3
    assert f"{ch.BOXES} boxes" in part and "success True" in part
    e0, e1 = _floats(r"E from " + _N + " J to " + _N + " J", part)
    assert e1 < e0  # inelastic impacts


def test_images_and_scenes(chapter: Chapter) -> None:
    assert {i.name for i in chapter.images} == {"ch5c_soft_stable_step", "ch5c_model_comparison"}
    for image in chapter.images:
        with PILImage.open(io.BytesIO(image.png)) as png:
            assert png.format == "PNG" and png.size[0] >= 600 and png.size[1] >= 400
    names = [s.name for s in chapter.scenes]
    assert names == [
        "ch5c_solo12_standing",
        "ch5c_drop_slide",
        "ch5c_incline",
        "ch5c_boxes",
        "ch5c_pendulum_wall",
    ]


def test_frames_carry_the_contact_forces() -> None:
    robot, q0, v0 = scenes.cube_drop(height=0.06)
    result = Simulator(robot, dt=2e-3).run(q0, v0, 0.1)
    qs, arrows, dt = ch.frames(result, 0.01)
    assert dt == pytest.approx(0.01) and len(qs) == len(arrows) == len(range(0, len(result), 5))
    np.testing.assert_array_equal(qs[1], result.q[5])
    last = result.contacts[-1]
    np.testing.assert_allclose(arrows[-1][:, :3], last.point)
    # at rest the four corners carry the weight, straight up
    np.testing.assert_allclose(arrows[-1][:, 3:].sum(axis=0), [0.0, 0.0, 9.81], atol=1e-6)


def test_lowest_corner_and_sway() -> None:
    q = np.array([0.0, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0])
    assert ch.lowest_corner(q[None], 0.1)[0] == pytest.approx(0.0)
    tilted = q.copy()
    tilted[3:] = pin.Quaternion(pin.AngleAxis(math.pi / 4, np.array([0.0, 1.0, 0.0])).matrix()).coeffs()
    assert ch.lowest_corner(tilted[None], 0.1)[0] == pytest.approx(0.05 - 0.05 * math.sqrt(2.0))
    t = np.linspace(0.01, 2.5, 50)
    h = 1e-6
    y, dy, ddy = ch.sway(t)
    np.testing.assert_allclose(dy, (ch.sway(t + h)[0] - ch.sway(t - h)[0]) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(ddy, (ch.sway(t + h)[1] - ch.sway(t - h)[1]) / (2 * h), atol=1e-5)
    assert ch.sway(0.0)[0] == ch.sway(0.0)[1] == 0.0  # it starts from rest
    assert np.max(np.abs(y)) == pytest.approx(ch.SWAY_AMPLITUDE, rel=1e-3)
