"""``robokit.load`` refuses a malformed URDF with a ModelLoadError naming the file, the line and the element
(issue 11 §5): urdfdom, Pinocchio's parser, would drop the element with a message on stderr only (a massless
link for ``<mass value="abc"/>``) or fail with "does not contain a valid URDF model"."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

import robokit
from robokit import _urdf
from robokit.errors import ModelLoadError

#: A valid two-link arm that uses every element the check reads; each case below breaks one thing in it.
VALID = """<?xml version="1.0"?>
<robot name="arm">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><box size="0.1 0.1 0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision><geometry><cylinder radius="0.05" length="0.1"/></geometry></collision>
  </link>
  <link name="upper">
    <inertial>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <collision><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="upper"/>
    <child link="tool"/>
    <origin xyz="0 0 0.3"/>
  </joint>
</robot>
"""


def write(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def broken(old: str, new: str) -> str:
    assert VALID.count(old) == 1, old
    return VALID.replace(old, new)


def test_the_valid_model_loads_with_its_masses(tmp_path):
    robot = robokit.load(write(tmp_path, VALID))
    assert robot.nq == 1
    # the root link's inertia is the universe's (fixed base), the upper link's is joint 1's
    np.testing.assert_allclose([i.mass for i in robot.model.inertias], [2.0, 1.0])
    assert robot.collision_model.ngeoms == 2 and robot.visual_model.ngeoms == 1
    assert _urdf.urdf_errors(write(tmp_path, VALID)) == []


# (what is broken, the replacement, what the message must name)
CASES = [
    (
        "mass abc",
        ('<mass value="2.0"/>', '<mass value="abc"/>'),
        r"link 'base' > inertial > mass: value='abc'",
    ),
    ("mass empty", ('<mass value="2.0"/>', '<mass value=""/>'), r"link 'base' > inertial > mass: value=''"),
    ("mass nan", ('<mass value="2.0"/>', '<mass value="nan"/>'), r"mass: value='nan' is not a finite"),
    ("mass overflow", ('<mass value="2.0"/>', '<mass value="1e400"/>'), r"mass: value='1e400'"),
    ("mass trailing space", ('<mass value="2.0"/>', '<mass value="2.0 "/>'), r"mass: value='2.0 '"),
    ("mass negative", ('<mass value="2.0"/>', '<mass value="-2"/>'), r"mass: value='-2' is negative"),
    ("mass missing", ('<mass value="2.0"/>', ""), r"link 'base' > inertial: no <mass"),
    ("mass without value", ('<mass value="2.0"/>', "<mass/>"), r"mass: missing attribute value"),
    (
        "inertia abc",
        ('ixx="0.01" ixy="0"', 'ixx="0.0l" ixy="0"'),
        r"link 'base' > inertial > inertia: ixx='0.0l'",
    ),
    ("inertia attribute missing", ('iyy="0.01" iyz="0"', 'iyz="0"'), r"inertia: missing attribute iyy"),
    (
        "inertia missing",
        ('<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>', ""),
        r"no <inertia",
    ),
    (
        "inertial origin",
        ('<origin xyz="0 0 0.05" rpy="0 0 0"/>', '<origin xyz="0 0 0.05" rpy="0 0 x"/>'),
        r"link 'base' > inertial > origin: rpy='0 0 x': 'x' is not a finite number",
    ),
    (
        "visual origin",
        ('<origin xyz="0 0 0.05"/>\n      <geometry>', '<origin xyz="0 0.05"/>\n      <geometry>'),
        r"link 'base' > visual > origin: xyz='0 0.05' has 2 numbers, expected 3",
    ),
    ("box size", ('size="0.1 0.1 0.1"', 'size="0.1 0.1"'), r"visual > geometry > box: size='0.1 0.1' has 2"),
    (
        "box negative",
        ('size="0.1 0.1 0.1"', 'size="0.1 -0.1 0.1"'),
        r"box: size='0.1 -0.1 0.1' has a negative",
    ),
    ("sphere radius", ('radius="0.04"', 'radius="4cm"'), r"link 'upper' > collision > geometry > sphere"),
    ("cylinder length", ('length="0.1"', ""), r"cylinder: missing attribute length"),
    (
        "unknown shape",
        ('<sphere radius="0.04"/>', '<capsule radius="0.04" length="0.1"/>'),
        r"link 'upper' > collision > geometry: unknown shape <capsule>",
    ),
    ("empty geometry", ('<geometry><sphere radius="0.04"/></geometry>', "<geometry/>"), r"no <geometry>"),
    (
        "mesh filename",
        ('<box size="0.1 0.1 0.1"/>', '<mesh scale="1 1 1"/>'),
        r"mesh: missing attribute filename",
    ),
    (
        "mesh scale",
        ('<box size="0.1 0.1 0.1"/>', '<mesh filename="m.stl" scale="1 1 one"/>'),
        r"mesh: scale='1 1 one'",
    ),
    ("colour", ('rgba="0.5 0.5 0.5 1"', 'rgba="grey"'), r"material 'grey' > color: rgba='grey' has 1"),
    (
        "joint origin",
        ('<origin xyz="0 0 0.1" rpy="0 0 0"/>', '<origin xyz="0 0 0,1" rpy="0 0 0"/>'),
        r"joint 'shoulder' > origin: xyz='0 0 0,1'",
    ),
    ("axis", ('<axis xyz="0 1 0"/>', '<axis xyz="0 y 0"/>'), r"joint 'shoulder' > axis: xyz='0 y 0'"),
    (
        "zero axis",
        ('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'),
        r"joint 'shoulder' > axis: xyz is the zero",
    ),
    ("limit lower", ('lower="-1.5"', 'lower="-pi/2"'), r"joint 'shoulder' > limit: lower='-pi/2'"),
    ("limit effort", ('effort="10"', 'effort="ten"'), r"limit: effort='ten'"),
    ("limit velocity missing", ('velocity="2"', ""), r"limit: missing attribute velocity"),
    ("limits reversed", ('lower="-1.5" upper="1.5"', 'lower="1.5" upper="-1.5"'), r"lower=1.5 > upper=-1.5"),
    (
        "no limit",
        ('<limit lower="-1.5" upper="1.5" effort="10" velocity="2"/>', ""),
        r"joint 'shoulder': a revolute joint needs <limit",
    ),
    ("damping", ('damping="0.1"', 'damping="${d}"'), r"joint 'shoulder' > dynamics: damping='\$\{d\}'"),
    ("friction", ('friction="0.0"', 'friction="0.0.0"'), r"dynamics: friction='0.0.0'"),
    ("unknown joint type", ('type="revolute"', 'type="hinge"'), r"joint 'shoulder': unknown type 'hinge'"),
    (
        "joint type missing",
        ('<joint name="wrist" type="fixed">', '<joint name="wrist">'),
        r"joint 'wrist': missing",
    ),
    (
        "missing parent link",
        ('<parent link="upper"/>', '<parent link="uper"/>'),
        r"joint 'wrist' > parent: link 'uper'",
    ),
    (
        "missing child link",
        ('<child link="tool"/>', '<child link="tol"/>'),
        r"joint 'wrist' > child: link 'tol'",
    ),
    ("no parent element", ('<parent link="upper"/>', ""), r"joint 'wrist': no <parent link"),
    ("duplicate link", ('<link name="tool"/>', '<link name="upper"/>'), r"link 'upper': duplicate link name"),
    (
        "duplicate joint",
        ('<joint name="wrist" type="fixed">', '<joint name="shoulder" type="fixed">'),
        r"joint 'shoulder': duplicate joint name \(first defined line \d+\)",
    ),
    (
        "two roots",
        ('<link name="tool"/>', '<link name="tool"/>\n  <link name="stray"/>'),
        r"exactly one root link .* found 2 \('base', 'stray'\)",
    ),
    (
        "child of two joints",
        ('<child link="tool"/>', '<child link="upper"/>'),
        r"joint 'wrist' > child: link 'upper' is already the child of joint 'shoulder'",
    ),
    (
        "disconnected cycle",
        (
            "</robot>",
            '<link name="a"/><link name="b"/>'
            '<joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>'
            '<joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>\n</robot>',
        ),
        r"link 'a': not connected to the root link 'base'",
    ),
    ("robot name", ('<robot name="arm">', "<robot>"), r"robot: missing attribute name"),
]


@pytest.mark.parametrize(("replacement", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_malformed_urdf_raises_naming_the_element(tmp_path, replacement, expected):
    path = write(tmp_path, broken(*replacement))
    with pytest.raises(ModelLoadError) as info:
        robokit.load(path)
    message = str(info.value)
    assert str(path) in message and "malformed URDF" in message
    assert re.search(expected, message), message
    assert re.search(r"line \d+: ", message)


def test_the_line_number_is_that_of_the_element(tmp_path):
    text = broken('<mass value="2.0"/>', '<mass value="abc"/>')
    line = next(i for i, s in enumerate(text.splitlines(), 1) if 'value="abc"' in s)
    with pytest.raises(ModelLoadError, match=rf"line {line}: link 'base' > inertial > mass"):
        robokit.load(write(tmp_path, text))


def test_every_problem_is_listed(tmp_path):
    text = broken('<mass value="2.0"/>', '<mass value="abc"/>').replace('radius="0.04"', 'radius="r"')
    with pytest.raises(ModelLoadError, match="2 problems") as info:
        robokit.load(write(tmp_path, text))
    assert "mass" in str(info.value) and "sphere" in str(info.value)
    strays = "".join(f'<link name="s{i}"/>' for i in range(12))
    many = VALID.replace("</robot>", strays + "</robot>")  # 13 roots: one problem
    assert len(_urdf.urdf_errors(write(tmp_path, many))) == 1
    bad = "".join(f'<link name="m{i}"><inertial><mass value="x"/></inertial></link>' for i in range(10))
    with pytest.raises(ModelLoadError, match=r"21 problems: .*; and 13 more$"):
        robokit.load(write(tmp_path, VALID.replace("</robot>", bad + "</robot>")))  # + 10 more roots


@pytest.mark.parametrize(
    "text",
    [
        "<robot name='x'><link name='a'></robot>",  # mismatched tag
        VALID.replace('<link name="tool"/>', '<link name="tool">'),  # unclosed
        VALID + "<robot name='second'/>",  # junk after the document
        "",  # empty file
        "not xml at all",
    ],
    ids=["mismatched", "unclosed", "two-roots-xml", "empty", "text"],
)
def test_malformed_xml_raises(tmp_path, text):
    path = write(tmp_path, text, "bad.urdf")
    with pytest.raises(ModelLoadError, match=r"bad\.urdf: not well-formed XML: .*line \d+"):
        robokit.load(path)


def test_a_file_that_is_not_a_urdf(tmp_path):
    with pytest.raises(ModelLoadError, match=r"root element of a URDF must be <robot>"):
        robokit.load(write(tmp_path, "<sdf version='1.6'><model name='m'/></sdf>"))
    with pytest.raises(ModelLoadError, match=r"no <link> element"):
        robokit.load(write(tmp_path, "<robot name='empty'/>"))


def test_what_the_check_does_not_foresee_is_raised_with_urdfdoms_words(tmp_path):
    """urdfdom requires k_velocity in a <safety_controller>: the check leaves it to urdfdom, whose message on
    stderr becomes part of the ModelLoadError."""
    text = broken('<dynamics damping="0.1" friction="0.0"/>', '<safety_controller k_position="1"/>')
    assert _urdf.urdf_errors(write(tmp_path, text)) == []
    with pytest.raises(ModelLoadError, match=r"urdfdom: .*k_velocity"):
        robokit.load(write(tmp_path, text))


def test_captured_stderr_keeps_the_errors_and_passes_the_rest_through(capfd):
    with _urdf.captured_stderr() as errors:
        os.write(2, b"Error:   something broke\n         at line 3 in link.cpp\nWarning: just saying\n")
    assert errors == ["something broke"]
    assert "just saying" in capfd.readouterr().err


@pytest.mark.parametrize(
    "number",
    ["1", "-1", "+1.5", ".5", "5.", "1e-3", "1E+3", " 2", "0"],
)
def test_numbers_that_urdfdom_reads_are_accepted(tmp_path, number):
    path = write(tmp_path, broken('<mass value="2.0"/>', f'<mass value="{number}"/>'))
    assert _urdf.urdf_errors(path) == [] or float(number) < 0
    if float(number) >= 0:
        robot = robokit.load(path)
        assert robot.model.inertias[0].mass == float(number)


def test_vectors_may_have_extra_spaces(tmp_path):
    path = write(tmp_path, broken('<axis xyz="0 1 0"/>', '<axis xyz="  0  1 0 "/>'))
    assert _urdf.urdf_errors(path) == []
    robokit.load(path)


def test_robokits_own_models_pass_the_check():
    models = Path(robokit.robot.models_dir())
    for urdf in sorted(models.glob("*.urdf")):
        assert _urdf.urdf_errors(urdf) == [], urdf


def test_every_example_robot_data_urdf_passes_the_check():
    """No false alarm on the URDFs of every example-robot-data loader (the files robokit.load can reach)."""
    from example_robot_data import getModelPath
    from example_robot_data.robots_loader import ROBOTS

    root = getModelPath("panda_description/urdf/panda.urdf")
    checked = 0
    for name, loader in ROBOTS.items():
        if not loader.urdf_filename:
            continue  # SDF models
        path = os.path.join(root, loader.path, loader.urdf_subpath, loader.urdf_filename)
        if not os.path.isfile(path):
            continue
        assert _urdf.urdf_errors(path) == [], name
        checked += 1
    assert checked >= 30


def test_switching_the_free_flyer_of_an_example_robot_data_model_runs_the_check():
    """That path builds the model from the URDF with robokit's own loader (and so with the check)."""
    robot = robokit.load("ur5", free_flyer=True)
    assert robot.nq == 6 + 7
