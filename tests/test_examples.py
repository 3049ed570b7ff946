"""The numbered scripts of examples/: each runs, exits 0 and prints what it reached."""

import ast
import importlib.metadata
import re
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import iksolve as ik

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TIMEOUT = 300  # s: the first run in a fresh checkout compiles the kernels
LEFT_LEG = ("LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase")


def run_example(name: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXAMPLES / name), *args], capture_output=True,
                          text=True, timeout=TIMEOUT, cwd=cwd, check=False)


def numbers_after(text: str, label: str) -> list[float]:
    """Every number printed right after `label` (e.g. "position error")."""
    return [float(x) for x in re.findall(re.escape(label) + r" ([-+0-9.e]+)", text)]


def test_every_example_says_what_it_shows_and_how_to_run_it():
    scripts = sorted(EXAMPLES.glob("[0-9][0-9]_*.py"))
    assert [p.name[:2] for p in scripts] == ["01", "02", "03", "04", "05"]
    for path in scripts:
        source = path.read_text()
        doc = ast.get_docstring(ast.parse(source))
        assert doc and f"python examples/{path.name}" in doc, path.name
        assert "Exit status 0" in doc, path.name
        assert len(source.splitlines()) <= 90, path.name


def test_01_reach(tmp_path):
    done = run_example("01_reach.py", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "one hand: success: True" in done.stdout
    assert "feet planted, both hands: success: True" in done.stdout
    errors_mm = numbers_after(done.stdout, "position error")
    assert len(errors_mm) == 5 and max(errors_mm) <= 0.1  # 1e-4 m, the default tolerance
    assert len(numbers_after(done.stdout, "angle error")) == 2  # the two planted feet


def test_02_robot_urdf(tmp_path):
    done = run_example("02_robot_urdf.py", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "success: True" in done.stdout and "within limits: True" in done.stdout
    assert [f"panda_joint{i}" for i in range(1, 8)] == re.findall(r"^  (panda_joint\d) .* ok$",
                                                                  done.stdout, re.M)
    (error_mm,) = numbers_after(done.stdout, "position error")
    (error_deg,) = numbers_after(done.stdout, "angle error")
    assert error_mm <= 0.1 and error_deg <= np.degrees(1e-3)


def test_02_without_example_robot_data_says_how_to_install_it(monkeypatch, capsys):
    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(SystemExit) as exit_info:
        runpy.run_path(str(EXAMPLES / "02_robot_urdf.py"), run_name="__main__")
    assert exit_info.value.code == 2
    assert "pip install example-robot-data" in capsys.readouterr().err


def test_03_bvh_foot_lifts_only_the_leg(tmp_path, shared_data):
    clip = shared_data / "bvh" / "cmu_12_01_walk.bvh"
    out = tmp_path / "lifted.bvh"
    args = [str(clip), "--frame", "100", "--lift", "1.5", "--out", str(out)]
    done = run_example("03_bvh_foot.py", *args, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "success: True" in done.stdout and f"wrote {out}" in done.stdout

    model, before = ik.load_bvh(clip)
    model_out, after = ik.load_bvh(out)
    assert model_out.dof_names == model.dof_names
    assert after.frame_count == before.frame_count
    others = np.arange(before.frame_count) != 100
    np.testing.assert_allclose(after.frames[others], before.frames[others], atol=1e-9)
    leg = np.array([name.split(".")[0] in LEFT_LEG for name in model.dof_names])
    np.testing.assert_allclose(after.frames[100, ~leg], before.frames[100, ~leg], atol=1e-9)
    assert not np.allclose(after.frames[100, leg], before.frames[100, leg])
    p_before = model.fk(before.frames[100])["LeftToeBase"][:3, 3]
    p_after = model_out.fk(after.frames[100])["LeftToeBase"][:3, 3]
    np.testing.assert_allclose(p_after - p_before, (0.0, 1.5, 0.0), atol=1e-3)

    again = run_example("03_bvh_foot.py", *args, cwd=tmp_path)  # OUT exists: refused
    assert again.returncode == 2 and "--force" in again.stderr
    np.testing.assert_array_equal(ik.load_bvh(out)[1].frames, after.frames)


def test_03_bvh_foot_without_a_clip_makes_its_own(tmp_path):
    done = run_example("03_bvh_foot.py", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "tiny clip" in done.stdout and "success: True" in done.stdout
    model, motion = ik.load_bvh(tmp_path / "foot_lifted.bvh")
    assert motion.frame_count == 10
    lift = model.fk(motion.frames[0])["LeftToeBase"] - model.fk(motion.frames[1])["LeftToeBase"]
    np.testing.assert_allclose(lift[:3, 3], (0.0, 5.0, 0.0), atol=1e-3)


def test_04_batch(tmp_path):
    done = run_example("04_batch.py", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    (rate,) = numbers_after(done.stdout, "success rate")
    assert rate >= 99.0
    assert "goals/s)" in done.stdout and "all reached: True" in done.stdout


@pytest.mark.skipif(not hasattr(ik, "Solver"), reason="ik.Solver is not in this version yet")
def test_05_solver(tmp_path):
    done = run_example("05_solver.py", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "success: True (200 of 200 reached)" in done.stdout
    assert len(numbers_after(done.stdout, "time per solve: mean")) == 1
