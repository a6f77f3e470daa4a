"""What a process says while numba compiles its flight code (I/O only, no maths).

A cold start (an empty numba cache: a fresh install, an update, an edited law file) compiles
for tens of seconds before a process can fly. :class:`CompileSteps` names each step a process
warms up and, for a step still running after ``note_after_s``, says so on the log: ::

    autopilot: compiling the controller (step 1 of 3) ...
    autopilot: still compiling the controller (step 1 of 3), 10 s
    autopilot: compiled in 14 s (once after an install or an update; `gcs warm` compiles ahead)

A step that loads from numba's cache ends well before ``note_after_s`` (2 s) and prints
nothing (on a very busy machine a load may take longer and be announced too).
The "still compiling" line every ``every_s`` is the process's sign of life: ``gcs sim`` waits
for a child as long as it keeps saying something (or spends CPU time on a step it announced),
not for a fixed time that a slow or busy machine can exceed (issue 19).

The lines come from a timer thread: numba's compiler is Python code and LLVM's passes run
in ctypes calls, both of which let another thread print.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

COMPILING = "compiling"
"""The word every announcement of a compile step contains (``gcs sim`` looks for it)."""


class CompileSteps:
    """Named warm-up steps of one process, announced when they take long (module doc)."""

    def __init__(self, who: str, n_steps: int, log: TextIO | None = None,
                 note_after_s: float = 2.0, every_s: float = 10.0) -> None:
        self.who, self.n_steps = who, n_steps
        self._log = log
        self.note_after_s, self.every_s = note_after_s, every_s
        self.done_steps = 0
        self.total_s = 0.0
        self.announced = False
        self._lock = threading.Lock()

    def _say(self, text: str) -> None:
        log = sys.stderr if self._log is None else self._log  # at call time (SafeStream)
        with self._lock:
            print(f"{self.who}: {text}", file=log, flush=True)

    @contextmanager
    def step(self, what: str) -> Iterator[None]:
        """Run the body as the next step, called ``what`` ("the controller")."""
        self.done_steps += 1
        label = f"{what} (step {self.done_steps} of {max(self.n_steps, self.done_steps)})"
        finished = threading.Event()
        t0 = time.monotonic()

        def watch() -> None:
            if finished.wait(self.note_after_s):
                return
            self.announced = True
            self._say(f"{COMPILING} {label} ...")
            while not finished.wait(self.every_s):
                self._say(f"still {COMPILING} {label}, {time.monotonic() - t0:.0f} s")

        watcher = threading.Thread(target=watch, name=f"compile-{self.done_steps}", daemon=True)
        watcher.start()
        try:
            yield
        finally:
            finished.set()
            watcher.join()
            self.total_s += time.monotonic() - t0

    def finish(self) -> None:
        """Say how long the compile took, if any step was announced."""
        if self.announced:
            self._say(f"compiled in {self.total_s:.0f} s (once after an install or an update; "
                      "`gcs warm` compiles ahead)")
