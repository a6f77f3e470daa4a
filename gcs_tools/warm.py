"""``gcs warm``: fill numba's cache ahead, so that no flight waits for the compiler.

A cold start (a fresh install, an update, another ``NUMBA_CACHE_DIR``, an edited law file)
compiles the flight code for tens of seconds. This runs, in parallel worker processes (one a
core, at most :data:`TARGETS`' count), what each kind of flight compiles:

- ``autopilot``: the autopilot's start (``autopilot.process.compile_ahead``: the controller,
  the plant link's frame, signed and unsigned, the codec and the reference);
- ``plant``: the sitl-plant's start for the paper and the realistic preset (the plant, its
  compiled lockstep frame, ``sitl_plant.process.warm_up_frame``);
- ``in-process``: ``gcs fly`` / ``gcs reproduce`` / campaign workers: a short in-process flight
  of each preset (``gcs_tools.flight.loop.fly_frames``) and its metrics (those of ``gcs sim``'s
  summary too).

On a warm cache each step loads in well under a second, so ``gcs warm`` is cheap to repeat;
``scripts/setup.sh`` runs it every time. The workers are this module run as a script
(``python -m gcs_tools.warm TARGET ...``, :func:`plan` shares the targets out); each prints
``DONE TARGET SECONDS`` on stdout as it finishes one.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from seaskim.compile_progress import CompileSteps


def _autopilot(steps: CompileSteps) -> None:
    from autopilot.process import compile_ahead
    compile_ahead(steps)


def _plant(steps: CompileSteps) -> None:
    # the plant's own modules only (as the sitl-plant process: gcs_tools.flight would import
    # the controller, whose compile is the autopilot target's)
    import argparse
    from dataclasses import replace

    import numpy as np

    from sitl_plant.plant import Plant, PlantConfig
    from sitl_plant.preview import PreviewParams
    from sitl_plant.process import warm_up_frame
    from sitl_plant.sensor_options import add_sensor_options, sensor_settings
    from sitl_plant.waves import Encounter, Preset, sea_state
    options = argparse.ArgumentParser()
    add_sensor_options(options)
    presets: tuple[tuple[Preset, Encounter], ...] = (("paper", "fixed"), ("realistic", "head"))
    for preset, encounter in presets:
        sensors = sensor_settings(options.parse_args([]), preset)
        config = PlantConfig(sea=sea_state(5, preset), encounter=encounter,
                             altimeter=sensors.altimeter, ins=sensors.ins,
                             wave_cutoff_fp=sensors.wave_cutoff_fp,
                             n_wave_components=sensors.n_wave_components)
        with steps.step(f"the plant ({preset} preset)"):
            plant = Plant(replace(config, preview=PreviewParams()))
            plant.preview_scan(np.zeros(PreviewParams().points))  # the --preview scan
            warm_up_frame(config)


def _in_process(steps: CompileSteps) -> None:
    from autopilot.reference import PaperScenario
    from gcs_tools.flight import FlightSpec, fly
    for spec in (FlightSpec(), FlightSpec(controller="ndoab-lift", preset="realistic",
                                          encounter="head", sea_level=5)):
        with steps.step(f"an in-process flight ({spec.preset} preset) and its metrics"):
            fly(spec.with_(scenario=PaperScenario(duration_s=2.0))).metrics()


TARGETS: dict[str, tuple[int, float, Callable[[CompileSteps], None]]] = {
    "plant": (2, 17.0, _plant),
    "autopilot": (3, 16.0, _autopilot),
    "in-process": (2, 8.0, _in_process),
}
"""Name: (its steps, its cold seconds on a 2-core machine (benchmarks/cold_start.py), what
it runs)."""


def plan(names: list[str], n_workers: int) -> list[list[str]]:
    """The targets shared out among ``n_workers`` processes, longest first to the least
    loaded one; a process runs its list in one interpreter (shared imports and loads)."""
    loads = [0.0] * n_workers
    chains: list[list[str]] = [[] for _ in range(n_workers)]
    for name in sorted(names, key=lambda n: -TARGETS[n][1]):
        k = loads.index(min(loads))
        chains[k].append(name)
        loads[k] += TARGETS[name][1]
    return [c for c in chains if c]


@dataclass
class WarmReport:
    """What :func:`warm` did: seconds per target, and the targets that failed (their
    worker's stderr tail)."""

    seconds: dict[str, float] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0


class _Worker:
    """One ``python -m gcs_tools.warm T1 T2 ...`` process; its DONE lines read as they come."""

    def __init__(self, chain: list[str], report: WarmReport) -> None:
        self.chain, self.report = chain, report
        self.started_s = time.monotonic()
        self.stderr: list[str] = []
        self.proc = subprocess.Popen([sys.executable, "-m", "gcs_tools.warm", *chain],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            self._err = threading.Thread(target=self._pump_err, daemon=True)
            self._out = threading.Thread(target=self._pump_out, daemon=True)
            self._err.start()
            self._out.start()
        except BaseException:  # interrupted before the caller holds it: leave nothing behind
            self.proc.kill()
            self.proc.wait()
            raise

    def _pump_err(self) -> None:
        assert self.proc.stderr is not None
        self.stderr.extend(line.rstrip() for line in self.proc.stderr)

    def _pump_out(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            parts = line.split()
            if len(parts) == 3 and parts[0] == "DONE" and parts[1] in self.chain:
                self.report.seconds[parts[1]] = float(parts[2])

    def current(self) -> str | None:
        """The target it is on now (None: all done)."""
        return next((n for n in self.chain if n not in self.report.seconds), None)

    def end(self) -> None:
        """After the process has exited: its targets without DONE failed."""
        self._out.join(2.0)
        self._err.join(2.0)
        for n in self.chain:
            if n not in self.report.seconds:
                self.report.failed[n] = ("\n".join(self.stderr[-12:])
                                         or f"exit code {self.proc.returncode}")


def warm(targets: list[str] | None = None, workers: int | None = None,
         say: Callable[[str, bool], None] | None = None) -> WarmReport:
    """Run ``targets`` (default: all) in ``workers`` processes (default: one a core), each a
    fresh interpreter with this environment (its ``NUMBA_CACHE_DIR``). ``say(line, ended)``
    gets a progress line every turn, ``ended`` True when a target has just ended."""
    names = list(TARGETS) if targets is None else list(dict.fromkeys(targets))
    for n in names:
        if n not in TARGETS:
            raise ValueError(f"unknown target {n!r} (choose from {', '.join(TARGETS)})")
    report = WarmReport()
    t0 = time.monotonic()
    running: list[_Worker] = []

    def status() -> str:
        done = ", ".join(f"{n} {s:.1f} s" for n, s in report.seconds.items())
        busy = ", ".join(n for n in (w.current() for w in running) if n is not None)
        return (f"gcs warm: {len(report.seconds) + len(report.failed)}/{len(names)} done"
                + (f" [{done}]" if done else "")
                + (f"; on {busy} ({time.monotonic() - t0:.0f} s)" if busy else ""))

    try:  # the workers are started inside: an interrupt while starting them stops those begun
        for chain in plan(names, max(1, workers or os.cpu_count() or 1)):
            running.append(_Worker(chain, report))
        n_done = 0
        while running:
            for w in [w for w in running if w.proc.poll() is not None]:
                w.end()
                running.remove(w)
            n_now = len(report.seconds) + len(report.failed)
            if say is not None:
                say(status(), n_now > n_done)
            n_done = n_now
            time.sleep(0.05)
    finally:  # interrupted: no worker compiles on behind our back
        for w in running:
            w.proc.kill()
            w.proc.wait()
    report.wall_s = time.monotonic() - t0
    return report


def _worker(names: list[str]) -> int:
    for name in names:
        n_steps, _, target = TARGETS[name]
        t0 = time.perf_counter()
        target(CompileSteps(f"gcs warm ({name})", n_steps, note_after_s=1e9))
        print(f"DONE {name} {time.perf_counter() - t0:.3f}", flush=True)
    return 0


if __name__ == "__main__":
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")
    sys.exit(_worker(sys.argv[1:]))
