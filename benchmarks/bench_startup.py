"""Start-up cost: `import iksolve` alone, and import + first solve, cold and warm cache.

Cold: a new, empty Numba cache directory (the first-ever compile). Warm: the same directory
again (what every later process pays, best of 3). Each runs in a fresh Python process. The
first solve is on the built-in arm7 and, warm, on the Panda read from example-robot-data's
URDF (the issue's robot: file reading counts too; the row is skipped without the package).
Run: ``python benchmarks/bench_startup.py``.
"""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
import tempfile
import time

IMPORT_ONLY = "import iksolve"
FIRST_SOLVE = (
    "import iksolve as ik\n"
    "from iksolve.figures import arm7\n"
    "m = arm7()\n"
    "t = m.fk(m.random_configuration(1))['flange']\n"
    "assert ik.solve(m, [ik.Pose('flange', t)], method='dls').success\n"
)
PANDA_SOLVE = (
    "import importlib.metadata as md\n"
    "from pathlib import Path\n"
    "import iksolve as ik\n"
    "robots = md.distribution('example-robot-data').locate_file(\n"
    "    'cmeel.prefix/share/example-robot-data/robots')\n"
    "m = ik.load(Path(robots) / 'panda_description/urdf/panda.urdf', base='panda_link0',\n"
    "            tip='panda_hand')\n"
    "t = m.fk(m.random_configuration(1))['panda_hand']\n"
    "assert ik.solve(m, ik.Pose('panda_hand', t), tolerance=1e-5, angle_tolerance=1e-4).success\n"
)


def _has_robots() -> bool:
    """True when the example-robot-data distribution (the Panda's URDF) is installed."""
    try:
        importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


def _run(code: str, cache: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        import_s = _run(IMPORT_ONLY, cache)
        cold = _run(FIRST_SOLVE, cache)
        warm = min(_run(FIRST_SOLVE, cache) for _ in range(3))
        panda = min(_run(PANDA_SOLVE, cache) for _ in range(3)) if _has_robots() else None
    print(f"| {'step':<34} | {'seconds':>7} |")
    print(f"|{'-' * 36}|{'-' * 9}|")
    print(f"| {'import iksolve':<34} | {import_s:>7.2f} |")
    print(f"| {'import + first solve, cold cache':<34} | {cold:>7.2f} |")
    print(f"| {'import + first solve, warm cache':<34} | {warm:>7.2f} |")
    if panda is not None:
        print(f"| {'import + Panda URDF + first solve':<34} | {panda:>7.2f} |")


if __name__ == "__main__":
    main()
