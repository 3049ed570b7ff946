"""The BVH reader and writer: real clips, an independent FK, round trips, quirks and errors."""

import functools
import re
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import iksolve as ik
from iksolve.io import bvh as bvh_module
from iksolve.io.bvh import (
    BvhWarning,
    Motion,
    load_bvh,
    load_bvh_model,
    read_bvh,
    save_bvh,
    write_bvh,
)

with warnings.catch_warnings():  # PyGLM 2.8 warns on "import glm", which bvhio uses
    warnings.simplefilter("ignore", PendingDeprecationWarning)
    import bvhio

BVH_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "bvh"
FIXTURES = Path(__file__).resolve().parent / "data" / "bvh"
CMU = ("cmu_12_01_walk", "cmu_01_01_jumps", "cmu_01_03_climb_hang")
CLIPS = (*CMU, "boxing_toes")
FRAMES = {"cmu_12_01_walk": 524, "cmu_01_01_jumps": 2752, "cmu_01_03_climb_hang": 4511,
          "boxing_toes": 3070}
"""boxing_toes.bvh says 'Frames: 3069' but has 3070 complete frame lines: all are kept."""
JOINTS = {"cmu_12_01_walk": 31, "cmu_01_01_jumps": 31, "cmu_01_03_climb_hang": 31,
          "boxing_toes": 21}
END_SITES = {"cmu_12_01_walk": 7, "cmu_01_01_jumps": 7, "cmu_01_03_climb_hang": 7,
             "boxing_toes": 5}
CMU_CHANNELS = ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")

MINIMAL = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Leg
  {
    OFFSET 0 -1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
0 1 0 0 0 0 10 20 30
0 1 0 90 0 0 0 0 45
"""
"""Nine channels, two frames; MOTION is line 16, the frame lines are 19 and 20."""


def clip_path(name: str) -> Path:
    path = BVH_DIR / f"{name}.bvh"
    if not path.is_file():
        pytest.fail(f"shared clip missing: {path}")
    return path


@functools.cache
def clip(name: str) -> tuple[ik.Model, Motion]:
    """A real clip, read once (boxing_toes.bvh warns about its frame count)."""
    if name == "boxing_toes":
        with pytest.warns(BvhWarning, match=r"'Frames: 3069' but the file has 3070"):
            return load_bvh(clip_path(name))
    return load_bvh(clip_path(name))


def write(tmp_path: Path, text: str, name: str = "bad.bvh") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return path


def channel_joints(model: ik.Model) -> list[ik.Node]:
    return [n for n in model.nodes if not n.name.endswith("_end")]


# ----------------------------------------------------------------------------- real clips
@pytest.mark.parametrize("name", CLIPS)
def test_real_clip_structure(name):
    model, motion = clip(name)
    joints = channel_joints(model)
    ends = [n for n in model.nodes if n.name.endswith("_end")]
    assert len(joints) == JOINTS[name]
    assert len(ends) == END_SITES[name]
    assert all(isinstance(n.joint, ik.Channels) for n in joints)
    assert all(isinstance(n.joint, ik.Fixed) and n.joint.nq == 0 for n in ends)
    assert model.name == name
    assert model.joint_names[0] == "Hips"
    assert motion.frames.shape == (FRAMES[name], model.config_size)
    assert motion.frame_count == FRAMES[name]
    assert motion.dof_names == model.dof_names
    assert np.isfinite(motion.frames).all()
    assert np.array_equal(model.rest_pose(), np.zeros(model.config_size))
    fps = 100 if name == "boxing_toes" else 120
    assert motion.frame_time == pytest.approx(1 / fps, rel=1e-4)


@pytest.mark.parametrize("name", CMU)
def test_cmu_dof_names_and_channels(name):
    model, _ = clip(name)
    assert model.config_size == 6 + 3 * 30
    assert model.dof_names[:6] == tuple(f"Hips.{c}" for c in CMU_CHANNELS)
    assert "LeftUpLeg.Zrotation" in model.dof_names
    assert model.nodes[model.frame_index("Hips")].joint.channels == CMU_CHANNELS
    for node in channel_joints(model)[1:]:
        assert node.joint.channels == CMU_CHANNELS[3:], node.name
    for zero in ("LHipJoint", "RHipJoint", "LowerBack", "Neck", "LeftShoulder"):
        assert np.array_equal(model.nodes[model.frame_index(zero)].origin, np.eye(4)), zero
    assert "LeftToeBase_end" in model.joint_names
    hand_end = "LeftHandIndex1_end" if name == "cmu_12_01_walk" else "LFingers_end"
    assert hand_end in model.joint_names


def test_boxing_channels_and_extra_frame():
    model, motion = clip("boxing_toes")
    assert model.dof_names[:6] == ("Hips.Xposition", "Hips.Yposition", "Hips.Zposition",
                                   "Hips.Zrotation", "Hips.Xrotation", "Hips.Yrotation")
    assert "LeftToes.Yrotation" in model.dof_names
    for node in channel_joints(model)[1:]:
        assert node.joint.channels == ("Zrotation", "Xrotation", "Yrotation"), node.name
    bvhio_count = bvhio.readAsBvh(str(clip_path("boxing_toes")), loadKeyFrames=False).FrameCount
    assert bvhio_count == 3069 == motion.frame_count - 1


def test_degrees_become_radians():
    _, motion = clip("cmu_12_01_walk")
    numbers = clip_path("cmu_12_01_walk").read_text().splitlines()[187].split()
    first = np.array(numbers, dtype=float)
    assert np.array_equal(motion.frames[0, :3], first[:3])
    assert np.array_equal(motion.frames[0, 3:], np.deg2rad(first[3:]))


@pytest.mark.parametrize("name", CLIPS)
def test_hierarchy_matches_bvhio(name):
    model, _ = clip(name)
    root = bvhio.readAsBvh(str(clip_path(name)), loadKeyFrames=False).Root
    layout = root.layout()
    assert [j.Name for j, _, _ in layout] == [n.name for n in channel_joints(model)]
    for joint, _, _ in layout:
        node = model.nodes[model.frame_index(joint.Name)]
        assert node.joint.channels == tuple(joint.Channels), joint.Name
        assert np.allclose(node.origin[:3, 3], list(joint.Offset), rtol=0, atol=1e-5)
        if not joint.Children:
            end = model.nodes[model.frame_index(f"{joint.Name}_end")]
            assert model.nodes[end.parent].name == joint.Name
            assert np.allclose(end.origin[:3, 3], list(joint.EndSite), rtol=0, atol=1e-5)


def test_fk_matches_bvhio_world_positions():
    """bvhio works in float32 (PyGLM): agreement to ~1e-6 of the figure's extent."""
    model, motion = clip("cmu_12_01_walk")
    root = bvhio.readAsHierarchy(str(clip_path("cmu_12_01_walk")))
    for frame in (0, 1, 200, 523):
        root.loadPose(frame)
        fk = model.fk(motion.frames[frame])
        theirs = np.array([list(j.PositionWorld) for j, _, _ in root.layout()])
        ours = np.array([fk[j.Name][:3, 3] for j, _, _ in root.layout()])
        extent = np.ptp(ours, axis=0).max()
        assert np.abs(ours - theirs).max() < 1e-6 * extent, frame


# ----------------------------------------------------------------------------- reference FK
def reference_hierarchy(text: str) -> list[tuple[str, int, np.ndarray, list[str]]]:
    """(name, parent, offset, channels) per block, end sites named PARENT_end; no checks."""
    tokens = text.split("MOTION")[0].replace("{", " { ").replace("}", " } ").split()
    blocks: list[tuple[str, int, np.ndarray, list[str]]] = []
    stack: list[int] = []
    i = 1
    while i < len(tokens):
        word = tokens[i]
        if word in ("ROOT", "JOINT", "End"):
            name = f"{blocks[stack[-1]][0]}_end" if word == "End" else tokens[i + 1]
            blocks.append((name, stack[-1] if stack else -1, np.zeros(3), []))
            stack.append(len(blocks) - 1)
            i += 3  # keyword, name or "Site", "{"
        elif word == "OFFSET":
            blocks[stack[-1]][2][:] = [float(t) for t in tokens[i + 1:i + 4]]
            i += 4
        elif word == "CHANNELS":
            count = int(tokens[i + 1])
            blocks[stack[-1]][3].extend(tokens[i + 2:i + 2 + count])
            i += 2 + count
        else:
            assert word == "}", word
            stack.pop()
            i += 1
    return blocks


def reference_frames(text: str) -> np.ndarray:
    """The motion numbers (F, C) in file units, read without iksolve."""
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.strip().startswith("Frame Time"))
    return np.loadtxt(lines[start + 1:], ndmin=2)


def reference_fk(blocks, values: np.ndarray) -> dict[str, np.ndarray]:
    """World transforms: T(offset), then per channel in order, runs of rotation channels as
    one intrinsic (uppercase) scipy Euler rotation in degrees."""
    world: dict[str, np.ndarray] = {}
    names = [b[0] for b in blocks]
    column = 0
    for name, parent, offset, channels in blocks:
        local = np.eye(4)
        local[:3, 3] = offset
        axes, angles = "", []
        for channel in [*channels, "end"]:
            if channel.endswith("rotation"):
                axes += channel[0].upper()
                angles.append(values[column])
                column += 1
                continue
            if axes:
                step = np.eye(4)
                step[:3, :3] = Rotation.from_euler(axes, angles, degrees=True).as_matrix()
                local = local @ step
                axes, angles = "", []
            if channel.endswith("position"):
                step = np.eye(4)
                step["XYZ".index(channel[0]), 3] = values[column]
                local = local @ step
                column += 1
        world[name] = local if parent < 0 else world[names[parent]] @ local
    assert column == len(values)
    return world


@pytest.mark.parametrize("name", CLIPS)
def test_fk_matches_reference(name):
    model, motion = clip(name)
    text = clip_path(name).read_text()
    blocks = reference_hierarchy(text)
    values = reference_frames(text)
    assert [b[0] for b in blocks] == list(model.joint_names)
    assert values.shape == motion.frames.shape
    count = len(values)
    for frame in (0, 1, count // 3, count // 2, count - 1):
        ours = model.fk(motion.frames[frame])
        theirs = reference_fk(blocks, values[frame])
        extent = np.ptp([t[:3, 3] for t in theirs.values()], axis=0).max()
        for joint, transform in theirs.items():
            assert np.abs(ours[joint][:3, 3] - transform[:3, 3]).max() < 1e-9 * extent, joint
            assert np.allclose(ours[joint][:3, :3], transform[:3, :3], rtol=0, atol=1e-9)


def test_fixture_quirks_and_fk():
    """Tabs, glued braces, lower-case keywords, interleaved 6-channel joint mid-chain,
    a 0-channel joint, blank lines and trailing whitespace."""
    path = FIXTURES / "quirks.bvh"
    model, motion = load_bvh(path)
    assert model.joint_names == ("Hips", "Spine", "Prop", "Prop_end", "Marker", "Marker_end")
    assert model.dof_names[6:9] == ("Spine.Xrotation", "Spine.Yrotation", "Spine.Zrotation")
    assert isinstance(model.nodes[4].joint, ik.Fixed)
    assert np.array_equal(model.nodes[0].origin[:3, 3], [1, 2, 3])
    assert motion.frames.shape == (2, 15)
    assert motion.frame_time == 0.5
    text = path.read_text()
    blocks = reference_hierarchy(text.replace("joint", "JOINT").replace("end site", "End Site")
                                 .replace("offset", "OFFSET").replace("channels", "CHANNELS"))
    blocks = [(n, p, o, [c.capitalize() for c in ch]) for n, p, o, ch in blocks]
    values = reference_frames(text)
    for frame in range(2):
        ours = model.fk(motion.frames[frame])
        for joint, transform in reference_fk(blocks, values[frame]).items():
            assert np.allclose(ours[joint], transform, rtol=0, atol=1e-12), joint
    prop_end = model.fk(motion.frames[0])["Prop_end"][:3, 3]
    assert np.allclose(prop_end, [1 + 5, 2 + 10, 3 + 1], rtol=0, atol=1e-12)


# ----------------------------------------------------------------------------- round trips
def assert_same(a: tuple[ik.Model, Motion], b: tuple[ik.Model, Motion]) -> None:
    (model_a, motion_a), (model_b, motion_b) = a, b
    assert model_a.joint_names == model_b.joint_names
    assert model_a.dof_names == model_b.dof_names
    for na, nb in zip(model_a.nodes, model_b.nodes, strict=True):
        assert na.parent == nb.parent, na.name
        assert np.array_equal(na.origin, nb.origin), na.name
        assert type(na.joint) is type(nb.joint), na.name
        assert getattr(na.joint, "channels", ()) == getattr(nb.joint, "channels", ()), na.name
    assert motion_a.frame_time == motion_b.frame_time
    assert motion_a.frames.shape == motion_b.frames.shape
    rotation = model_a.rotational
    deg_a, deg_b = np.rad2deg(motion_a.frames), np.rad2deg(motion_b.frames)
    assert np.abs(deg_a[:, rotation] - deg_b[:, rotation]).max(initial=0) < 1e-6
    assert np.abs(motion_a.frames[:, ~rotation] - motion_b.frames[:, ~rotation]).max(
        initial=0) < 1e-6


@pytest.mark.parametrize("name", CLIPS)
def test_round_trip_real_clips(name, tmp_path):
    original = clip(name)
    target = tmp_path / f"{name}.bvh"
    save_bvh(target, *original)
    again = load_bvh(target)  # no warning: the count is now right
    assert again[0].name == name
    assert_same(original, again)
    assert bvhio.readAsBvh(str(target), loadKeyFrames=False).FrameCount == FRAMES[name]
    assert [p.name for p in tmp_path.iterdir()] == [target.name]


def test_round_trip_is_stable_text():
    once = write_bvh(*read_bvh(MINIMAL))
    assert write_bvh(*read_bvh(once)) == once
    assert "\tOFFSET 0 -1 0\n" in once and "End Site" in once
    assert once.splitlines()[-1] == " ".join(["%.9f"] * 9) % (0, 1, 0, 90, 0, 0, 0, 0, 45)


def test_random_motion_round_trip_to_1e6_degrees():
    model, _ = read_bvh(MINIMAL)
    rng = np.random.default_rng(1)
    frames = rng.uniform(-1e3, 1e3, (50, model.config_size))
    motion = Motion(frames, 1 / 30, model.dof_names)
    assert_same((model, motion), read_bvh(write_bvh(model, motion)))


def test_writer_handles_any_parent_first_order_and_fixed_frames():
    """Nodes not in depth-first order: the file is depth-first and columns follow."""
    eye = np.eye(4)

    def origin(x):
        out = eye.copy()
        out[0, 3] = x
        return out

    nodes = [ik.Node("root", -1, origin(1.0), ik.Channels(["Yrotation", "Xposition"])),
             ik.Node("a", 0, origin(2.0), ik.Fixed()),
             ik.Node("b", 0, origin(3.0), ik.Channels(["Zrotation"])),
             ik.Node("a_child", 1, origin(4.0), ik.Channels(["Xrotation", "Zposition"])),
             ik.Node("tip", 3, origin(5.0), ik.Fixed())]
    model = ik.Model(nodes, name="odd")
    rng = np.random.default_rng(2)
    motion = Motion(rng.uniform(-2, 2, (4, model.config_size)), 0.1)
    text = write_bvh(model, motion)
    assert "JOINT a\n\t{\n\t\tOFFSET 2 0 0\n\t\tCHANNELS 0\n" in text
    back, back_motion = read_bvh(text)
    assert back.joint_names == ("root", "a", "a_child", "a_child_end", "b")
    for q, q_back in zip(motion.frames, back_motion.frames, strict=True):
        ours, theirs = model.fk(q), back.fk(q_back)
        for name in ("root", "a", "a_child", "b"):
            assert np.allclose(ours[name], theirs[name], rtol=0, atol=1e-8), name
        assert np.allclose(ours["tip"], theirs["a_child_end"], rtol=0, atol=1e-8)


def test_zero_frames_and_zero_channels_round_trip():
    model, _ = read_bvh(MINIMAL)
    empty = Motion(np.zeros((0, model.config_size)), 0.04)
    _, back = read_bvh(write_bvh(model, empty))
    assert back.frames.shape == (0, 9)
    still = ik.ModelBuilder("still")
    still.add("only")
    still_model = still.build()
    text = write_bvh(still_model, Motion(np.zeros((3, 0)), 1.0))
    assert "ROOT only\n{\n\tOFFSET 0 0 0\n\tCHANNELS 0\n}\n" in text
    model_0, motion_0 = read_bvh(text)
    assert model_0.joint_names == ("only",) and motion_0.frames.shape == (3, 0)


def test_writer_refuses_what_bvh_cannot_hold():
    ball = ik.ModelBuilder("ball")
    ball.add("root", ik.Ball("xyz"))
    ball_model = ball.build()
    with pytest.raises(ik.ModelError, match="'root'.*Channels and Fixed"):
        write_bvh(ball_model, Motion(np.zeros((1, 3)), 0.1))
    turned = ik.ModelBuilder("turned")
    turned.add("root", ik.Channels(["Xrotation"]))
    turned.add("arm", ik.Channels(["Zrotation"]), parent="root",
               rotation=Rotation.from_euler("z", 30, degrees=True).as_matrix())
    with pytest.raises(ik.ModelError, match="'arm'.*origin rotation"):
        write_bvh(turned.build(), Motion(np.zeros((1, 2)), 0.1))
    spaced = ik.ModelBuilder("spaced")
    spaced.add("left arm", ik.Channels(["Xrotation"]))
    with pytest.raises(ik.ModelError, match="'left arm'.*whitespace"):
        write_bvh(spaced.build(), Motion(np.zeros((1, 1)), 0.1))
    twice = ik.ModelBuilder("twice")
    twice.add("root", ik.Channels(["Xrotation", "xrotation"]))
    with pytest.raises(ik.ModelError, match="'root': repeated channel"):
        write_bvh(twice.build(), Motion(np.zeros((1, 2)), 0.1))
    model, motion = read_bvh(MINIMAL)
    with pytest.raises(ik.InputError, match=r"shape \(F, 9\)"):
        write_bvh(model, Motion(np.zeros((2, 8)), 0.1))
    with pytest.raises(ik.InputError, match="NaN"):
        write_bvh(model, Motion(np.full((2, 9), np.nan), 0.1))
    with pytest.raises(ik.InputError, match="frame_time"):
        write_bvh(model, Motion(motion.frames, -1.0))
    with pytest.raises(ik.InputError, match="dof_names"):
        write_bvh(model, Motion(motion.frames, 0.1, tuple(reversed(model.dof_names))))
    with pytest.raises(ik.InputError, match="2-D"):
        Motion(np.zeros(9), 0.1)


def test_failed_save_leaves_the_old_file(tmp_path, monkeypatch):
    model, motion = read_bvh(MINIMAL)
    target = tmp_path / "keep.bvh"
    save_bvh(target, model, motion)
    before = target.read_bytes()
    real = bvh_module._frame_lines

    def failing(values):
        lines = real(values)
        yield next(lines)
        raise OSError("disk full")

    monkeypatch.setattr(bvh_module, "_frame_lines", failing)
    with pytest.raises(OSError, match="disk full"):
        save_bvh(target, model, Motion(motion.frames + 1.0, 0.5))
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["keep.bvh"]
    with pytest.raises(ik.InputError):
        save_bvh(target, model, Motion(np.zeros((1, 2)), 0.1))
    assert target.read_bytes() == before


# ----------------------------------------------------------------------------- quirks
def test_line_endings_and_whitespace_do_not_matter():
    model, motion = read_bvh(MINIMAL)
    crlf = MINIMAL.replace("\n", "\r\n")
    mixed = "".join(line + ("\r\n" if i % 2 else "\n")
                    for i, line in enumerate(MINIMAL.splitlines()))
    old_mac = MINIMAL.replace("\n", "\r")
    tabs = re.sub(r" +", "\t \t", MINIMAL).replace("\n", " \t\n\n")
    for text in (crlf, mixed, old_mac, tabs):
        assert_same((model, motion), read_bvh(text))
    assert model.joint_names == ("Hips", "Leg", "Leg_end")


def test_line_numbers_count_crlf_and_cr_as_one_break():
    bad = MINIMAL.replace("0 1 0 90", "0 1 0 x90")
    for text in (bad, bad.replace("\n", "\r\n"), bad.replace("\n", "\r\r\n"),
                 bad.replace("\n", "\r")):
        with pytest.raises(ik.FormatError) as err:
            read_bvh(text, "mixed.bvh")
        assert err.value.line == 20
        assert str(err.value).startswith("mixed.bvh:20: ")


def test_real_clip_has_mixed_line_endings():
    data = clip_path("cmu_12_01_walk").read_bytes()
    assert b"\r\n" in data and data.count(b"\n") > data.count(b"\r\n")


def test_frame_count_mismatch_warns_and_keeps_the_frames():
    with pytest.warns(BvhWarning, match=r"<text>:17: 'Frames: 5' but the file has 2"):
        _, motion = read_bvh(MINIMAL.replace("Frames: 2", "Frames: 5"))
    assert motion.frame_count == 2
    with pytest.warns(BvhWarning, match="'Frames: 1' but the file has 2 complete frames"):
        _, motion = read_bvh(MINIMAL.replace("Frames: 2", "Frames: 1"))
    assert motion.frame_count == 2
    with pytest.warns(BvhWarning, match="'Frames: 0' but the file has 2"):
        read_bvh(MINIMAL.replace("Frames: 2", "Frames: 0"))


def test_truncated_last_frame_is_dropped_with_a_warning(tmp_path):
    path = write(tmp_path, MINIMAL.rstrip("\n")[:-3], "cut.bvh")
    with pytest.warns(BvhWarning) as record:
        _, motion = load_bvh(path)
    messages = [str(w.message) for w in record]
    assert any(m.startswith(f"{path}:20: incomplete last frame (8 of 9") for m in messages)
    assert any("'Frames: 2' but the file has 1 complete frames" in m for m in messages)
    assert motion.frames.shape == (1, 9)


def test_repeated_names_are_made_unique_with_a_warning():
    text = MINIMAL.replace("JOINT Leg", "JOINT Hips")
    with pytest.warns(BvhWarning, match=r"'Hips' -> 'Hips#2' \(line 6\)"):
        model, _ = read_bvh(text)
    assert model.joint_names == ("Hips", "Hips#2", "Hips#2_end")
    assert model.dof_names[6] == "Hips#2.Zrotation"
    inner = "    JOINT Leg { OFFSET 0 0 0 End Site { OFFSET 0 0 0 } }\n    End Site"
    clash = MINIMAL.replace("JOINT Leg", "JOINT Leg_end").replace("    End Site", inner)
    model, _ = read_bvh(clash)  # no warning: only end sites are renamed
    assert model.joint_names == ("Hips", "Leg_end", "Leg", "Leg_end#2", "Leg_end_end")
    assert isinstance(model.nodes[2].joint, ik.Fixed)
    two_ends = MINIMAL.replace("    End Site", "    End Site { OFFSET 1 1 1 }\n    End Site")
    model, _ = read_bvh(two_ends)
    assert model.joint_names == ("Hips", "Leg", "Leg_end", "Leg_end#2")


def test_multiple_roots_and_names_with_spaces():
    second = MINIMAL.replace("MOTION", "ROOT Prop Box\n{\nOFFSET 1 0 0\nCHANNELS 1 Yrotation\n}\n"
                             "MOTION").replace(" 30\n", " 30 5\n").replace(" 45\n", " 45 6\n")
    model, motion = read_bvh(second)
    assert model.joint_names[-1] == "Prop Box"
    assert model.nodes[-1].parent == -1
    assert motion.frames[:, -1] == pytest.approx(np.deg2rad([5, 6]))
    with pytest.raises(ik.ModelError, match="'Prop Box'"):
        write_bvh(model, motion)


def test_long_clip_loads_fast(tmp_path):
    text = clip_path("cmu_01_03_climb_hang").read_text()
    head, _, body = text.partition("Frame Time: .0083333\n")
    rows = body.splitlines()
    rows = (rows * 3)[:10_000]
    head = head.replace("Frames: 4511", "Frames: 10000")
    path = write(tmp_path, f"{head}Frame Time: .0083333\n" + "\n".join(rows) + "\n", "long.bvh")
    best = np.inf
    for _ in range(2):
        start = time.perf_counter()
        model, motion = load_bvh(path)
        best = min(best, time.perf_counter() - start)
    assert motion.frames.shape == (10_000, 96)
    assert best < 1.0, f"10,000 frames took {best:.2f} s"
    assert np.array_equal(motion.frames[4511:9022], motion.frames[:4511])


def test_load_bvh_model_and_bom(tmp_path):
    path = tmp_path / "bom.bvh"
    path.write_bytes(b"\xef\xbb\xbf" + MINIMAL.encode())
    model = load_bvh_model(path)
    assert model.name == "bom" and model.config_size == 9


# ----------------------------------------------------------------------------- errors
ERRORS = [
    ("", None, "empty file"),
    ("  \n\t\n", None, "empty file"),
    (MINIMAL.replace("HIERARCHY\n", ""), 1, "missing HIERARCHY"),
    (MINIMAL.split("MOTION")[0], 15, "missing MOTION"),
    ("HIERARCHY\nMOTION\nFrames: 0\nFrame Time: 1\n", 2, "no ROOT"),
    ("HIERARCHY\n", 1, "no ROOT"),
    (MINIMAL.replace("    }\n  }\n", "    }\n"), 2, "joint 'Hips' is not closed"),
    (MINIMAL.replace("    }\n  }\n}\nMOTION", "MOTION"), 10,
     "End Site is not closed: missing '}' before MOTION (line 13)"),
    (MINIMAL.replace("}\nMOTION", "}\n}\nMOTION"), 16, "unbalanced '}'"),
    (MINIMAL.replace("OFFSET 0 -1 0\n    CHANNELS", "OFFSET 0 -1e0x 0\n    CHANNELS"), 8,
     "expected a finite number, got '-1e0x'"),
    (MINIMAL.replace("OFFSET 0 0 0", "OFFSET 0 nan 0"), 4, "got 'nan'"),
    (MINIMAL.replace("OFFSET 0 0 0\n", "OFFSET 0 0\n"), 5, "got 'CHANNELS'"),
    (MINIMAL.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation"),
     9, "CHANNELS 3 lists 2 channel names"),
    (MINIMAL.replace("CHANNELS 3 Zrotation Xrotation", "CHANNELS 2 Zrotation Xrotation"), 9,
     "CHANNELS 2 lists 3"),
    (MINIMAL.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Wrotation Yrotation\n"
                     "    End"), 9, "unknown channel 'Wrotation'"),
    (MINIMAL.replace("CHANNELS 3", "CHANNELS three"), 9, "channel count >= 0, got 'three'"),
    (MINIMAL.replace("CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrotation Zrotation"), 9,
     "repeated channel"),
    (MINIMAL.replace("    CHANNELS 3", "    OFFSET 1 1 1\n    CHANNELS 3"), 9, "second OFFSET"),
    (MINIMAL.replace("OFFSET 0 -1 0\n    }", "OFFSET 0 -1 0\n      CHANNELS 1 Xrotation\n    }"),
     13, "End Site has no CHANNELS"),
    (MINIMAL.replace("      OFFSET 0 -1 0\n    }", "      JOINT X { }\n    }"), 12,
     "unexpected 'JOINT' inside an End Site"),
    (MINIMAL.replace("End Site", "End Sight"), 10, "expected 'End Site'"),
    (MINIMAL.replace("JOINT Leg", "JOINT"), 6, "JOINT needs a name"),
    (MINIMAL.replace("JOINT Leg\n  {", "JOINT Leg\n  OFFSET"), 7, "expected '{' after 'JOINT Leg'"),
    (MINIMAL.replace("    CHANNELS 3", "    SCALE 1\n    CHANNELS 3"), 9,
     "unexpected 'SCALE' in joint 'Leg'"),
    (MINIMAL.replace("ROOT Hips", "JOINT Hips"), 2, "expected ROOT or MOTION"),
    (MINIMAL.replace("MOTION", "MOTION 2"), 16, "unexpected '2' after MOTION"),
    (MINIMAL.replace("Frames: 2\n", ""), 17, "missing 'Frames:'"),
    (MINIMAL.split("Frames")[0], 16, "missing 'Frames:': the file ends"),
    (MINIMAL.replace("Frames: 2", "Frames: -1"), 17, "negative frame count -1"),
    (MINIMAL.replace("Frames: 2", "Frames: 2.5"), 17, "whole number, got '2.5'"),
    (MINIMAL.replace("Frame Time: 0.04\n", ""), 18, "missing 'Frame Time:'"),
    (MINIMAL.split("Frame Time")[0], 17, "missing 'Frame Time:': the file ends"),
    (MINIMAL.replace("Frame Time: 0.04", "Frame Time: -0.04"), 18, "Frame Time: expected"),
    (MINIMAL.replace("Frame Time: 0.04", "Frame Time: fast"), 18, "got 'fast'"),
    (MINIMAL.replace("0 1 0 90", "0 1 0 abc"), 20, "expected a number, got 'abc'"),
    (MINIMAL.replace("0 1 0 90", "0 1 0 nan"), 20, "got 'nan'"),
    (MINIMAL.replace("0 1 0 90", "0 1 0 1e999"), 20, "out of range"),
    (MINIMAL.replace("10 20 30\n", "10 20\n"), 19, "frame has 8 values, but the hierarchy has 9"),
    (MINIMAL.replace(" 45\n", " 45 7\n"), 20, "frame has 10 values"),
    (MINIMAL.replace("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                     "CHANNELS 0").replace("CHANNELS 3 Zrotation Xrotation Yrotation",
                                           "CHANNELS 0"), 19, "the hierarchy has no channels"),
]


@pytest.mark.parametrize(("text", "line", "match"), ERRORS)
def test_malformed_files_name_file_and_line(tmp_path, text, line, match):
    path = write(tmp_path, text)
    with pytest.raises(ik.FormatError, match=re.escape(match)) as err:
        load_bvh(path)
    assert err.value.path == str(path)
    assert err.value.line == line
    where = f"{path}:{line}: " if line is not None else f"{path}: "
    assert str(err.value).startswith(where)


def test_file_errors(tmp_path, monkeypatch):
    with pytest.raises(ik.FormatError, match="no such file"):
        load_bvh(tmp_path / "missing.bvh")
    latin = write(tmp_path, "", "latin.bvh")
    latin.write_bytes(MINIMAL.encode().replace(b"Leg", b"B\xe9in"))
    with pytest.raises(ik.FormatError, match="not UTF-8") as err:
        load_bvh(latin)
    assert err.value.line == 6
    with pytest.raises(ik.InputError, match="str"):
        read_bvh(MINIMAL.encode())  # type: ignore[arg-type]
    monkeypatch.setattr(bvh_module, "MAX_BYTES", 100)
    with pytest.raises(ik.FormatError, match="larger than 100 bytes"):
        load_bvh(write(tmp_path, MINIMAL))
    with pytest.raises(ik.FormatError, match="longer than 100 characters"):
        read_bvh(MINIMAL)


def test_too_many_joints(monkeypatch):
    monkeypatch.setattr(bvh_module, "MAX_JOINTS", 2)
    with pytest.raises(ik.FormatError, match="more than 2 joints") as err:
        read_bvh(MINIMAL, "big.bvh")
    assert err.value.line == 10


def test_every_prefix_fails_cleanly_or_loads():
    """Cutting a valid file anywhere gives a FormatError naming the file, or a (repaired) load."""
    for end in range(0, len(MINIMAL), 5):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", BvhWarning)
            try:
                read_bvh(MINIMAL[:end], "cut.bvh")
            except ik.FormatError as err:
                assert err.path == "cut.bvh"


def test_load_dispatches_bvh():
    model = ik.load(BVH_DIR / "cmu_12_01_walk.bvh")
    assert model.name == "cmu_12_01_walk" and model.config_size == 96
