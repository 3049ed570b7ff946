"""A long fuzz run of the three readers (the short one is in tests/test_fuzz_readers.py).

Run: ``python benchmarks/fuzz_readers.py [--examples N]``; prints inputs tried per format and
the first failure, if any.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_fuzz_readers import test_mutated_files_raise_only_our_errors  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--examples", type=int, default=5000)
    args = parser.parse_args()
    for kind in ("skel", "bvh", "urdf"):
        start = time.perf_counter()
        test_mutated_files_raise_only_our_errors(kind, examples=args.examples)
        print(f"{kind}: {args.examples} inputs, no failure, {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
