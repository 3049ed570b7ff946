"""The disk cache of mesh fits: capsules stored by the mesh's content, scale and fit version.

A fit is a JSON file in `cache_dir()` named by the SHA-256 of the mesh file's bytes, the
scale it is used at and the fit's version and parameters, so an edited mesh, another scale
or another fitting method never reads an old fit. The folder is ``$IKSOLVE_CACHE_DIR`` when
set, else ``$XDG_CACHE_HOME/iksolve``, else ``~/.cache/iksolve``, with fits under
``mesh-fits/``. Files are written atomically; a stored fit that cannot be read is made
again and written over. Delete the folder to drop every fit.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..capsule_fit import EXTRA_CAPSULE_GAIN, FIT_VERSION, MAX_CAPSULES, FittedCapsule
from ..errors import IKWarning
from ._files import write_text_atomically

CACHE_ENV = "IKSOLVE_CACHE_DIR"
"""The environment variable that names the cache folder."""


def cache_dir() -> Path:
    """The folder of stored mesh fits (it may not exist yet)."""
    chosen = os.environ.get(CACHE_ENV)
    if chosen:
        return Path(chosen) / "mesh-fits"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "iksolve" / "mesh-fits"


def fit_key(data: bytes, scale: Sequence[float]) -> str:
    """The name of the stored fit of a mesh's bytes used at `scale` (3,)."""
    digest = hashlib.sha256(data)
    digest.update(json.dumps({"scale": [float(s) for s in scale], "version": FIT_VERSION,
                              "most": MAX_CAPSULES, "gain": EXTRA_CAPSULE_GAIN}).encode())
    return digest.hexdigest()


def load_fit(key: str) -> list[FittedCapsule] | None:
    """The stored fit named `key`, or None when there is none or it cannot be read."""
    try:
        stored = json.loads((cache_dir() / f"{key}.json").read_text(encoding="utf-8"))
        rows = np.array(stored["capsules"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if rows.ndim != 2 or rows.shape[1] != 7 or not len(rows) or not np.isfinite(rows).all() \
            or (rows[:, 6] <= 0.0).any():
        return None
    return [FittedCapsule(row[0:3], row[3:6], float(row[6])) for row in rows]


def store_fit(key: str, fits: Sequence[FittedCapsule], source: str) -> None:
    """Store `fits` as `key`; warns (IKWarning) where the cache folder cannot be written.

    Args:
        key: the fit's name (`fit_key`).
        fits: the capsules, in the mesh's (scaled) coordinates.
        source: the mesh file, recorded for people reading the cache.
    """
    record = {"source": source, "version": FIT_VERSION,
              "capsules": [[*map(float, fit.p0), *map(float, fit.p1), float(fit.radius)]
                           for fit in fits]}
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        write_text_atomically(folder / f"{key}.json", [json.dumps(record, indent=1), "\n"])
    except OSError as err:
        warnings.warn(f"cannot store a mesh fit in {folder} ({err.strerror or err}): the mesh "
                      f"is fitted again next time; set {CACHE_ENV} to a writable folder",
                      IKWarning, stacklevel=2)
