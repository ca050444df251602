"""Output files written atomically: to a temporary name in the same folder, then renamed.

:func:`check_output` refuses an output path up front, before any long computation.
:class:`OutputSet` commits several outputs of one run together: inside it every
:func:`atomic_write` goes to a temporary name and all are renamed only when every write has
succeeded (temporaries removed otherwise), so an interrupt or a full disk never leaves a new
figure beside an old result. Files get the mode ``open()`` would give them (0666 & ~umask). An
:class:`OSError` of writing (no permission, disk full) becomes an
:class:`~squeal.errors.OutputError` naming the file.
"""

from __future__ import annotations

import contextvars
import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .errors import OutputError

__all__ = ["atomic_write", "write_json", "to_jsonable", "check_output", "OutputSet"]

_ACTIVE_SET: contextvars.ContextVar = contextvars.ContextVar("squeal_output_set", default=None)


def _file_mode() -> int:
    """0o666 & ~umask, the mode of a file made by ``open()`` (mkstemp's own is 0600)."""
    try:  # Linux >= 4.7: read the umask without setting it (os.umask is process-wide, racy under threads)
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _cannot_write(path, exc: OSError) -> OutputError:
    return OutputError(f"cannot write {path}: {exc.strerror or exc}")


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def check_output(path: str | Path, arg: str, *, folder: bool = False) -> Path:
    """Refuse an output path that cannot be written, before anything is computed.

    Parameters
    ----------
    path : path
        The output file (or, with *folder*, the folder the outputs go into).
    arg : str
        The command-line argument or parameter that gave it (for the message), e.g. ``"--out"``.
    folder : bool
        *path* is a folder: it must not be a file. Otherwise it must not be a folder.

    The nearest existing ancestor must be a folder in which a file can be created (tried with
    a temporary file that is removed at once); missing folders are not created here.

    Raises
    ------
    OutputError
        Naming *arg*, the path and the reason.
    """
    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise OutputError(f"{arg} {path}: is a file, not a folder")
    if not folder and path.is_dir():
        raise OutputError(f"{arg} {path}: is a folder; give a file name")
    anc = path if folder else path.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise OutputError(f"{arg} {path}: {anc} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".squeal-probe.", dir=anc)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{arg} {path}: cannot write in {anc} ({exc.strerror or exc})") from None
    return path


class OutputSet:
    """Commit the outputs of one run together (module docstring).

    ``with OutputSet() as outputs: write_json(a, ...); plot_x(..., b)``: on a normal exit every
    file written by :func:`atomic_write` inside the block is renamed to its name, one rename
    after the other once all writes have succeeded; on an exception every temporary is removed
    and no output is changed. A set inside another joins the outer one.
    """

    def __enter__(self) -> "OutputSet":
        self._outer = _ACTIVE_SET.get()
        self._files: list[tuple[str, Path]] = []
        self._token = _ACTIVE_SET.set(self if self._outer is None else self._outer)
        return self

    @property
    def paths(self) -> list[Path]:
        """The outputs written so far (their final names)."""
        return [p for _, p in self._files]

    def _add(self, tmp: str, path: Path) -> None:
        for k, (old, p) in enumerate(self._files):
            if p == path:  # written twice: the later write wins
                _unlink(old)
                del self._files[k]
                break
        self._files.append((tmp, path))

    def __exit__(self, exc_type, exc, tb) -> bool:
        _ACTIVE_SET.reset(self._token)
        if self._outer is not None:
            return False
        if exc_type is not None:
            for tmp, _ in self._files:
                _unlink(tmp)
            return False
        for k, (tmp, path) in enumerate(self._files):
            try:
                os.replace(tmp, path)
            except OSError as err:
                for t, _ in self._files[k:]:
                    _unlink(t)
                raise _cannot_write(path, err) from None
        return False


def atomic_write(path: str | Path, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp_path)`` and rename the result to *path*; nothing half-written is left.

    Inside an :class:`OutputSet` the rename waits for the end of the set. The file gets the
    umask's mode. Raises :class:`~squeal.errors.OutputError` (naming *path*) on an OSError.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise _cannot_write(path, exc) from None
    try:
        write(tmp)
        os.chmod(tmp, _file_mode())
        active = _ACTIVE_SET.get()
        if active is None:
            os.replace(tmp, path)
        else:
            active._add(tmp, path)
    except BaseException as exc:
        _unlink(tmp)
        if isinstance(exc, OSError):
            raise _cannot_write(path, exc) from None
        raise
    return path


def to_jsonable(obj):
    """Plain JSON types from numpy scalars/arrays; non-finite floats become None."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def write_json(path: str | Path, data) -> Path:
    """Write *data* as indented JSON, atomically (streamed to the file: no copy of the whole text in memory)."""
    data = to_jsonable(data)

    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=2)
            fh.write("\n")

    return atomic_write(path, write)
