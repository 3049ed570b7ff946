"""Reading model files from disk with size caps and errors that name the file."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError


def read_bytes(path: Path, limit: int) -> bytes:
    """The bytes of a file of at most `limit` bytes.

    Raises:
        FormatError: the file is missing, unreadable or larger than `limit`.
    """
    try:
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
    except FileNotFoundError as err:
        raise FormatError("no such file", path) from err
    except OSError as err:
        raise FormatError(f"cannot read file: {err.strerror or err}", path) from err
    if len(data) > limit:
        raise FormatError(f"file larger than {limit} bytes", path)
    return data


def read_text(path: Path, limit: int) -> str:
    """The UTF-8 text (an optional byte-order mark dropped) of a file of at most `limit` bytes.

    Raises:
        FormatError: as `read_bytes`, or the bytes are not UTF-8 (with the line).
    """
    data = read_bytes(path, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise FormatError("not UTF-8 text", path, line) from err
