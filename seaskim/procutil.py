"""Process plumbing shared by ``sitl-plant`` and ``autopilot`` (I/O allowed here, no maths).

- :class:`StopFlag`: SIGINT/SIGTERM/SIGHUP only set a flag; the loop finishes its step, then
  closes its files (issue 12 item 8: a signal never lands inside ``print`` or ``close``).
- :func:`stop_signals_blocked`: start a child process with those signals blocked, so that one
  sent to the whole process group (a terminal's Ctrl-C) while its interpreter starts waits
  for its :meth:`StopFlag.install` instead of killing it (issue 24 item 4).
- :func:`die_with_parent`: Linux ``PR_SET_PDEATHSIG``, so a ``kill -9`` of ``gcs sim`` takes
  its children along (item 7).
- :func:`write_text_atomic`: temporary file + rename, so a summary is whole or absent.
- :func:`plant_signing_key`: the plant-link signing key (``--plant-signing-key`` or the
  ``SEASKIM_PLANT_KEY`` environment variable that ``gcs sim`` sets per flight).
"""

from __future__ import annotations

import argparse
import ctypes
import io
import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import TextIO

from seaskim.outcomes import ExitCode
from seaskim.signing import load_signing_key

EXIT_OUTPUT = ExitCode.WRITE_FAILED
"""Exit code of either process when an output file cannot be written (disk full, ...)."""

PLANT_KEY_ENV = "SEASKIM_PLANT_KEY"
"""Environment variable with the plant-link signing key (64 hex digits)."""

_PR_SET_PDEATHSIG = 1


class StopFlag:
    """Set by a signal; read by the process loop between steps."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __init__(self) -> None:
        self.signame: str | None = None

    def _handler(self, signum: int, frame: FrameType | None) -> None:
        if self.signame is None:
            self.signame = signal.Signals(signum).name

    def install(self) -> StopFlag:
        """Route SIGINT, SIGTERM and SIGHUP here (main thread only), then unblock them: a
        process started by :func:`stop_signals_blocked` gets the signals that came during its
        start-up now, as a set flag. Idempotent."""
        for s in self.SIGNALS:
            signal.signal(s, self._handler)
        if hasattr(signal, "pthread_sigmask"):
            signal.pthread_sigmask(signal.SIG_UNBLOCK, self.SIGNALS)
        return self

    def ignore_from_now(self) -> None:
        """The process is ending (its files closed, its exit code known): SIGINT, SIGTERM
        and SIGHUP are ignored from here on. Python's finalisation gives a signal with a
        Python handler back its default action, so a Ctrl-C to the process group in the last
        milliseconds of a process that has done its work would kill it and change its exit
        code (seen: a plant that had completed reported as killed by SIGINT); an ignored one
        stays ignored to the end."""
        for s in self.SIGNALS:
            signal.signal(s, signal.SIG_IGN)

    def clear(self) -> None:
        """Forget a signal (a caller that runs several commands in one process)."""
        self.signame = None

    def __bool__(self) -> bool:
        return self.signame is not None


STOP = StopFlag()
"""The process's one stop flag (installed by each ``__main__`` before its imports)."""


@contextmanager
def stop_signals_blocked() -> Iterator[None]:
    """Block SIGINT, SIGTERM and SIGHUP in the calling thread while the body runs.

    A process started in the body inherits them blocked (the mask survives fork and exec,
    and Python's start-up leaves it alone): a signal to the whole process group before its
    ``STOP.install()`` (the interpreter's start-up, the first imports) stays pending until
    that call unblocks it, and then only sets its flag. Without this, a Ctrl-C in that window
    killed the child (SIGTERM, or SIGINT before Python's handler) or raised a
    KeyboardInterrupt traceback, and ``gcs sim`` saw a dead process. A signal to this process
    meanwhile is not lost: it waits until the body ends (or another thread takes it)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, StopFlag.SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def die_with_parent(parent_pid: int) -> bool:
    """Ask the kernel to send SIGTERM when the parent dies (Linux); False if the parent is
    already gone (then the caller should exit). Elsewhere only the check is made."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    except (OSError, AttributeError):
        pass
    return os.getppid() == parent_pid


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: readers see the old
    file, the whole new one, or none; never half of it. OSError (disk full) leaves no
    temporary file behind."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise


def plant_signing_key(path: Path | None) -> bytes | None:
    """The plant-link key: from ``path`` (64 hex digits or a passphrase, as ``--signing-key``)
    or else from $SEASKIM_PLANT_KEY (64 hex digits); None = unsigned. ValueError if bad."""
    if path is not None:
        return load_signing_key(path)
    env = os.environ.get(PLANT_KEY_ENV)
    if not env:
        return None
    try:
        raw = bytes.fromhex(env)
    except ValueError:
        raw = b""
    if len(raw) != 32:
        raise ValueError(f"${PLANT_KEY_ENV} must be 64 hex digits")
    return raw


class ParentGone(Exception):
    """``--parent-pid`` named a process that is no longer this one's parent."""


def add_link_guard_options(p: argparse.ArgumentParser) -> None:
    """``--plant-signing-key`` and ``--parent-pid``, the same in both processes."""
    p.add_argument("--plant-signing-key", type=Path, default=None, metavar="FILE",
                   help="MAVLink 2 signing on the plant link (64 hex digits or a passphrase); "
                        f"default: ${PLANT_KEY_ENV} if set (gcs sim sets a new key per "
                        "flight), else unsigned. Both processes need the same key")
    p.add_argument("--parent-pid", type=int, default=None, metavar="PID",
                   help="exit (as on SIGTERM) when this parent process dies (gcs sim passes "
                        "its own pid, so a kill -9 of gcs sim leaves no process behind)")


def link_guard(args: argparse.Namespace) -> bytes | None:
    """Apply ``--parent-pid`` (raise ParentGone if it is already gone) and return the
    plant-link signing key (None = unsigned); ValueError/OSError for a bad key."""
    if args.parent_pid is not None and not die_with_parent(args.parent_pid):
        raise ParentGone(args.parent_pid)
    return plant_signing_key(args.plant_signing_key)


class SafeStream(io.TextIOBase):
    """A text stream whose write/flush never raise: when ``gcs sim`` is killed its pipes
    close (BrokenPipeError), and stderr may sit on a full disk; a log line lost then must
    not turn an orderly stop into a traceback with half-closed files."""

    def __init__(self, inner: TextIO) -> None:
        super().__init__()
        self._inner = inner

    def write(self, s: str) -> int:
        try:
            return self._inner.write(s)
        except (OSError, ValueError):
            return len(s)

    def flush(self) -> None:
        try:
            self._inner.flush()
        except (OSError, ValueError):
            pass

    def isatty(self) -> bool:
        try:
            return self._inner.isatty()
        except (OSError, ValueError):
            return False

    def fileno(self) -> int:
        return self._inner.fileno()


def safe_std_streams() -> None:
    """Replace sys.stdout and sys.stderr by :class:`SafeStream` wrappers (idempotent)."""
    if not isinstance(sys.stdout, SafeStream):
        sys.stdout = SafeStream(sys.stdout)
    if not isinstance(sys.stderr, SafeStream):
        sys.stderr = SafeStream(sys.stderr)
