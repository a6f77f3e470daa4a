"""Prediction error of the deterministic sea-wave prediction against the truth, by horizon
(docs/preview.md; issue 23 item 2).

    .venv/bin/python scripts/preview_error.py [--scans 600]

An aircraft flies straight and level at 25 m/s, 15 m above mean sea level, through the
realistic preset's sea (its seed 1 sea); the forward-looking sensor (sitl_plant.preview, its
defaults: noise, dropouts, shadowing) scans it and ``autopilot.preview.Predictor`` fits
each window. After each fit (past the first 5 s) the surface predicted at the aircraft's
position tau seconds ahead is compared with the plant's wave sum there. Prints, per sea,
the RMS error over the surface's standard deviation for each tau.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from autopilot.preview import Predictor, PredictorParams
from sitl_plant._wavesum import wave_point
from sitl_plant.preview import PreviewParams, scan
from sitl_plant.waves import sea_state, synthesize

TAUS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
SEAS = ((5, 180.0, 0.0), (5, 180.0, 10.0), (5, 0.0, 0.0), (5, 0.0, 10.0), (7, 180.0, 0.0),
        (7, 180.0, 10.0))


def error_by_horizon(level: int, heading_deg: float, spread_s: float, n_scans: int = 600,
                     speed_m_s: float = 25.0, height_m: float = 15.0, seed: int = 1,
                     sensor: PreviewParams | None = None,
                     params: PredictorParams | None = None,
                     taus: tuple[float, ...] = TAUS) -> tuple[list[float], float, float]:
    """(RMS error / surface std for each tau, the surface std (m), the model's horizon (s))."""
    p = sensor or PreviewParams()
    enc = "head" if heading_deg > 90.0 else "following"
    wf = synthesize(sea_state(level, "realistic"), np.random.default_rng(seed), 128, enc,
                    heading_rad=math.radians(heading_deg), spread_s=spread_s,
                    direction_rng=np.random.default_rng(seed + 1000))
    waves = wf.components()
    pred = Predictor(params)
    out = np.zeros(p.points)
    rng = np.random.default_rng(seed + 2000)
    errs: list[list[float]] = [[] for _ in taus]
    truth_here: list[float] = []
    for k in range(n_scans):
        t = k / p.rate_hz
        x = speed_m_s * t
        scan(waves, p, rng, t, x, height_m, out)
        if pred.scan(t, x, height_m, p.range_min_m, p.spacing_m, out) and t > 5.0:
            for i, tau in enumerate(taus):
                xa = x + speed_m_s * tau
                e = pred.at(t + tau, xa, speed_m_s)[0]
                errs[i].append(e - wave_point(waves, t + tau, xa, 0.0, 0.0)[0])
            truth_here.append(wave_point(waves, t, x, 0.0, 0.0)[0])
    sd = float(np.std(truth_here))
    return ([float(np.sqrt(np.mean(np.square(e)))) / sd for e in errs], sd,
            float(pred.model[0]["horizon_s"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scans", type=int, default=600)
    args = ap.parse_args()
    print("| level | heading (deg) | spread s | surface std (m) | zone (s) | "
          + " | ".join(f"{t:g} s" for t in TAUS) + " |")
    print("|---" * (5 + len(TAUS)) + "|")
    for level, heading, spread in SEAS:
        rel, sd, zone = error_by_horizon(level, heading, spread, args.scans)
        print(f"| {level} | {heading:g} | {spread:g} | {sd:.2f} | {zone:.2f} | "
              + " | ".join(f"{r:.2f}" for r in rel) + " |")


if __name__ == "__main__":
    main()
