"""Output paths, checked before any work is done (so no finished run is lost to a typo).

Every command that writes a file or a folder calls one of these first; a
problem is one :class:`~swarm_abm.errors.SwarmConfigError` naming the flag, the
path and what is allowed.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from swarm_abm.errors import SwarmConfigError


def check_output_file(out: Path, formats: Sequence[str], what: str, key: str = "--out") -> str:
    """The lower-case suffix of ``out``; raise if it is not one of ``formats``.

    A missing folder of ``out`` is created (with its parents), as for an
    ``--out-dir``; a folder that cannot be is one error line.

    Args:
        out: the path a command will write.
        formats: the allowed suffixes, e.g. ``(".gif", ".mp4")``.
        what: what the file holds, for the message ("animation", "results table").
        key: the flag that named the path.

    """
    suffix = out.suffix.lower()
    if suffix not in formats:
        raise SwarmConfigError(f"unsupported {what} format", key=key, value=str(out),
                               allowed="a file name ending in " + " or ".join(formats))  # fmt: skip
    if out.is_dir():
        raise SwarmConfigError("is a folder, not a file", key=key, value=str(out),
                               allowed="a file path")  # fmt: skip
    make_output_dir(out.parent, key=key)
    return suffix


def make_output_dir(path: Path, key: str = "--out-dir") -> Path:
    """Create an output folder (and its parents), or say in one line why it cannot be."""
    if path.exists() and not path.is_dir():
        raise SwarmConfigError("exists and is not a folder", key=key, value=str(path),
                               allowed="a folder path")  # fmt: skip
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise SwarmConfigError(f"cannot create the folder ({err.strerror or err})",
                               key=key, value=str(path)) from None  # fmt: skip
    return path
