"""The peer adapters of the benchmarks (robokit.bench.peers): found by importing them, missing ones reported with
the install hint, fake peers run through the ``ik`` topic like real ones, and the URDF surgery they read.

Offline and seeded; no timed assertion. The tests of a real peer run only where it is installed (the
``[peers]`` extra); everything else runs everywhere, with fake adapters written for the test.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import sys
import textwrap
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from robokit import bench, load
from robokit.bench import ik, peers
from robokit.bench.peers import urdf
from robokit.errors import InvalidArgument, RobokitError

IK_PEERS = ("pink", "mink", "roboticstoolbox")


# -- discovery ------------------------------------------------------------------------------------------------


def test_every_peer_has_an_adapter_module_named_with_a_trailing_underscore() -> None:
    for peer, (module, dist) in peers.ADAPTERS.items():
        assert module == f"{peer}_" and dist
        # the module is there whether or not its peer is installed (find_spec does not run it)
        assert importlib.util.find_spec(f"robokit.bench.peers.{module}") is not None, module
    solvers_peers = {peer for peer, _ in ik.PEER_SOLVERS.values()}
    assert solvers_peers == set(IK_PEERS) and set(ik.SOLVERS[-len(ik.PEER_SOLVERS) :]) == set(ik.PEER_SOLVERS)


@pytest.mark.parametrize("peer", sorted(peers.ADAPTERS))
def test_adapter_is_discovered_by_its_import(peer: str) -> None:
    reason = peers.available(peer)
    if reason is None:
        module = peers.adapter(peer)
        assert module.__name__ == f"robokit.bench.peers.{peer}_"
        planning_peers = ("ompl", "pyroboplan")  # robokit bench planning's
        expected = (
            "make_solver" if peer in IK_PEERS else "make_planner" if peer in planning_peers else "dynamics"
        )
        assert callable(getattr(module, expected))
    else:
        assert peers.distribution(peer) in reason and peers.INSTALL_HINT in reason
        with pytest.raises(peers.PeerUnavailable) as info:
            peers.adapter(peer)
        assert isinstance(info.value, ImportError) and isinstance(info.value, RobokitError)
        assert str(info.value) == reason


@pytest.fixture
def without_pink(monkeypatch: pytest.MonkeyPatch) -> None:
    """pink made unimportable (a None entry in sys.modules makes ``import pink`` raise ImportError)."""
    monkeypatch.setitem(sys.modules, "pink", None)
    monkeypatch.delitem(sys.modules, "robokit.bench.peers.pink_", raising=False)


def test_a_missing_peer_says_what_to_install(without_pink: None) -> None:
    reason = peers.available("pink")
    assert reason is not None
    assert reason.startswith("pin-pink is not importable (ModuleNotFoundError: ") or reason.startswith(
        "pin-pink is not importable (ImportError: "
    )
    assert (
        reason.endswith(f"{peers.INSTALL_HINT} to compare")
        and peers.INSTALL_HINT == 'pip install -e ".[peers]"'
    )
    with pytest.raises(peers.PeerUnavailable) as info:
        peers.adapter("pink")
    assert isinstance(info.value.__cause__, ImportError)
    assert peers.skip_reason(info.value) == reason  # the line the benchmarks print


def test_an_unknown_peer_is_an_invalid_argument() -> None:
    for name in ("pinocchio", "pink_", ""):
        with pytest.raises(InvalidArgument, match="unknown peer"):
            peers.adapter(name)
        with pytest.raises(InvalidArgument, match="unknown peer"):
            peers.available(name)


def test_skip_reason_is_one_line() -> None:
    assert peers.skip_reason(RuntimeError("first\nsecond")) == "RuntimeError: first"
    assert peers.skip_reason(peers.PeerUnavailable("no daqp; hint")) == "no daqp; hint"
    assert peers.skip_reason(ValueError()) == "ValueError: "


# -- fake peers ---------------------------------------------------------------------------------------------

FAKE = '''
"""A fake IK peer for the tests: Pinocchio's FK, and a solver that returns the goal or lies."""
import numpy as np
import pinocchio as pin

from robokit.bench.ik import Outcome, Prepared, checked_fk_error


def make_solver(problem, rng, *, mode):
    model, data = problem.robot.model, problem.robot.model.createData()

    def fk(q):
        if mode == "bad_fk":
            return np.eye(4)
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[problem.frame_id].homogeneous

    fk_error = checked_fk_error("fake", problem, fk, rng)
    if mode == "honest":
        return Prepared(lambda i: Outcome(problem.goals[i].copy(), 1, 0, True), "fake_honest = the goals", fk_error)
    # claims success and returns its start: the verdict must not believe it
    return Prepared(lambda i: Outcome(problem.starts[i].copy(), None, None, True), "fake_liar = the starts", fk_error)
'''


@pytest.fixture
def fake_peers(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    """Adapters written for the test in a folder added to the package's path: ``fake`` (an IK peer with three
    modes), ``missing`` (imports a package that does not exist), ``broken`` (a bad import of robokit's)."""
    (tmp_path / "fake_.py").write_text(FAKE)
    (tmp_path / "missing_.py").write_text("import robokit_no_such_peer_package  # noqa: F401\n")
    (tmp_path / "broken_.py").write_text("from robokit.bench.ik import NO_SUCH_NAME  # noqa: F401\n")
    monkeypatch.setattr(peers, "__path__", [*peers.__path__, str(tmp_path)])
    importlib.invalidate_caches()
    for name, dist in (("fake", "fake-peer"), ("missing", "missing-peer"), ("broken", "broken-peer")):
        monkeypatch.setitem(peers.ADAPTERS, name, (f"{name}_", dist))
    yield
    for name in ("fake_", "missing_", "broken_"):
        sys.modules.pop(f"robokit.bench.peers.{name}", None)


def test_fake_adapters_are_discovered(fake_peers: None) -> None:
    assert peers.available("fake") is None and callable(peers.adapter("fake").make_solver)
    reason = peers.available("missing")
    assert reason is not None and reason.startswith("missing-peer is not importable (ModuleNotFoundError: ")
    assert "robokit_no_such_peer_package" in reason and peers.INSTALL_HINT in reason
    # an import error inside robokit is a bug, not a missing peer: it propagates as it is
    with pytest.raises(ImportError, match="NO_SUCH_NAME") as info:
        peers.adapter("broken")
    assert not isinstance(info.value, peers.PeerUnavailable)


def test_fake_peers_run_through_the_ik_topic(
    fake_peers: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """A quick ``ik`` run on 4 Panda targets with the DLS baseline and fake peers: the honest one is counted,
    the liar's claims are not, the one whose FK disagrees and the missing one are skipped with a line each."""
    monkeypatch.setattr(ik, "QUICK_TARGETS", 4)
    monkeypatch.setattr(ik, "ROBOTS", {"panda": ik.ROBOTS["panda"]})
    solvers = {
        "fake_honest": ("fake", {"mode": "honest"}),
        "fake_liar": ("fake", {"mode": "liar"}),
        "fake_bad_fk": ("fake", {"mode": "bad_fk"}),
        "missing": ("missing", {}),
    }
    monkeypatch.setattr(ik, "PEER_SOLVERS", solvers)
    monkeypatch.setattr(ik, "SOLVERS", ("dls", *solvers))
    lines: list[str] = []
    path = tmp_path / "ik.json"
    records = bench.run(["ik"], quick=True, progress=False, echo=lines.append, json_path=str(path))
    by = {str(r["impl"]): r for r in records}
    assert set(by) == {"dls", "fake_honest", "fake_liar"} and all(r["robot"] == "panda" for r in records)
    honest, liar = by["fake_honest"]["metrics"], by["fake_liar"]["metrics"]
    assert isinstance(honest, dict) and isinstance(liar, dict)
    assert honest["success_rate"] == 1.0 and honest["false_claims"] == 0.0 and honest["fk_error"] <= 1e-12
    assert liar["claimed_rate"] == 1.0 and liar["success_rate"] == 0.0 and liar["false_claims"] == 4.0
    assert "iterations_median" not in liar and honest["iterations_median"] == 1.0
    text = "\n".join(lines)
    assert (
        "peer fake_bad_fk skipped (RuntimeError: fake's forward kinematics differs from Pinocchio's" in text
    )
    assert (
        "peer missing skipped (missing-peer is not importable (ModuleNotFoundError: No module named "
        f"'robokit_no_such_peer_package'); {peers.INSTALL_HINT} to compare)"
    ) in text
    assert "fake_honest = the goals" in str(by["dls"]["note"])  # every solver's note in the records' note
    assert "targets on the Panda: not evaluated" in text  # no robokit in this run
    doc = json.loads(path.read_text())
    assert [r["impl"] for r in doc["records"]] == [r["impl"] for r in records]


def test_the_next_problem_set_does_not_depend_on_the_peers_installed(
    fake_peers: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The peers' FK checks draw from generators of their own: the run's generator moves by the same step
    whichever peers are there, so a run with peers and one without solve the same targets."""
    monkeypatch.setattr(ik, "PEER_SOLVERS", {"fake_honest": ("fake", {"mode": "honest"})})
    problem = ik.make_problem("panda", 2, np.random.default_rng(1))
    states = []
    for solvers in (("dls",), ("dls", "fake_honest")):
        monkeypatch.setattr(ik, "SOLVERS", solvers)
        rng = np.random.default_rng(9)
        assert set(ik._solvers(problem, rng)) == set(solvers)
        states.append(rng.integers(2**63, size=4))
    np.testing.assert_array_equal(*states)


# -- the URDF surgery -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "talos"])
def test_chain_urdf_has_pinocchios_kinematics(name: str) -> None:
    """The URDF the peers read (the chain to the frame, locked joints baked in) gives Pinocchio's FK."""
    p = ik.make_problem(name, 3, np.random.default_rng(5))
    root = urdf.chain(p.urdf_path, p.link, p.locked)
    assert not root.findall(".//visual") and not root.findall(".//collision")
    movable = [j.get("name") for j in root.findall("joint") if j.get("type") != "fixed"]
    assert movable == list(p.robot.joint_names[1:])  # on the Panda no finger, on Talos the left arm only
    chain = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    cdata, data = chain.createData(), p.robot.model.createData()
    fid = chain.getFrameId(p.link)
    np.testing.assert_array_equal(chain.lowerPositionLimit, p.robot.model.lowerPositionLimit)
    for q in [*p.goals, *p.starts]:
        pin.framesForwardKinematics(chain, cdata, q)
        pin.framesForwardKinematics(p.robot.model, data, q)
        assert np.max(np.abs(cdata.oMf[fid].homogeneous - data.oMf[p.frame_id].homogeneous)) < 1e-12
    if name == "talos":  # the torso was locked off zero: the bake matters
        assert p.locked["torso_2_joint"] != 0.0


def test_without_joints_drops_the_fingers_only() -> None:
    panda = load("panda")
    root = urdf.without_meshes(str(panda.urdf_path))
    arm = urdf.without_joints(root, ("panda_finger_joint1", "panda_finger_joint2"))
    assert len(root.findall("joint")) == len(arm.findall("joint")) + 2  # the original tree is left alone
    assert {x.get("name") for x in root.findall("link")} - {x.get("name") for x in arm.findall("link")} == {
        "panda_leftfinger",
        "panda_rightfinger",
    }
    model = pin.buildModelFromXML(ET.tostring(arm, encoding="unicode"))
    assert model.nv == 7 and list(model.names) == list(panda.model.names)[:8]


@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_fix_joint_bakes_the_value_into_the_origin(kind: str) -> None:
    xml = textwrap.dedent(
        f"""\
        <robot name="r">
          <link name="a"/><link name="b"/><link name="c"/>
          <joint name="j1" type="{kind}">
            <parent link="a"/><child link="b"/>
            <origin xyz="0.1 -0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="1 2 -2"/>
            <limit lower="-2" upper="2" effort="1" velocity="1"/>
          </joint>
          <joint name="j2" type="revolute">
            <parent link="b"/><child link="c"/><origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
            <limit lower="-2" upper="2" effort="1" velocity="1"/>
          </joint>
        </robot>"""
    )
    full = pin.buildModelFromXML(xml)
    root = ET.fromstring(xml)
    joint = next(j for j in root.findall("joint") if j.get("name") == "j1")
    urdf.fix_joint(joint, 0.7)
    assert joint.get("type") == "fixed" and joint.find("axis") is None and joint.find("limit") is None
    fixed = pin.buildModelFromXML(ET.tostring(root, encoding="unicode"))
    assert fixed.nv == 1
    fd, xd = full.createData(), fixed.createData()
    for q2 in (-1.0, 0.0, 0.4):
        pin.framesForwardKinematics(full, fd, np.array([0.7, q2]))
        pin.framesForwardKinematics(fixed, xd, np.array([q2]))
        a, b = fd.oMf[full.getFrameId("c")], xd.oMf[fixed.getFrameId("c")]
        assert np.max(np.abs(a.homogeneous - b.homogeneous)) < 1e-12


# -- the real peers, where installed ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_panda() -> ik.Problem:
    return ik.make_problem("panda", 3, np.random.default_rng(2))


@pytest.mark.parametrize("solver", sorted(ik.PEER_SOLVERS))
def test_installed_ik_peer_solves_and_is_checked(solver: str, small_panda: ik.Problem) -> None:
    peer, options = ik.PEER_SOLVERS[solver]
    if peers.available(peer) is not None:
        pytest.skip(f"{peer} not installed")
    prepared = peers.adapter(peer).make_solver(small_panda, np.random.default_rng(0), **options)
    assert prepared.note.startswith(f"{solver} = ")
    if prepared.fk_error is not None:
        assert 0.0 <= prepared.fk_error <= ik.FK_TOLERANCE
    model = small_panda.robot.model
    for i, target in enumerate(small_panda.targets):
        out = prepared.solve(i)
        assert out.q.shape == (model.nq,)
        if out.claimed:  # a claim may be false (that is what the benchmark counts), but here it holds
            assert ik.check_solution(model, small_panda.frame_id, target, out.q).within_tolerance


def test_installed_mujoco_agrees_with_pinocchio() -> None:
    if peers.available("mujoco") is not None:
        pytest.skip("mujoco not installed")
    panda = load("panda")
    root = urdf.without_meshes(str(panda.urdf_path))
    mj = peers.adapter("mujoco").dynamics(ET.tostring(root, encoding="unicode"), panda)
    model, data = panda.model, panda.model.createData()
    rng = np.random.default_rng(4)
    for _ in range(3):
        q, v, a = panda.random_configuration(rng), rng.normal(size=model.nv), rng.normal(size=model.nv)
        tau = pin.rnea(model, data, q, v, a).copy()
        assert np.max(np.abs(mj.inverse(q, v, a) - tau)) < 1e-9
        assert np.max(np.abs(mj.forward(q, v, tau) - a)) < 1e-8
