"""A forward-looking surface sensor (issue 23): heights of the sea surface at M ranges ahead
along the track, at its own rate, with noise, dropouts and the shadowing of troughs behind
crests at grazing angles.

Defaults are those of a scanning automotive lidar of the Velodyne VLP-16 ("Puck") class
(Velodyne LiDAR, VLP-16 datasheet 63-9229 and user manual 63-9243: range up to 100 m,
+-3 cm typical accuracy, 5-20 Hz rotation rate): 40 samples from 10 m to 100 m ahead,
5 Hz (its slowest rotation), 3 cm noise, 10 % of the samples without a return (water
returns little at grazing incidence: docs/paper-notes.md 36). The sensor is taken as
stabilised in pitch (it samples along the track whatever the attitude) and its samples as
simultaneous within a scan.

A sample is the height of the surface relative to the sensor (m, up: eta(x + r, t) -
h_cal(t), negative), at the along-track range r ahead of the aircraft; NaN when there is no
return (a dropout, or a shadowed point). Truth heights come from the plant's one wave sum
(``sitl_plant._wavesum.wave_elevations``: ``wave_point``'s eta at each sample, bit for bit;
any heading, a spread sea too). Shadowing (optional):
a point is hidden when the surface at a nearer sample rises above the line of sight from the
sensor to it.

Off by default: the plant and its compiled core are unchanged; the scan is its own compiled
function (:func:`preview_scan`), called by the loops (the SITL's process, the in-process
runner) only when the sensor is on, with its own random stream (``RandomStreams.preview``).
No I/O here.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seaskim._jit import cache_depends_on
from sitl_plant import _wavesum
from sitl_plant._wavesum import WaveComponents, wave_elevations

cache_depends_on(__file__, _wavesum.__file__)

MAX_POINTS = 56
"""Samples a scan may hold: DEBUG_FLOAT_ARRAY's 58 floats less the first range and the
spacing (docs/protocol.md)."""


@dataclass(frozen=True)
class PreviewParams:
    """The forward-looking sensor's settings (SI; module doc for the defaults' source)."""

    range_min_m: float = 10.0
    range_max_m: float = 100.0
    points: int = 40
    rate_hz: float = 5.0
    noise_std_m: float = 0.03
    dropout_prob: float = 0.1
    shadowing: bool = True

    def __post_init__(self) -> None:
        for name in ("range_min_m", "range_max_m", "rate_hz", "noise_std_m", "dropout_prob"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"preview {name} must be finite, got {v!r}")
        if not 0.0 <= self.range_min_m < self.range_max_m <= 2000.0:
            raise ValueError(f"preview ranges must satisfy 0 <= min < max <= 2000 m, got "
                             f"{self.range_min_m:g}..{self.range_max_m:g}")
        if isinstance(self.points, bool) or not isinstance(self.points, int) or not (
                2 <= self.points <= MAX_POINTS):
            raise ValueError(f"preview points must be an integer in [2, {MAX_POINTS}], got "
                             f"{self.points!r}")
        if not 0.0 < self.rate_hz <= 100.0:
            raise ValueError(f"preview rate must be in (0, 100] Hz, got {self.rate_hz:g}")
        if self.noise_std_m < 0.0 or self.noise_std_m > 10.0:
            raise ValueError(f"preview noise must be in [0, 10] m, got {self.noise_std_m:g}")
        if not 0.0 <= self.dropout_prob < 1.0:
            raise ValueError(f"preview dropout must be in [0, 1), got {self.dropout_prob:g}")

    @property
    def spacing_m(self) -> float:
        return (self.range_max_m - self.range_min_m) / (self.points - 1)

    def every_frames(self, sensor_rate_hz: float) -> int:
        """A scan every this many frames (at least 1)."""
        return max(1, int(round(sensor_rate_hz / self.rate_hz)))


@njit(cache=True)
def preview_scan(waves: WaveComponents, t_s: float, x_m: float, h_cal_m: float,
                 range_min_m: float, spacing_m: float, noise_std_m: float,
                 dropout_prob: float, shadowing: bool, noise: NDArray[np.float64],
                 drops: NDArray[np.float64], out: NDArray[np.float64]) -> int:
    """One scan into ``out`` (n = len(out) samples): the surface height relative to the
    sensor at ``x_m + range_min_m + j spacing_m`` at time ``t_s`` (m, up), plus
    ``noise_std_m noise[j]``; NaN where ``drops[j] < dropout_prob`` or shadowed. ``noise``
    (standard normal) and ``drops`` (uniform [0, 1)) are drawn by the caller, n each, every
    scan, so the stream does not depend on what is shadowed. Returns the NaN count."""
    n = out.shape[0]
    x_j = np.empty(n)
    for j in range(n):
        x_j[j] = x_m + (range_min_m + j * spacing_m)
    truth = np.empty(n)
    wave_elevations(waves, t_s, x_j, np.empty((n, waves.amplitude_m.shape[0])), truth)
    for j in range(n):
        truth[j] = truth[j] - h_cal_m
    missing = 0
    for j in range(n):
        hidden = drops[j] < dropout_prob
        if shadowing and not hidden:
            r_j = range_min_m + j * spacing_m
            for i in range(j):  # a nearer sample above the line of sight to this one
                r_i = range_min_m + i * spacing_m
                if r_j > 0.0 and truth[i] > truth[j] * r_i / r_j:
                    hidden = True
                    break
        if hidden:
            out[j] = math.nan
            missing += 1
        else:
            out[j] = truth[j] + noise_std_m * noise[j]
    return missing


@njit(cache=True)
def preview_scan_drawn(waves: WaveComponents, rng: np.random.Generator, t_s: float,
                       x_m: float, h_cal_m: float, range_min_m: float, spacing_m: float,
                       noise_std_m: float, dropout_prob: float, shadowing: bool,
                       out: NDArray[np.float64]) -> int:
    """:func:`preview_scan` with this scan's draws from ``rng`` (n normals, then n
    uniforms), drawn in compiled code (the same draws whichever loop calls it)."""
    n = out.shape[0]
    noise = rng.standard_normal(n)
    drops = rng.random(n)
    return preview_scan(waves, t_s, x_m, h_cal_m, range_min_m, spacing_m, noise_std_m,
                        dropout_prob, shadowing, noise, drops, out)  # type: ignore[arg-type]


def scan(waves: WaveComponents, p: PreviewParams, rng: np.random.Generator, t_s: float,
         x_m: float, h_cal_m: float, out: NDArray[np.float64]) -> int:
    """:func:`preview_scan_drawn` with ``p``'s settings; ``out`` has ``p.points``
    elements."""
    return int(preview_scan_drawn(waves, rng, t_s, x_m, h_cal_m, p.range_min_m, p.spacing_m,
                                  p.noise_std_m, p.dropout_prob, p.shadowing, out))


# ---- the command line (sitl-plant, gcs fly, gcs sim) ---------------------------------------
_FLAGS: tuple[tuple[str, str, type, str], ...] = (
    ("--preview-range-min", "preview_range_min", float, "nearest sample ahead (m; default 10)"),
    ("--preview-range-max", "preview_range_max", float, "farthest sample ahead (m; default 100)"),
    ("--preview-points", "preview_points", int,
     f"samples per scan (2..{MAX_POINTS}; default 40)"),
    ("--preview-rate", "preview_rate", float, "scans per second (Hz; default 5)"),
    ("--preview-noise", "preview_noise", float, "sample noise std (m; default 0.03)"),
    ("--preview-dropout", "preview_dropout", float,
     "probability of a sample without a return (default 0.1)"),
)
_DEFAULTS = PreviewParams()
_DEFAULT_OF = {"preview_range_min": _DEFAULTS.range_min_m,
               "preview_range_max": _DEFAULTS.range_max_m,
               "preview_points": _DEFAULTS.points, "preview_rate": _DEFAULTS.rate_hz,
               "preview_noise": _DEFAULTS.noise_std_m,
               "preview_dropout": _DEFAULTS.dropout_prob}


def add_preview_options(p: argparse.ArgumentParser) -> None:
    """``--preview`` and the sensor's settings."""
    p.add_argument("--preview", action="store_true",
                   help="fly with the forward-looking surface sensor (a VLP-16-class lidar: "
                        "heights of the sea ahead on the plant link, DEBUG_FLOAT_ARRAY; "
                        "docs/preview.md)")
    for flag, dest, kind, text in _FLAGS:
        p.add_argument(flag, dest=dest, type=kind, default=None, help=text)
    p.add_argument("--preview-no-shadowing", dest="preview_no_shadowing", action="store_true",
                   help="no shadowing of troughs behind crests")


def preview_settings(args: argparse.Namespace) -> PreviewParams | None:
    """The flags' sensor (None: off); ValueError names a bad value."""
    given = {dest: getattr(args, dest, None) for _, dest, _, _ in _FLAGS}
    if not getattr(args, "preview", False):
        if any(v is not None for v in given.values()):
            raise ValueError("--preview-* settings need --preview")
        return None
    v = {dest: _DEFAULT_OF[dest] if value is None else value for dest, value in given.items()}
    return PreviewParams(v["preview_range_min"], v["preview_range_max"], int(v["preview_points"]),
                         v["preview_rate"], v["preview_noise"], v["preview_dropout"],
                         not getattr(args, "preview_no_shadowing", False))


def preview_argv(p: PreviewParams | None) -> list[str]:
    """The flags of ``p`` for a child ``sitl-plant``."""
    if p is None:
        return []
    out = ["--preview", "--preview-range-min", repr(p.range_min_m), "--preview-range-max",
           repr(p.range_max_m), "--preview-points", str(p.points), "--preview-rate",
           repr(p.rate_hz), "--preview-noise", repr(p.noise_std_m), "--preview-dropout",
           repr(p.dropout_prob)]
    return out + ([] if p.shadowing else ["--preview-no-shadowing"])
