"""The public surface: `__all__` is true, lint passes, and the CLI answers."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import iksolve as ik
from iksolve.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_all_names_exist_and_nothing_public_is_missing():
    for name in ik.__all__:
        assert hasattr(ik, name), name
    public = {n for n in vars(ik) if not n.startswith("_")}
    modules = {"errors", "joints", "model", "kernels", "io", "figures", "cli", "goals", "solvers",
               "camera", "demo", "plotting", "viewer"}
    assert public - set(ik.__all__) - modules == set()


def test_ruff_is_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    result = subprocess.run([ruff, "check", "src", "tests", "benchmarks"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_cli_info_builtin_arm(capsys):
    assert main(["info", "arm7"]) == 0
    out = capsys.readouterr().out
    assert "7 DOFs" in out and "joint4" in out and "flange" in out


def test_cli_bad_model_is_one_line_and_exit_2(capsys, tmp_path):
    missing = tmp_path / "nope.skel"
    assert main(["info", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope.skel" in err


@pytest.mark.parametrize("figure", ["arm6", "arm7", "humanoid"])
def test_builtin_figures_load(figure):
    from iksolve.figures import builtin_model

    model = builtin_model(figure)
    assert model.within_limits(model.rest_pose())
