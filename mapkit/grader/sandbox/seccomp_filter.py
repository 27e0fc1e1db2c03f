"""The system calls a submission may not make, as a seccomp filter; and a keyring of its own.

Written here as a classic BPF program (``struct sock_filter``, packed with
``struct``) rather than through libseccomp's Python binding: the list is
short, the program is twenty-odd instructions, and the grader then needs
no package beyond the standard library in the jail or in a Gradescope
image. Each denied call fails with ``EPERM`` (``clone3`` with ``ENOSYS``,
so that the C library falls back to ``clone``, whose flags a filter can
read); nothing is killed, so a submission that tries one gets an error it
can see, and the run goes on.

Denied: the kernel keyring (``add_key``, ``request_key`` and, once the
child has joined its own session keyring, ``keyctl``), ``ptrace``,
``process_vm_readv``/``writev``, ``bpf``, ``perf_event_open``,
``userfaultfd``, ``io_uring_setup``, ``inotify`` and ``fanotify`` (the jail
binds the interpreter's files read-only from the host, and a watch on one
sees every process on the machine that opens it: a channel between runs
that run at once), every way to mount, and a new user namespace
(``unshare`` or ``clone`` with ``CLONE_NEWUSER``). A call from another
ABI (32-bit ``int 0x80``, x32) fails whatever it is.

``program(with_keyctl)`` builds it for this machine (x86-64 or arm64;
None elsewhere). bubblewrap loads the program without ``keyctl``
(``--seccomp FD``) before it starts the child; the child, in every mode,
joins a fresh anonymous session keyring (``join_fresh_session_keyring``)
and then loads the whole program (``install``) before any of the
submission's code exists in it. Filters stack: the second only denies more.

>>> len(program(True) or b"\\0" * 8) % 8
0
"""

from __future__ import annotations

import ctypes
import errno
import platform
import struct
import sys

__all__ = ["install", "join_fresh_session_keyring", "program", "syscall_number"]

_AUDIT_ARCH = {"x86_64": 0xC000003E, "aarch64": 0xC00000B7}
_X32_BIT = 0x40000000  # x86-64's x32 ABI marks its calls with this bit
# The calls denied, by name: their numbers on each machine this filter knows.
_NUMBERS: dict[str, dict[str, int]] = {
    "x86_64": {
        "add_key": 248,
        "request_key": 249,
        "keyctl": 250,
        "ptrace": 101,
        "process_vm_readv": 310,
        "process_vm_writev": 311,
        "bpf": 321,
        "perf_event_open": 298,
        "userfaultfd": 323,
        "io_uring_setup": 425,
        "inotify_init": 253,
        "inotify_init1": 294,
        "fanotify_init": 300,
        "mount": 165,
        "umount2": 166,
        "pivot_root": 155,
        "open_tree": 428,
        "move_mount": 429,
        "fsopen": 430,
        "fsconfig": 431,
        "fsmount": 432,
        "fspick": 433,
        "mount_setattr": 442,
        "unshare": 272,
        "clone": 56,
        "clone3": 435,
    },
    "aarch64": {
        "add_key": 217,
        "request_key": 218,
        "keyctl": 219,
        "ptrace": 117,
        "process_vm_readv": 270,
        "process_vm_writev": 271,
        "bpf": 280,
        "perf_event_open": 241,
        "userfaultfd": 282,
        "io_uring_setup": 425,
        "inotify_init1": 26,
        "fanotify_init": 262,
        "mount": 40,
        "umount2": 39,
        "pivot_root": 41,
        "open_tree": 428,
        "move_mount": 429,
        "fsopen": 430,
        "fsconfig": 431,
        "fsmount": 432,
        "fspick": 433,
        "mount_setattr": 442,
        "unshare": 97,
        "clone": 220,
        "clone3": 435,
    },
}
_ALWAYS_DENIED = tuple(name for name in _NUMBERS["x86_64"] if name not in ("keyctl", "unshare", "clone", "clone3"))
_CLONE_NEWUSER = 0x10000000

# Classic BPF, as seccomp reads it: (code, jump if true, jump if false, constant).
_LOAD = 0x20  # BPF_LD | BPF_W | BPF_ABS: load a 32-bit word of struct seccomp_data
_JEQ = 0x15  # BPF_JMP | BPF_JEQ | BPF_K
_JGE = 0x35  # BPF_JMP | BPF_JGE | BPF_K
_JSET = 0x45  # BPF_JMP | BPF_JSET | BPF_K
_RET = 0x06  # BPF_RET | BPF_K
_ALLOW = 0x7FFF0000
_ERRNO = 0x00050000
_NR_AT, _ARCH_AT, _ARG0_AT = 0, 4, 16  # offsets in struct seccomp_data (arg0's low half: little-endian)
_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_SECCOMP = 22
_SECCOMP_MODE_FILTER = 2
_KEYCTL_JOIN_SESSION_KEYRING = 1


def _machine() -> str:
    """This machine's name in ``_NUMBERS``; "" off Linux, whose call numbers these are not."""
    if not sys.platform.startswith("linux"):
        return ""
    return platform.machine().lower().replace("amd64", "x86_64").replace("arm64", "aarch64")


def syscall_number(name: str) -> int | None:
    """The number of the system call ``name`` on this machine, among those the filter knows."""
    return _NUMBERS.get(_machine(), {}).get(name)


def program(with_keyctl: bool) -> bytes | None:
    """The filter for this machine as ``struct sock_filter`` bytes; None on a machine it does not know."""
    machine = _machine()
    numbers = _NUMBERS.get(machine)
    if numbers is None:
        return None
    # A call a machine does not have (arm64 has no inotify_init) needs no rule there.
    denied = [numbers[name] for name in _ALWAYS_DENIED if name in numbers]
    denied += [numbers["keyctl"]] if with_keyctl else []
    # Instructions with symbolic jump targets ("deny", "nosys", "flags"), resolved below.
    code: list[tuple[int, int | str, int | str, int]] = [
        (_LOAD, 0, 0, _ARCH_AT),
        (_JEQ, 0, "deny", _AUDIT_ARCH[machine]),
        (_LOAD, 0, 0, _NR_AT),
    ]
    if machine == "x86_64":
        code.append((_JGE, "deny", 0, _X32_BIT))
    code += [(_JEQ, "deny", 0, number) for number in denied]
    code += [
        (_JEQ, "flags", 0, numbers["clone"]),
        (_JEQ, "flags", 0, numbers["unshare"]),
        (_JEQ, "nosys", 0, numbers["clone3"]),
        (_RET, 0, 0, _ALLOW),
    ]
    labels = {"flags": len(code)}
    code += [(_LOAD, 0, 0, _ARG0_AT), (_JSET, "deny", 0, _CLONE_NEWUSER), (_RET, 0, 0, _ALLOW)]
    labels["deny"] = len(code)
    code.append((_RET, 0, 0, _ERRNO | errno.EPERM))
    labels["nosys"] = len(code)
    code.append((_RET, 0, 0, _ERRNO | errno.ENOSYS))
    packed = b""
    for index, (op, if_true, if_false, constant) in enumerate(code):
        # A jump counts the instructions it skips after the next one.
        true = labels[if_true] - index - 1 if isinstance(if_true, str) else if_true
        false = labels[if_false] - index - 1 if isinstance(if_false, str) else if_false
        packed += struct.pack("=HBBI", op, true, false, constant)
    return packed


class _Program(ctypes.Structure):
    _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(None, use_errno=True)


def install(filter_bytes: bytes) -> None:
    """Load ``filter_bytes`` for this thread and every process it starts; ``OSError`` if the kernel refuses."""
    libc = _libc()
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        number = ctypes.get_errno()
        raise OSError(number, f"cannot set no_new_privs: {errno.errorcode.get(number, number)}")
    instructions = ctypes.create_string_buffer(filter_bytes, len(filter_bytes))
    fprog = _Program(len(filter_bytes) // 8, ctypes.cast(instructions, ctypes.c_void_p))
    libc.prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_void_p, ctypes.c_ulong, ctypes.c_ulong]
    if libc.prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, ctypes.addressof(fprog), 0, 0) != 0:
        number = ctypes.get_errno()
        raise OSError(number, f"cannot load the seccomp filter: {errno.errorcode.get(number, number)}")


def join_fresh_session_keyring() -> str:
    """Leave the session keyring the grader was started in for a new, empty, anonymous one; what happened.

    Docker and a pam_keyinit login give every process a session keyring,
    which outlives a run: joined anew, a run holds nothing of another's.
    """
    number = syscall_number("keyctl")
    if number is None:
        return "no keyring: an unknown machine"
    libc = _libc()
    libc.syscall.restype = ctypes.c_long
    serial = libc.syscall(ctypes.c_long(number), ctypes.c_long(_KEYCTL_JOIN_SESSION_KEYRING), None)
    if serial < 0:
        code = ctypes.get_errno()
        if code in (errno.ENOSYS, errno.EOPNOTSUPP):
            return "no keyring in this kernel"
        raise OSError(code, f"cannot join a fresh session keyring: {errno.errorcode.get(code, code)}")
    return "a fresh session keyring"
