"""URDF surgery for the peers: the trees they read, made from the URDF robokit loaded (xml.etree, no peer).

- :func:`without_meshes`: the URDF without ``<visual>`` and ``<collision>`` (the inertias stay): MuJoCo's
  compiler and roboticstoolbox-python would otherwise look for the mesh files.
- :func:`without_joints`: a copy without some leaf joints and their child links (the Panda's fingers, which
  rtb 1.5's ``rne`` and ``ik_LM`` mis-handle).
- :func:`chain`: the kinematic chain from the root link to one link, the joints robokit locked baked into
  fixed joints at their locked value (:func:`fix_joint`), so that a peer solves the same problem as
  robokit's reduced model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

__all__ = ["chain", "fix_joint", "without_joints", "without_meshes"]


def without_meshes(path: str) -> ET.Element:
    """The URDF's tree with every ``<visual>`` and ``<collision>`` removed (the inertias stay)."""
    root = ET.parse(path).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    return root


def without_joints(root: ET.Element, joints: Sequence[str]) -> ET.Element:
    """A copy of the URDF tree without the named joints and their child links (leaves of the tree)."""
    copy = ET.fromstring(ET.tostring(root))
    for joint in [j for j in copy.findall("joint") if j.get("name") in joints]:
        child = joint.find("child")
        copy.remove(joint)
        for link in [
            x for x in copy.findall("link") if child is not None and x.get("name") == child.get("link")
        ]:
            copy.remove(link)
    return copy


def _vector(element: ET.Element | None, key: str, default: str) -> np.ndarray:
    """The attribute ``key`` of ``element`` (``default`` when either is missing) as a float vector."""
    text = element.get(key, default) if element is not None else default
    return np.array([float(x) for x in text.split()])


def fix_joint(joint: ET.Element, value: float) -> None:
    """Turn a 1-DoF URDF ``joint`` into a fixed joint at ``value`` [rad or m], in place: its origin becomes
    origin · exp(value · axis) (a translation along the axis for a prismatic joint)."""
    origin = joint.find("origin")
    xyz, rpy = _vector(origin, "xyz", "0 0 0"), _vector(origin, "rpy", "0 0 0")
    axis = _vector(joint.find("axis"), "xyz", "1 0 0")
    axis = axis / np.linalg.norm(axis)
    M = pin.SE3(pin.rpy.rpyToMatrix(rpy), xyz)
    if joint.get("type") == "prismatic":
        M = M * pin.SE3(np.eye(3), value * axis)
    else:
        M = M * pin.SE3(pin.AngleAxis(value, axis).matrix(), np.zeros(3))
    for child in list(joint):
        if child.tag not in ("parent", "child"):
            joint.remove(child)
    ET.SubElement(
        joint,
        "origin",
        xyz=" ".join(repr(float(x)) for x in M.translation),
        rpy=" ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(M.rotation)),
    )
    joint.set("type", "fixed")


def chain(path: str, end_link: str, locked: Mapping[str, float]) -> ET.Element:
    """The URDF of the kinematic chain from the root link to ``end_link``: only its links (without
    ``<visual>`` and ``<collision>``) and joints, the ``locked`` joints (name → value [rad or m]) made fixed at
    their value. On the Panda the fingers, on Talos the legs, the other arm and the head fall off."""
    root = without_meshes(path)
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}  # type: ignore[union-attr]
    links = {x.get("name"): x for x in root.findall("link")}
    chain_links, chain_joints = [end_link], []
    while chain_links[-1] in joints:
        joint = joints[chain_links[-1]]
        chain_joints.append(joint)
        chain_links.append(joint.find("parent").get("link"))  # type: ignore[union-attr,arg-type]
    out = ET.Element("robot", name=root.get("name", "robot"))
    for name in reversed(chain_links):
        out.append(links[name])
    for joint in reversed(chain_joints):
        out.append(joint)
        if joint.get("name") in locked:
            fix_joint(joint, locked[str(joint.get("name"))])
    return out
