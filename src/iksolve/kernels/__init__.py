"""Compiled hot paths (Numba). Functions here take flat arrays and never validate input.

Numba's on-disk cache checks only the source file of the function it caches, so a cached
`solve` would keep an old copy of a helper edited in another file of this package. On
import, a digest of all kernel sources is compared with the one stored beside the cache, and
the cache is emptied when they differ (a read-only install leaves everything as it is).
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def drop_stale_cache(here: Path) -> None:
    """Empty the Numba caches of `here` (the kernels folder) if its sources changed."""
    compiled = [*sorted(here.glob("*.py")), here.parent / "geometry.py"]  # all @njit code
    digest = hashlib.sha256()
    for source in compiled:
        digest.update(source.read_bytes())
    stamp = here / "__pycache__" / "kernels.digest"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for cache in {source.parent / "__pycache__" for source in compiled}:
            cache.mkdir(exist_ok=True)
            for stale in [*cache.glob("*.nbi"), *cache.glob("*.nbc")]:
                stale.unlink()
        stamp.write_text(digest.hexdigest())
    except OSError:
        return


drop_stale_cache(Path(__file__).parent)
