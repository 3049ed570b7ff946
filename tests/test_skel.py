"""The CSE169 .skel reader and writer, the load() dispatch and the shipped humanoid."""

import math
import os
import string
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import iksolve as ik
from iksolve.io import (
    SkelWarning,
    builtin_names,
    builtin_path,
    load,
    load_skel,
    read_skel,
    save_skel,
    write_skel,
)
from iksolve.io import skel as skel_module

SKEL_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "skel"
FIXTURES = Path(__file__).resolve().parent / "data"
SAMPLE_JOINTS = {"test": 6, "wasp": 23, "dragon": 81, "tube": 2, "wasp_anim": 23}
DEFAULT_BOX = np.array([[-0.1, -0.1, -0.1], [0.1, 0.1, 0.1]])


def sample(name: str) -> Path:
    path = SKEL_DIR / f"{name}.skel"
    if not path.is_file():
        pytest.fail(f"sample file missing: {path}")
    return path


def write(tmp_path: Path, text: str, name: str = "bad.skel") -> Path:
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8"))
    return path


def assert_same_model(a: ik.Model, b: ik.Model, seeds=range(3)) -> None:
    """Same frames, parents, origins, limits, rest values, boxes and FK."""
    assert a.joint_names == b.joint_names
    assert a.dof_names == b.dof_names
    for na, nb in zip(a.nodes, b.nodes, strict=True):
        assert na.parent == nb.parent, na.name
        assert np.array_equal(na.origin, nb.origin), na.name
        assert np.array_equal(na.joint.lower, nb.joint.lower), na.name
        assert np.array_equal(na.joint.upper, nb.joint.upper), na.name
        assert np.array_equal(na.joint.rest, nb.joint.rest), na.name
        box_a = DEFAULT_BOX if na.box is None else na.box
        box_b = DEFAULT_BOX if nb.box is None else nb.box
        assert np.array_equal(box_a, box_b), na.name
    for seed in seeds:
        q = a.random_configuration(seed)
        assert np.array_equal(a.fk_array(q), b.fk_array(q))
    assert np.array_equal(a.fk_array(a.rest_pose()), b.fk_array(b.rest_pose()))


# ----------------------------------------------------------------- the sample files
def test_test_skel_fk_at_rest_pose():
    model = load_skel(sample("test"))
    q = model.rest_pose()
    knee = model.joint_names.index("knee_r")
    assert np.array_equal(q[3 * knee:3 * knee + 3], [-2.0, 0.0, 0.0])
    assert np.array_equal(model.nodes[knee].joint.rest, [-3.0, 1.0, 2.0])
    position = model.fk(q)["knee_r"][:3, 3]
    assert np.allclose(position, [0.0995, -0.6, -0.00998], atol=1e-4)
    assert np.allclose(position, [0.1 * math.cos(0.1), -0.6, -0.1 * math.sin(0.1)], atol=1e-12)
    assert model.joint_names == ("root", "head", "hip_l", "knee_l", "hip_r", "knee_r")
    assert [n.parent for n in model.nodes] == [-1, 0, 0, 2, 0, 4]
    assert np.array_equal(model.nodes[0].box, [[-0.2, -0.3, -0.15], [0.2, 0.3, 0.15]])
    assert np.array_equal(model.nodes[1].box, [[-0.1, 0.0, -0.1], [0.1, 0.2, 0.1]])


def test_unlisted_limits_are_unlimited_and_listed_ones_kept():
    model = load_skel(sample("test"))
    knee = model.joint_names.index("knee_r")
    assert np.array_equal(model.lower[:3 * knee], np.full(3 * knee, -np.inf))
    assert np.array_equal(model.upper[:3 * knee], np.full(3 * knee, np.inf))
    assert np.array_equal(model.lower[3 * knee:], [-2.0, 0.0, 0.0])
    assert np.array_equal(model.upper[3 * knee:], [0.0, 0.0, 0.0])


@pytest.mark.parametrize(("name", "joints"), sorted(SAMPLE_JOINTS.items()))
def test_samples_load(name, joints):
    model = load_skel(sample(name))
    assert model.name == name
    assert len(model.nodes) == joints
    assert model.dof_count == model.config_size == 3 * joints
    root = model.joint_names[0]
    assert model.dof_names[:3] == (f"{root}.x", f"{root}.y", f"{root}.z")
    assert len(set(model.joint_names)) == joints
    for node in model.nodes:
        assert isinstance(node.joint, ik.Ball)
        assert node.joint.order == "xyz" and not node.joint.intrinsic
        assert np.array_equal(node.origin[:3, :3], np.eye(3))
    assert np.isfinite(model.fk_array(model.rest_pose())).all()


def test_every_sample_file_is_known():
    found = {path.stem for path in SKEL_DIR.glob("*.skel")}
    assert found == set(SAMPLE_JOINTS)


def test_dragon_repeated_names_get_suffixes():
    model = load_skel(sample("dragon"))
    names = model.joint_names
    for base in ("knuckle_1_2_right_1", "knuckle_1_3_left_2"):
        first, second, third = (names.index(n) for n in (base, f"{base}#2", f"{base}#3"))
        assert first < second < third
    assert sum("#" in n for n in names) == 16
    assert model.dof_names[3 * names.index("knuckle_1_2_right_1#2")] == "knuckle_1_2_right_1#2.x"


def test_dragon_locked_limits_at_non_zero_values():
    model = load_skel(sample("dragon"))
    assert model.joint_names[0] == "body_1"
    assert model.lower[0] == model.upper[0] == -0.11
    assert model.rest_pose()[0] == -0.11


@pytest.mark.parametrize("name", sorted(SAMPLE_JOINTS))
def test_samples_round_trip(name, tmp_path):
    model = load_skel(sample(name))
    text = write_skel(model)
    again = read_skel(text, "copy.skel")
    assert_same_model(model, again)
    assert write_skel(again) == text
    save_skel(tmp_path / f"{name}.skel", model)
    assert_same_model(model, load_skel(tmp_path / f"{name}.skel"))


def test_written_pose_is_unclamped_and_numbers_repr_exact():
    text = write_skel(load_skel(sample("test")))
    assert "\t\t\tpose -3.0 1.0 2.0\n" in text
    assert "\t\t\trotxlimit -2.0 0.0\n" in text
    assert "rotxlimit" not in text.split("balljoint knee_r")[0]
    assert text.startswith("balljoint root {\n\toffset 0.0 0.0 0.0\n")
    assert text.endswith("\t}\n}\n")


# ----------------------------------------------------------------- tokenizer
def test_glued_braces_and_items_in_any_order():
    model = load_skel(FIXTURES / "glued.skel")
    assert model.joint_names == ("body", "leg_fl", "knee_fl", "tail")
    assert [n.parent for n in model.nodes] == [-1, 0, 1, 0]
    body, leg, knee, tail = model.nodes
    assert np.array_equal(body.origin[:3, 3], [0, 1, 0])
    assert np.array_equal(body.joint.rest, [0.1, 0.2, 0.3])
    assert np.array_equal(leg.origin[:3, 3], [0.2, -0.1, 0.3])
    assert np.array_equal(knee.origin[:3, 3], [0, -0.4, 0])
    assert np.array_equal(knee.box, [[-0.05, 0, -0.05], [0.05, -0.4, 0.05]])
    assert np.array_equal(tail.origin[:3, 3], [0, 0, -0.5])
    assert np.array_equal(tail.box, DEFAULT_BOX)
    assert np.array_equal(tail.joint.lower, [-np.inf, -np.inf, -0.5])
    assert np.array_equal(tail.joint.upper, [np.inf, np.inf, 0.5])
    assert np.array_equal(leg.joint.rest, [0, 0, 0])


def test_repeated_names_never_take_a_name_of_the_file():
    model = load_skel(FIXTURES / "repeated.skel")
    assert model.joint_names == ("knee", "knee#3", "knee#2", "knee#4", "knee#5")
    assert [n.parent for n in model.nodes] == [-1, 0, 0, 0, 3]
    assert np.array_equal(model.nodes[2].origin[:3, 3], [1, 0, 0])
    assert_same_model(model, read_skel(write_skel(model)))


@pytest.mark.parametrize("newline", ["\n", "\r\n", "\r\r\n", "\r"])
def test_line_endings(newline, tmp_path):
    text = sample("test").read_text().replace("\n", newline)
    model = load_skel(write(tmp_path, text, "endings.skel"))
    assert_same_model(model, load_skel(sample("test")))
    bad = text.replace("rotylimit 0 0", "rotylimit 0 zero")
    line = sample("test").read_text().splitlines().index("\t\t\trotylimit 0 0") + 1
    with pytest.raises(ik.FormatError) as info:
        load_skel(write(tmp_path, bad))
    assert info.value.line == line
    assert f"bad.skel:{line}: rotylimit: expected a number, got 'zero'" in str(info.value)


def test_dragon_line_numbers_count_cr_cr_lf_once():
    text = sample("dragon").read_bytes().decode()
    assert "\r\r\n" in text
    lines = text.split("\r\r\n")
    index = next(i for i, line in enumerate(lines) if "rotzlimit" in line)
    lines[index] = lines[index].replace("rotzlimit", "rotzlimit x")
    with pytest.raises(ik.FormatError) as info:
        read_skel("\r\r\n".join(lines), "dragon.skel")
    assert info.value.line == index + 1


def test_other_whitespace_separates_tokens():
    model = read_skel("balljoint\ta\t{\n\toffset\t1\t2\t3\f}\v")
    assert np.array_equal(model.nodes[0].origin[:3, 3], [1, 2, 3])


def test_numbers_in_every_plain_decimal_form():
    model = read_skel("balljoint a { offset +1 -2. .5 pose 1e-3 -2.5E+2 0.000000 }")
    assert np.array_equal(model.nodes[0].origin[:3, 3], [1, -2, 0.5])
    assert np.array_equal(model.nodes[0].joint.rest, [1e-3, -250, 0])


def test_model_name_is_the_file_stem():
    assert read_skel("balljoint a { }").name == "skel"
    assert read_skel("balljoint a { }", "dir/figure.skel").name == "figure"


# ----------------------------------------------------------------- unknown keywords
def test_unknown_keyword_warns_and_skips_its_line():
    text = "balljoint a {\n\toffset 1 2 3\n\tcolor 1 0 0 offset 9 9 9\n\tpose 0 1 0\n}\n"
    with pytest.warns(SkelWarning, match=r"^mine\.skel:3: unknown keyword 'color' skipped$"):
        model = read_skel(text, "mine.skel")
    assert np.array_equal(model.nodes[0].origin[:3, 3], [1, 2, 3])
    assert np.array_equal(model.nodes[0].joint.rest, [0, 1, 0])


def test_unknown_keyword_keeps_braces_on_its_line():
    text = "balljoint a {\n\tballjoint b {\n\t\tcolor red }\n\tpose 1 2 3\n}\n"
    with pytest.warns(SkelWarning, match="'color'"):
        model = read_skel(text)
    assert model.joint_names == ("a", "b")
    assert np.array_equal(model.nodes[0].joint.rest, [1, 2, 3])


def test_unknown_words_before_the_root_are_skipped():
    with pytest.warns(SkelWarning, match=r"<text>:1: unknown keyword 'version'"):
        model = read_skel("version 2\nballjoint a {\n}\n")
    assert model.joint_names == ("a",)


def test_many_unknown_keywords_warn_a_bounded_number_of_times():
    text = "balljoint a {\n" + "weight 1\n" * 100 + "}\n"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_skel(text, "w.skel")
    messages = [str(w.message) for w in caught]
    assert all(issubclass(w.category, SkelWarning) for w in caught)
    assert len(messages) == skel_module.MAX_WARNINGS + 1
    assert messages[0] == "w.skel:2: unknown keyword 'weight' skipped"
    assert messages[-1] == f"w.skel: {100 - skel_module.MAX_WARNINGS} more unknown keywords skipped"


# ----------------------------------------------------------------- errors
ERRORS = [
    ("balljoint root {\n\toffset 0 0 0\n\tballjoint a {\n\t}\n", 1, "'root' is not closed"),
    ("balljoint root {\n\tballjoint a {\n\t\toffset 1 2 3\n", 2, "'a' is not closed"),
    ("balljoint root {\n}\n}\n", 3, "unexpected '}' after the root joint"),
    ("balljoint root {\n}\n\nextra 1 2\n", 4, "unexpected 'extra' after the root joint"),
    ("balljoint a {\n}\nballjoint b {\n}\n", 3, "a second root balljoint"),
    ("\n{\nballjoint a {\n}\n", 2, "unexpected '{' before the root balljoint"),
    ("balljoint root\n\toffset 0 0 0\n}\n", 2, "expected '{' after 'balljoint root', got 'offset'"),
    ("balljoint root", 1, "expected '{' after 'balljoint root', got the end of the file"),
    ("balljoint {\n}\n", 1, "balljoint needs a name, got '{'"),
    ("balljoint root {\n\tballjoint", 2, "balljoint needs a name, got the end of the file"),
    ("balljoint r {\n\t{\n}\n}\n", 2, "unexpected '{' in balljoint 'r'"),
    ("balljoint r {\n\toffset 0 abc 0\n}\n", 2, "offset: expected a number, got 'abc'"),
    ("balljoint r {\n\tpose nan 0 0\n}\n", 2, "pose: expected a number, got 'nan'"),
    ("balljoint r {\n\tpose 0 inf 0\n}\n", 2, "pose: expected a number, got 'inf'"),
    ("balljoint r {\n\tboxmin 0 0 -infinity\n}\n", 2, "expected a number, got '-infinity'"),
    ("balljoint r {\n\tboxmax 1e999 0 0\n}\n", 2, "boxmax: number 1e999 is out of range"),
    ("balljoint r {\n\toffset 0x10 0 0\n}\n", 2, "expected a number, got '0x10'"),
    ("balljoint r {\n\toffset 1_0 0 0\n}\n", 2, "expected a number, got '1_0'"),
    ("balljoint r {\n\toffset 1 2\n\tpose 0 0 0\n}\n", 3, "offset: expected a number, got 'pose'"),
    ("balljoint r {\n\toffset 1 2 }\n", 2, "offset: expected a number, got '}'"),
    ("balljoint r {\n\toffset 1 2", 2, "offset needs 3 numbers, but the file ends"),
    ("balljoint r {\n\trotxlimit\n", 2, "rotxlimit needs 2 numbers, but the file ends"),
    ("balljoint r {\n\n\trotylimit 1 -1\n}\n", 3, "rotylimit has lower > upper: 1.0 > -1.0"),
]


@pytest.mark.parametrize(("text", "line", "reason"), ERRORS)
def test_format_errors_name_file_and_line(text, line, reason, tmp_path):
    path = write(tmp_path, text)
    with pytest.raises(ik.FormatError) as info:
        load_skel(path)
    error = info.value
    assert error.line == line
    assert error.path == str(path)
    assert str(error).startswith(f"{path}:{line}: ")
    assert reason in error.reason


@pytest.mark.parametrize("text", ["", " \n\r\n\t\n"])
def test_empty_file(text, tmp_path):
    path = write(tmp_path, text, "empty.skel")
    with pytest.raises(ik.FormatError, match=r"empty\.skel: no balljoint: the file is empty"):
        load_skel(path)


def test_file_of_unknown_keywords_only(tmp_path):
    path = write(tmp_path, "hello world\n", "words.skel")
    with pytest.warns(SkelWarning), pytest.raises(ik.FormatError, match=r"words\.skel: no ball"):
        load_skel(path)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(ik.FormatError, match=r"nope\.skel: no such file") as info:
        load_skel(tmp_path / "nope.skel")
    assert info.value.path == str(tmp_path / "nope.skel")
    with pytest.raises(ik.FormatError, match="cannot read file"):
        load_skel(tmp_path)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin.skel"
    path.write_bytes(b"balljoint r {\n\toffset 0 0 0\n\tballjoint caf\xe9 {\n\t}\n}\n")
    with pytest.raises(ik.FormatError, match=r"latin\.skel:3: not UTF-8 text"):
        load_skel(path)


def test_utf8_names_and_byte_order_mark(tmp_path):
    path = tmp_path / "bom.skel"
    path.write_bytes("\ufeffballjoint café {\n}\n".encode())
    assert load_skel(path).joint_names == ("café",)


def test_size_and_joint_caps(tmp_path, monkeypatch):
    monkeypatch.setattr(skel_module, "MAX_CHARS", 40)
    path = write(tmp_path, "balljoint r {\n" + " " * 40 + "}\n", "big.skel")
    with pytest.raises(ik.FormatError, match=r"big\.skel: file larger than 40 bytes"):
        load_skel(path)
    with pytest.raises(ik.FormatError, match="text longer than 40 characters"):
        read_skel(path.read_text())
    monkeypatch.setattr(skel_module, "MAX_CHARS", 1000)
    monkeypatch.setattr(skel_module, "MAX_JOINTS", 3)
    text = "balljoint a {\nballjoint b {\n}\nballjoint c {\nballjoint d {\n}\n}\n}\n"
    with pytest.raises(ik.FormatError, match="<text>:5: more than 3 joints"):
        read_skel(text)


def test_builder_errors_become_format_errors_at_the_joint(monkeypatch):
    def refuse(self, name, *args, **kwargs):
        raise ik.ModelError("refused")

    monkeypatch.setattr(ik.ModelBuilder, "add", refuse)
    with pytest.raises(ik.FormatError, match=r"^x\.skel:2: balljoint 'b': refused$") as info:
        read_skel("\n  balljoint b {\n}\n", "x.skel")
    assert isinstance(info.value.__cause__, ik.ModelError)


def test_read_skel_wants_text():
    with pytest.raises(ik.InputError, match="text must be a str"):
        read_skel(b"balljoint a { }")  # type: ignore[arg-type]


# ----------------------------------------------------------------- writer
def ball_model(**overrides) -> ik.Model:
    builder = ik.ModelBuilder("w")
    builder.add("a", ik.Ball())
    args = {"joint": ik.Ball(), "offset": (0, 1, 0), "parent": "a", **overrides}
    builder.add(args.pop("name", "b"), **args)
    return builder.build()


@pytest.mark.parametrize(("overrides", "message"), [
    ({"joint": ik.Hinge()}, "frame 'b': .skel holds only Ball('xyz') joints"),
    ({"joint": ik.Ball("zyx")}, "Ball(order='zyx', intrinsic=False)"),
    ({"joint": ik.Ball(intrinsic=True)}, "Ball(order='xyz', intrinsic=True)"),
    ({"joint": ik.Fixed()}, "got Fixed"),
    ({"rotation": np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])}, "origin rotation"),
    ({"name": "two words"}, "without whitespace or braces"),
    ({"name": "brace{"}, "without whitespace or braces"),
    ({"joint": ik.Ball(lower=(0, -1, -1), upper=(np.inf, 1, 1))}, "rotxlimit [0.0, inf]"),
    ({"joint": ik.Ball(lower=(-1, -1, -np.inf), upper=(1, 1, 2))}, "rotzlimit [-inf, 2.0]"),
    ({"parent": None}, "has 2 roots"),
])
def test_write_refuses_what_skel_cannot_hold(overrides, message):
    model = ball_model(**overrides)
    with pytest.raises(ik.ModelError) as info:
        write_skel(model)
    assert message in str(info.value)


def test_write_without_box_and_with_hash_names():
    builder = ik.ModelBuilder("w")
    builder.add("a#2", ik.Ball(lower=-1, upper=(1, 2, 3), rest=(0.1, -0.0, 5.0)))
    model = builder.build()
    text = write_skel(model)
    assert text == ("balljoint a#2 {\n\toffset 0.0 0.0 0.0\n\trotxlimit -1.0 1.0\n"
                    "\trotylimit -1.0 2.0\n\trotzlimit -1.0 3.0\n\tpose 0.1 -0.0 5.0\n}\n")
    again = read_skel(text)
    assert again.joint_names == ("a#2",)
    assert np.array_equal(again.nodes[0].box, DEFAULT_BOX)
    assert math.copysign(1.0, again.nodes[0].joint.rest[1]) == -1.0
    assert_same_model(model, again)


def test_write_deep_chain_without_recursion():
    builder = ik.ModelBuilder("chain")
    parent = None
    for i in range(3000):
        parent = builder.add(f"j{i}", ik.Ball(), parent=parent, offset=(0, 0.01, 0))
    model = builder.build()
    text = write_skel(model)
    assert text.count("balljoint") == 3000
    assert max(len(line) - len(line.lstrip("\t")) for line in text.splitlines()) == 33
    assert read_skel(text).joint_names == model.joint_names


def test_save_replaces_atomically(tmp_path, monkeypatch):
    target = tmp_path / "out.skel"
    model = load_skel(sample("test"))
    save_skel(str(target), model)
    original = target.read_bytes()
    assert original == write_skel(model).encode()
    with pytest.raises(ik.ModelError):
        save_skel(target, ball_model(joint=ik.Hinge()))
    assert target.read_bytes() == original

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        save_skel(target, load_skel(sample("tube")))
    assert target.read_bytes() == original
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.skel"]


# ----------------------------------------------------------------- property tests
FINITE = st.floats(allow_nan=False, allow_infinity=False)
NAMES = st.text(string.ascii_letters + string.digits + "_#.-:éλ", min_size=1, max_size=8)


@st.composite
def limits(draw) -> tuple[float, float]:
    if draw(st.booleans()):
        return -math.inf, math.inf
    low, high = sorted(draw(st.tuples(FINITE, FINITE)))
    return low, high


@st.composite
def skel_models(draw, max_joints: int = 8) -> ik.Model:
    count = draw(st.integers(1, max_joints))
    names = draw(st.lists(NAMES, min_size=count, max_size=count, unique=True))
    builder = ik.ModelBuilder("random")
    for i, name in enumerate(names):
        bounds = [draw(limits()) for _ in range(3)]
        joint = ik.Ball(lower=[b[0] for b in bounds], upper=[b[1] for b in bounds],
                        rest=draw(st.tuples(FINITE, FINITE, FINITE)))
        box = draw(st.none() | st.tuples(*[FINITE] * 6).map(lambda v: np.reshape(v, (2, 3))))
        parent = names[draw(st.integers(0, i - 1))] if i else None
        builder.add(name, joint, parent=parent, offset=draw(st.tuples(FINITE, FINITE, FINITE)),
                    box=box)
    return builder.build()


def bits(values: np.ndarray) -> bytes:
    return np.ascontiguousarray(values, dtype=float).tobytes()


@given(skel_models())
def test_write_then_read_is_exact(model):
    text = write_skel(model)
    again = read_skel(text)
    assert again.joint_names == model.joint_names
    for a, b in zip(model.nodes, again.nodes, strict=True):
        assert a.parent == b.parent
        assert bits(a.origin) == bits(b.origin)
        assert bits(a.joint.lower) == bits(b.joint.lower)
        assert bits(a.joint.upper) == bits(b.joint.upper)
        assert bits(a.joint.rest) == bits(b.joint.rest)
        assert bits(DEFAULT_BOX if a.box is None else a.box) == bits(b.box)
    if all(node.box is not None for node in model.nodes):
        assert write_skel(again) == text


TOKENS = ["balljoint", "{", "}", "offset", "pose", "boxmin", "rotxlimit", "rotzlimit", "a", "b",
          "1", "-2.5", "0", "nan", "1e999", "x{", "}}", "{}", "\n", "\r", "\r\r\n", " ", "\t"]


@given(st.lists(st.sampled_from(TOKENS), max_size=40), st.sampled_from([" ", ""]))
def test_any_token_soup_gives_a_model_or_a_format_error(words, separator):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SkelWarning)
        try:
            model = read_skel(separator.join(words), "soup.skel")
        except ik.FormatError as error:
            assert str(error).startswith("soup.skel")
        else:
            assert len(model.nodes) >= 1


# ----------------------------------------------------------------- humanoid and load()
HUMANOID_JOINTS = {
    "pelvis", "spine", "chest", "neck", "head",
    *(f"{part}_{side}" for part in ("shoulder", "elbow", "wrist", "hand", "hip", "knee",
                                    "ankle", "toe") for side in "lr"),
}


def test_humanoid_is_shipped_and_sound():
    assert "humanoid" in builtin_names()
    path = builtin_path("humanoid")
    assert path.is_file() and path.suffix == ".skel"
    model = load(path)
    assert model.name == "humanoid"
    assert set(model.joint_names) == HUMANOID_JOINTS
    assert model.joint_names[0] == "pelvis"
    rest = np.concatenate([node.joint.rest for node in model.nodes])
    assert np.array_equal(model.rest_pose(), rest)
    assert model.within_limits(rest)
    fk = model.fk(model.rest_pose())
    assert all(np.isfinite(t).all() for t in fk.values())
    for seed in range(5):
        assert np.isfinite(model.fk_array(model.random_configuration(seed))).all()


def test_humanoid_proportions_and_joint_ranges():
    model = load(builtin_path("humanoid"))
    fk = model.fk(model.rest_pose())
    corners = []
    for node in model.nodes:
        for x in node.box[:, 0]:
            for y in node.box[:, 1]:
                for z in node.box[:, 2]:
                    corners.append((fk[node.name] @ [x, y, z, 1.0])[:3])
    corners = np.array(corners)
    assert 1.6 < corners[:, 1].max() - corners[:, 1].min() < 1.8
    assert abs(corners[:, 1].min()) < 0.05
    assert fk["toe_l"][2, 3] > fk["ankle_l"][2, 3] + 0.1
    assert fk["hand_l"][0, 3] > 0 > fk["hand_r"][0, 3]
    assert fk["head"][1, 3] > fk["chest"][1, 3] > fk["pelvis"][1, 3] > fk["knee_l"][1, 3]
    for side in "lr":
        for hinge in (f"knee_{side}", f"elbow_{side}"):
            joint = model.nodes[model.frame_index(hinge)].joint
            assert joint.lower[0] < joint.upper[0]
            assert joint.lower[0] == 0 or joint.upper[0] == 0
            assert np.array_equal(joint.lower[1:], [0, 0])
            assert np.array_equal(joint.upper[1:], [0, 0])
        assert model.nodes[model.frame_index(f"knee_{side}")].joint.rest[0] > 0
        assert model.nodes[model.frame_index(f"elbow_{side}")].joint.rest[0] < 0
    mirror = np.array([1, -1, -1])
    for left in ("shoulder_l", "wrist_l", "hip_l", "ankle_l"):
        a = model.nodes[model.frame_index(left)].joint
        b = model.nodes[model.frame_index(left[:-1] + "r")].joint
        assert np.array_equal(np.where(mirror < 0, -a.upper, a.lower), b.lower)
        assert np.array_equal(np.where(mirror < 0, -a.lower, a.upper), b.upper)
        assert np.array_equal(a.rest * mirror, b.rest)


def test_builtin_unknown_name():
    with pytest.raises(ik.InputError, match=r"'humanoids' \(did you mean 'humanoid'\?\)"):
        builtin_path("humanoids")


def test_load_dispatch(tmp_path):
    copy = tmp_path / "FIGURE.SKEL"
    copy.write_bytes(sample("tube").read_bytes())
    assert load(copy).name == "FIGURE"
    assert len(load(str(sample("tube"))).nodes) == 2
    with pytest.raises(ik.FormatError, match=r"notes\.txt: unknown file type '\.txt'; "
                                             r"supported: \.skel, \.urdf, \.bvh"):
        load(tmp_path / "notes.txt")
    with pytest.raises(ik.FormatError, match=r"README: unknown file type '\(no extension\)'"):
        load("README")
    with pytest.raises(ik.FormatError, match=r"missing\.skel: no such file"):
        load(tmp_path / "missing.skel")
    with pytest.raises(ik.InputError, match="scale"):
        load(sample("tube"), scale=2.0)
