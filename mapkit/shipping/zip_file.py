"""A zip archive whose bytes depend only on the files in it.

Entries are sorted by name, every one carries the same timestamp
(``ZIP_DATE``, the earliest a zip can hold), the permissions ``rw-r--r--``
of a Unix regular file (``rwxr-xr-x`` for the names given as executable)
and no extra fields, and is deflated at level 9. So
the same files give the same archive, which a course can check in or diff.
(The compressed bytes are those of the zlib that Python uses; two machines
with different zlib builds may compress differently, the files stay equal.)

>>> archive = deterministic_zip([("b.txt", b"2"), ("a.txt", b"1")])
>>> archive == deterministic_zip([("a.txt", b"1"), ("b.txt", b"2")])
True
>>> import io, zipfile
>>> [(i.filename, i.date_time, i.external_attr >> 16) for i in zipfile.ZipFile(io.BytesIO(archive)).infolist()]
[('a.txt', (1980, 1, 1, 0, 0, 0), 33188), ('b.txt', (1980, 1, 1, 0, 0, 0), 33188)]
"""

from __future__ import annotations

import io
import stat
import zipfile
from collections import Counter
from collections.abc import Collection, Iterable

__all__ = ["EXECUTABLE_MODE", "FILE_MODE", "ZIP_DATE", "deterministic_zip"]

ZIP_DATE = (1980, 1, 1, 0, 0, 0)
FILE_MODE = stat.S_IFREG | 0o644
EXECUTABLE_MODE = stat.S_IFREG | 0o755
_UNIX = 3  # the "made by" system that makes unzip honour the permissions


def deterministic_zip(files: Iterable[tuple[str, bytes]], executable: Collection[str] = ()) -> bytes:
    """The archive of ``files`` (name inside the archive, content); ValueError for a repeated name.

    The names in ``executable`` get ``EXECUTABLE_MODE``, every other file ``FILE_MODE``.
    """
    entries = sorted(files)
    repeated = sorted(name for name, count in Counter(name for name, _ in entries).items() if count > 1)
    if repeated:
        raise ValueError(f"the archive would hold {repeated[0]!r} twice")
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, content in entries:
            info = zipfile.ZipInfo(name, date_time=ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.create_system = _UNIX
            info.external_attr = (EXECUTABLE_MODE if name in executable else FILE_MODE) << 16
            archive.writestr(info, content, compresslevel=9)
    return buffer.getvalue()
