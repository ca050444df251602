"""Reading the user's text files (configurations, CSV tables, matrix files): UTF-8 or refused.

Every text input of squeal is UTF-8. A UTF-8 byte-order mark (as spreadsheet programs write
CSV) is accepted and dropped; a file with NUL bytes is refused as binary; any other file that
does not decode as UTF-8 (UTF-16, Latin-1, ...) is refused with one line naming the file, so no
``UnicodeDecodeError`` traceback reaches the user.
"""

from __future__ import annotations

import codecs
from pathlib import Path

from .errors import SquealError

__all__ = ["read_text", "check_text_bytes"]


def check_text_bytes(data: bytes, where: str, error: type[SquealError] = SquealError) -> str:
    """Decode *data* (the bytes of the file *where*) as UTF-8, with or without a BOM.

    Raises *error* naming *where* for a UTF-16/32 file (by its byte-order mark), a binary file
    (a NUL byte) or bytes that are not UTF-8, with the line of the first bad byte.
    """
    for bom, name in ((codecs.BOM_UTF32_LE, "UTF-32"), (codecs.BOM_UTF32_BE, "UTF-32"),
                      (codecs.BOM_UTF16_LE, "UTF-16"), (codecs.BOM_UTF16_BE, "UTF-16")):
        if data.startswith(bom):
            raise error(f"{where}: the file is {name} text; it must be UTF-8 text (save it as UTF-8)")
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise error(f"{where}: a binary file (NUL byte on line {line}); it must be UTF-8 text")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(f"{where} line {line}: byte 0x{data[exc.start]:02x} is not UTF-8; the file must be UTF-8 text "
                    "(save it as UTF-8)") from None


def read_text(path: str | Path, where: str | None = None, error: type[SquealError] = SquealError, what: str = "file") -> str:
    """The text of *path* (UTF-8, optional BOM); *error* naming *where* (default: the path) otherwise.

    An unreadable file (missing, a folder, no permission) gives ``"<where>: cannot read <what> (reason)"``.
    """
    p = Path(path)
    where = str(p) if where is None else where
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise error(f"{where}: cannot read {what} ({exc.strerror or exc})") from None
    return check_text_bytes(data, where, error)
