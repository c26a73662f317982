"""Tour, Chapter 6 (robokit.tour.chapter6_planning): its lines carry the numbers of this run and say what they
show (the square vs the torus, Visibility-PRM's fewer nodes, the Panda's certified and re-checked motion, the
claims right as printed, the errata of §6); its images are PNGs; its roadmap scene draws both roadmaps."""

from __future__ import annotations

import io
import re

import numpy as np
import pytest
from PIL import Image as PILImage
from test_tour import _scene_commands

from robokit.tour import Chapter, chapter6_planning
from robokit.viewer import Viewer

_NUMBER = r"([-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"


@pytest.fixture(scope="module")
def chapter() -> Chapter:
    return chapter6_planning.build(quick=True)


@pytest.fixture(scope="module")
def text(chapter: Chapter) -> str:
    return "\n".join(chapter.lines)


def test_heading_and_no_nan(chapter: Chapter, text: str) -> None:
    assert chapter.heading == "Chapter 6 — Motion planning"
    assert "nan" not in text.lower().split()


def test_the_square_is_cut_and_the_torus_is_not(text: str) -> None:
    square, torus = (
        int(x)
        for x in re.search(
            r"C_free has (\d+) components on the square .*?, (\d+) on the torus", text
        ).groups()
    )
    assert square > torus >= 1
    assert "in one component on the square False, on the torus True" in text
    assert re.search(r"revolute joints \(the square\): success False", text)
    length = float(
        re.search(r"continuous joints \(S¹ × S¹, nq = 4, nv = 2\): success True, length " + _NUMBER, text)[1]
    )
    torus_d = float(re.search(r"\d\.\d+ in the square, " + _NUMBER + " on the torus", text)[1])
    assert length == pytest.approx(torus_d, rel=0.5)  # close to the straight distance across the seam
    assert int(re.search(r"crossing the seam (\d+) time", text)[1]) >= 1


def test_visibility_prm_keeps_fewer_nodes_for_the_same_queries(text: str) -> None:
    prm_nodes, solved, queries = (
        int(x) for x in re.search(r"samples, (\d+) nodes and \d+ edges to answer (\d+)/(\d+)", text).groups()
    )
    vis_nodes, vis_solved = (
        int(x) for x in re.search(r"keeps (\d+) nodes .*? answers (\d+)/", text).groups()
    )
    assert solved == queries == vis_solved and vis_nodes < prm_nodes


def test_the_panda_motion_is_certified_shortened_and_rechecked(text: str) -> None:
    raw = float(
        re.search(r"success True in \d+ ms, \d+ nodes, \d+ collision checks, length " + _NUMBER, text)[1]
    )
    short = float(re.search(r"shortcut: \d+ waypoints, length " + _NUMBER, text)[1])
    assert short <= raw + 1e-9
    assert re.search(r"\(\d+ configurations\): collision-free True", text)
    assert re.search(r"the tree drawn from q_start: \d+ nodes", text)


def test_claims_and_errata_lines(text: str) -> None:
    assert "nq = 7 for nv = 6" in text and "places 4 = ⌊n/3⌋" in text
    first, second = (
        float(x)
        for x in re.search(r"\(n log₂ n\) go from " + _NUMBER + r" \(n = 32\) to " + _NUMBER, text).groups()
    )
    assert second < 2 * first  # bounded: O(n log n)
    assert "resolution completeness is weaker" in text and "[remark]" in text and "[error]" in text


def test_images_are_pngs(chapter: Chapter) -> None:
    names = {image.name for image in chapter.images}
    assert {"ch6_cspace_torus", "ch6_samplers", "ch6_c_obstacles", "ch6_no_path", "ch6_cells"} <= names
    for image in chapter.images:
        with PILImage.open(io.BytesIO(image.png)) as png:
            assert png.format == "PNG" and png.size[0] >= 600 and png.size[1] >= 400  # as test_tour's
    assert {s.name for s in chapter.scenes} == {"ch6_roadmaps", "ch6_panda_rrt_connect"}


def test_the_roadmap_scene_draws_both_roadmaps(chapter: Chapter) -> None:
    (scene,) = [s for s in chapter.scenes if s.name == "ch6_roadmaps"]
    with Viewer(scene.robot) as viewer:
        scene.build(viewer)
        commands = _scene_commands(viewer.static_html())
    types = {c["path"]: c["object"]["object"]["type"] for c in commands if c["type"] == "set_object"}
    for name in ("prm", "visibility"):
        assert types[f"/meshcat/robokit/segments/{name}_edges"] == "LineSegments"
        assert types[f"/meshcat/robokit/points/{name}_nodes"] == "Points"


def test_grid_components_glue_the_edges_on_the_torus() -> None:
    free = np.ones((6, 6), dtype=bool)
    free[2, :] = False  # a wall across θ₂ at θ₁ index 2: two components on the square, one on the torus
    assert chapter6_planning.grid_components(free, periodic=False).max() == 2
    assert chapter6_planning.grid_components(free, periodic=True).max() == 1
    free[5, :] = False  # a second wall: two components on the torus too
    assert chapter6_planning.grid_components(free, periodic=True).max() == 2


def test_grow_tree_keeps_certified_edges_and_hand_positions() -> None:
    from robokit.planning import scenes

    scene = scenes.panda_scene()
    space = scene.space()
    q0 = scene.robot.q0.copy()
    nodes, parents = chapter6_planning.grow_tree(space, q0, np.random.default_rng(1), 20, 0.3)
    assert parents[0] == -1 and np.all(parents[1:] >= 0) and np.all(parents[1:] < np.arange(1, len(nodes)))
    for k in range(1, len(nodes)):
        assert space.distance(nodes[parents[k]], nodes[k]) <= 0.3 + 1e-9
        assert space.edge_free(nodes[parents[k]], nodes[k])
    hands = chapter6_planning.hand_positions(scene.robot, nodes)
    assert hands.shape == (len(nodes), 3) and np.all(np.isfinite(hands))
