"""What a run printed, as the grader keeps it: its first and last bytes, and how much there was.

The monitor hands every chunk of the run's stdout and stderr to
``CapturedOutput``, which keeps the first and the last ``kept`` bytes and
counts the bytes and lines. ``head_text`` is the start of it (what the
sandbox's probes read); ``summary`` is what a student reads: all of it when
it is short, else how much there was and its last lines, so output is never
dropped without a word.

>>> output = CapturedOutput(kept=64)
>>> for number in range(43_841):
...     output.take(f"scan {number}\\n".encode())
>>> print(output.summary(shown=40, last=2))
your code printed 43,841 lines (460.1 KB); the last 2 are:
scan 43839
scan 43840
>>> small = CapturedOutput(kept=64)
>>> small.take(b"hello\\nworld")
>>> small.summary(), small.lines
('hello\\nworld', 2)
"""

from __future__ import annotations

from mapkit.grader import config

__all__ = ["CapturedOutput", "size_text"]


def size_text(count: int) -> str:
    """A number of bytes for people.

    >>> size_text(1), size_text(800), size_text(2_300_000)
    ('1 byte', '800 bytes', '2.2 MB')
    """
    if count < 1024:
        return f"{count} byte{'s' if count != 1 else ''}"
    if count < 1024**2:
        return f"{count / 1024:.1f} KB"
    return f"{count / 1024**2:.1f} MB"


def _cut(line: str, chars: int) -> str:
    return line if len(line) <= chars else f"{line[:chars]}... ({len(line) - chars:,} more characters)"


class CapturedOutput:
    """The first and the last ``kept`` bytes of a run's output, and how many bytes and lines it printed."""

    def __init__(self, kept: int = config.OUTPUT_KEPT_BYTES) -> None:
        self.kept = kept
        self.head = bytearray()
        self.tail = b""
        self.bytes = 0
        self.newlines = 0
        self.ends_a_line = True

    def take(self, chunk: bytes) -> None:
        if not chunk:
            return
        room = self.kept - len(self.head)
        if room > 0:
            self.head += chunk[:room]
        self.tail = (self.tail + chunk)[-self.kept :]
        self.bytes += len(chunk)
        self.newlines += chunk.count(b"\n")
        self.ends_a_line = chunk.endswith(b"\n")

    @property
    def lines(self) -> int:
        """Lines printed, the last one counted though it does not end in a newline."""
        return self.newlines + (0 if self.ends_a_line else 1)

    def head_text(self) -> str:
        """The first ``kept`` bytes as text, and how many more there were."""
        text = self.head.decode("utf-8", errors="replace")
        if self.bytes > len(self.head):
            text += f"\n... ({self.bytes - len(self.head)} more bytes of output not kept)"
        return text

    def summary(
        self,
        shown: int = config.OUTPUT_LINES_SHOWN,
        last: int = config.OUTPUT_TAIL_LINES,
        chars: int = config.OUTPUT_LINE_CHARS,
    ) -> str:
        """All of it when it is whole and at most ``shown`` lines, else how much there was and the ``last`` lines."""
        if self.bytes <= self.kept and self.lines <= shown:
            return "\n".join(_cut(line, chars) for line in self.head.decode("utf-8", errors="replace").split("\n"))
        text = self.tail.decode("utf-8", errors="replace")
        lines = text.split("\n")
        if self.ends_a_line:
            lines = lines[:-1]  # after the last newline: nothing
        cut_short = self.bytes > len(self.tail)
        if cut_short and len(lines) > 1:
            lines = lines[1:]  # the kept bytes begin inside a line
        elif cut_short and lines:
            lines[0] = "..." + lines[0][-chars:]
        lines = lines[-last:]
        noun = "line" if self.lines == 1 else "lines"
        are = "is" if len(lines) == 1 else "are"
        which = "the last one" if len(lines) == 1 else f"the last {len(lines)}"
        header = f"your code printed {self.lines:,} {noun} ({size_text(self.bytes)}); {which} {are}:"
        return "\n".join([header, *(_cut(line, chars) for line in lines)])
