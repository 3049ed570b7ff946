"""The ``iksolve`` command line: ``iksolve info MODEL``.

MODEL is a file (.skel) or the name of a built-in figure (``arm6``, ``arm7``, ``humanoid``); an
existing file of that name wins. Exit status: 0 on success, 2 for bad input (one line on
stderr; ``--debug`` shows the traceback).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import IKError
from .model import Model

EXIT_OK, EXIT_NOT_REACHED, EXIT_BAD_INPUT = 0, 1, 2


def open_model(spec: str) -> Model:
    """A model from a file path, or a built-in figure by name."""
    from .figures import builtin_model, builtin_names
    from .io import load

    if Path(spec).exists() or spec not in builtin_names():
        return load(spec)
    return builtin_model(spec)


def _info(args: argparse.Namespace) -> int:
    model = open_model(args.model)
    print(model.summary())
    print(f"effectors: {', '.join(model.effector_names)}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``iksolve`` command."""
    parser = argparse.ArgumentParser(prog="iksolve", description="Inverse kinematics.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="joints, DOFs, limits and effectors of a model")
    info.add_argument("model", help="a .skel file or a built-in figure (arm6, arm7, humanoid)")
    info.set_defaults(run=_info)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except (IKError, OSError) as error:
        if args.debug:
            raise
        print(f"iksolve: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
