"""Start-up cost: `import iksolve` alone, and import + first solve, cold and warm cache.

Cold: a new, empty Numba cache directory (the first-ever compile). Warm: the same directory
again (what every later process pays). Each runs in a fresh Python process.
Run: ``python benchmarks/bench_startup.py``.
"""

from __future__ import annotations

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
    print(f"| {'step':<34} | {'seconds':>7} |")
    print(f"|{'-' * 36}|{'-' * 9}|")
    print(f"| {'import iksolve':<34} | {import_s:>7.2f} |")
    print(f"| {'import + first solve, cold cache':<34} | {cold:>7.2f} |")
    print(f"| {'import + first solve, warm cache':<34} | {warm:>7.2f} |")


if __name__ == "__main__":
    main()
