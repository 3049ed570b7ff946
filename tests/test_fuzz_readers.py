"""Readers under property-based fuzzing, seeded with the real files: only our errors escape.

Mutations of real `.skel`, `.bvh` and `.urdf` files (byte flips, insertions, deletions,
truncation, duplicated spans) must either load (to a model with finite FK) or raise
`iksolve.FormatError` naming the file. A longer run: ``python benchmarks/fuzz_readers.py``.
"""

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import iksolve as ik
from iksolve.io import BvhWarning, SkelWarning, read_bvh, read_skel, read_urdf

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"
URDF_FIXTURES = Path(__file__).resolve().parent / "data" / "urdf"


def _seed_text(path: Path, limit: int = 6000) -> str:
    return path.read_bytes()[:limit].decode("utf-8", errors="replace")


SEEDS = {
    "skel": [_seed_text(p) for p in sorted((SHARED / "skel").glob("*.skel"))],
    "bvh": [_seed_text(SHARED / "bvh" / "cmu_12_01_walk.bvh", 12000)],
    "urdf": [_seed_text(p) for p in sorted(URDF_FIXTURES.glob("*.urdf"))],
}
READERS = {"skel": read_skel, "bvh": read_bvh, "urdf": read_urdf}


@st.composite
def mutated(draw, kind: str) -> str:
    """A seed file with a few random edits."""
    text = draw(st.sampled_from(SEEDS[kind]))
    for _ in range(draw(st.integers(1, 4))):
        if not text:
            break
        at = draw(st.integers(0, len(text) - 1))
        edit = draw(st.sampled_from(["flip", "insert", "delete", "truncate", "repeat"]))
        if edit == "flip":
            text = text[:at] + draw(st.characters(codec="utf-8")) + text[at + 1:]
        elif edit == "insert":
            piece = draw(st.sampled_from(["{", "}", "-", "nan", "1e999", " ", "\r", "\n", "<",
                                          "/>", "\"", "JOINT", "End Site", "balljoint x {",
                                          "CHANNELS 3", "0.5", "<joint name='j'>"]))
            text = text[:at] + piece + text[at:]
        elif edit == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 40)):]
        elif edit == "truncate":
            text = text[:at]
        else:
            span = text[at:at + draw(st.integers(1, 200))]
            text = text[:at] + span + text[at:]
    return text


def _check(kind: str, text: str) -> None:
    try:
        with warnings.catch_warnings():  # our own warnings about skipped input are expected
            warnings.simplefilter("ignore", SkelWarning)
            warnings.simplefilter("ignore", BvhWarning)
            result = READERS[kind](text, f"fuzz.{kind}")
    except ik.FormatError as err:
        assert str(err).startswith(f"fuzz.{kind}")  # names the file (and line where known)
        return
    model = result[0] if isinstance(result, tuple) else result
    q = model.rest_pose()
    assert all(np.isfinite(m).all() for m in model.fk(q).values())


@pytest.mark.parametrize("kind", ["skel", "bvh", "urdf"])
def test_mutated_files_raise_only_our_errors(kind, examples=60):
    @settings(max_examples=examples, deadline=None, derandomize=True)
    @given(mutated(kind))
    def run(text):
        _check(kind, text)

    run()
