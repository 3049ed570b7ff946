"""A long run of the option-space property test (the short one is in the test suite).

Every solve option, chain choice and method on a two-legged figure, drawn by hypothesis: an
`InputError` or an honest answer (q finite and within limits, success re-measured, the
iteration cap and the time limit held). Run: ``python benchmarks/fuzz_options.py
[--examples N]``; prints the examples tried, or the first failure hypothesis shrinks to.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from hypothesis import settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--examples", type=int, default=20000)
    args = parser.parse_args()
    # before the test module is imported: its settings take their size from the profile
    settings.register_profile("long", max_examples=args.examples)
    settings.load_profile("long")
    import test_solver_properties as properties

    test = properties.test_every_option_combination_gives_an_input_error_or_an_honest_answer
    start = time.perf_counter()
    test()
    print(f"{args.examples} option combinations, no failure, "
          f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
