"""The report the judge's ``main.py`` writes: a run's frames, as short lines of text.

The frames are ``mapkit.core.run_facts``'s, the very ones a
sandboxed run sends the grader. Kattis keeps a run's output as text (and
prints the samples' answers in the statement), so they travel
zlib-compressed, in base64 lines of ``LINE_CHARS`` characters::

    mapping-report 2
    eJzN...
    ...
    end BYTES

``BYTES`` is the length of the compressed stream, so a report cut short is
told from one that ended.

>>> text = report_text(b"frames")
>>> print(text, end="")
mapping-report 2
eJxLK0rMTS0GAAisAn8=
end 14
>>> report_frames(text.encode("ascii"))
b'frames'
"""

from __future__ import annotations

import base64
import binascii
import zlib

from mapkit.kattis.errors import KattisError

__all__ = ["LINE_CHARS", "MAGIC", "MAX_FRAME_BYTES", "ReportError", "report_frames", "report_text"]

MAGIC = b"mapping-report 2\n"
LINE_CHARS = 76
# A true report of a case holds a few MB of frames; a bigger one is refused before it is all inflated.
MAX_FRAME_BYTES = 256 * 2**20


class ReportError(KattisError):
    """The output is not a report of the judge's ``main.py``; the message says where it is not."""


def report_text(frames: bytes) -> str:
    """The text of a report holding ``frames``."""
    packed = base64.b64encode(zlib.compress(frames, 6)).decode("ascii")
    lines = [packed[start : start + LINE_CHARS] for start in range(0, len(packed), LINE_CHARS)]
    compressed = len(packed) // 4 * 3 - packed[-2:].count("=") if packed else 0
    return MAGIC.decode("ascii") + "".join(line + "\n" for line in lines) + f"end {compressed}\n"


def report_frames(text: bytes, max_bytes: int = MAX_FRAME_BYTES) -> bytes:
    """The frames a report's text holds; ``ReportError`` for anything else."""
    if not text.startswith(MAGIC):
        raise ReportError("line 1: the output does not start as a report of the judge's main.py does")
    lines = text[len(MAGIC) :].split(b"\n")
    if len(lines) < 2 or lines[-1] != b"" or not lines[-2].startswith(b"end "):
        raise ReportError("the report does not end with its 'end BYTES' line: it was cut short")
    body = b"".join(lines[:-2])
    try:
        packed = base64.b64decode(body, validate=True)
    except (binascii.Error, ValueError):
        raise ReportError("the report's lines are not base64") from None
    if lines[-2] != f"end {len(packed)}".encode("ascii"):
        raise ReportError(f"line {len(lines)}: the report holds {len(packed)} bytes, its last line says otherwise")
    inflater = zlib.decompressobj()
    try:
        frames = inflater.decompress(packed, max_bytes)
    except zlib.error as error:
        raise ReportError(f"the report's stream is not zlib data ({error})") from None
    if inflater.unconsumed_tail:
        raise ReportError(f"the report holds more than {max_bytes} bytes of frames")
    if not inflater.eof:
        raise ReportError("the report's stream is cut short")
    return frames
