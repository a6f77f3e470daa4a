"""Golden traces: the same flights on a reference revision and on this tree, byte for byte.

    .venv/bin/python scripts/golden.py [--ref 0a501af] [--only SUBSTRING] [--no-sim]

Flies a set of short cases in-process (``gcs_tools.flight.fly``: the paper preset with every
law, the realistic preset in head and following seas with ndoab-lift, tecs and bs, every
height mode, noisy sensors with radar noise, dropout and latency and INS noise and drift,
footprint and point radars, a faster physics rate, impacts and an envelope stall, the
forward-looking sensor with ndoab-preview), the plant's Python methods
(``Plant.measure/truth/advance/state/reset``), the look-ahead's predictor alone
(``autopilot.preview.Predictor``: fits, the fade, ``surface_jets``) and two-process
``gcs sim`` flights of 10-25 s; takes the sha256 of every record array (the in-process
series, the methods' rows, the SITL's ``plant_truth`` and ``autopilot_debug`` records) and
compares them with the same cases on ``--ref``, checked out in a temporary git worktree and
run with this venv (its packages first on PYTHONPATH, as benchmarks/before_after.py does).
Prints case -> identical and exits 1 on any difference.

``--ref HEAD`` against the working tree's HEAD is the sanity check (ref vs ref).

A tree with the honest plant (issue 21) flies every realistic case with ``ideal_plant`` (the
flag set that keeps realistic flights as they were) unless the case sets it (the preview
cases on the honest plant); arrays and record columns the
reference does not have are listed as new, and only the reference's are compared.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_SHORT = {"cruise_s": 5.0, "descent_s": 15.0, "duration_s": 40.0}
_NOISY_RADAR = {"noise_std_m": 0.05, "rate_noise_std_m_s": 0.1, "bias_m": 0.02,
                "dropout_prob": 0.05, "latency_s": 0.03}
_NOISY_INS = {"h_noise_std_m": 0.02, "vz_noise_std_m_s": 0.05, "h_bias_drift_m_sqrt_s": 0.001}
_LAWS = ("ndoab", "bs", "pid", "smc", "ndi", "eso", "ldo", "ndoab-lift", "bs-lift", "tecs",
         "pid-lift")
_HEIGHT_MODES = ("follow", "mean", "clearance")

# name: FlightSpec keywords (``scenario``, ``altimeter``, ``ins`` as dicts of their fields;
# ``height_mode`` becomes the HGT_MODE parameter)
CASES: dict[str, dict[str, object]] = {
    **{f"paper-{law}": {"controller": law, "scenario": _SHORT} for law in _LAWS},
    "paper-ndoab-L4-seed3": {"controller": "ndoab", "sea_level": 4, "seed": 3,
                             "scenario": _SHORT},
    "paper-ndoab-footprint40": {"controller": "ndoab", "radar_beam_deg": 40.0,
                                "scenario": _SHORT},
    "paper-ndoab-noisy": {"controller": "ndoab", "seed": 3, "altimeter": _NOISY_RADAR,
                          "ins": _NOISY_INS, "scenario": _SHORT},
    "paper-ndoab-physics200": {"controller": "ndoab", "physics_rate_hz": 200.0,
                               "scenario": _SHORT},
    "realistic-fixed-pid-impact": {
        "controller": "pid", "preset": "realistic", "sea_level": 8, "radar_beam_deg": 0.0,
        "params": (("ALT_FLOOR", 1.0), ("H_MIN", 0.0)),
        "scenario": {"initial_h_m": 1.5, "final_h_m": 1.0, "cruise_s": 1.0, "descent_s": 5.0,
                     "duration_s": 30.0}},
    "realistic-head-tecs-footprint-impact": {
        "controller": "tecs", "preset": "realistic", "encounter": "head", "sea_level": 8,
        "params": (("ALT_FLOOR", 1.0), ("H_MIN", 0.0)),
        "scenario": {"initial_h_m": 1.5, "final_h_m": 1.0, "cruise_s": 1.0, "descent_s": 5.0,
                     "duration_s": 30.0}},
    "paper-ndoab-envelope-stall": {"controller": "ndoab", "cruise_speed_m_s": 19.0,
                                   "scenario": {"final_h_m": 10.0, "cruise_s": 1.0,
                                                "descent_s": 3.0, "duration_s": 30.0}},
    **{f"realistic-{enc}-{law}-{mode}": {
        "controller": law, "preset": "realistic", "encounter": enc, "sea_level": 5,
        "seed": 1, "height_mode": mode, "scenario": _SHORT}
       for enc in ("head", "following")
       for law in ("ndoab-lift", "bs-lift", "tecs", "pid-lift", "bs", "ndoab")
       for mode in _HEIGHT_MODES},
    "realistic-head-ndoab-lift-point": {"controller": "ndoab-lift", "preset": "realistic",
                                        "encounter": "head", "sea_level": 5,
                                        "radar_beam_deg": 0.0, "scenario": _SHORT},
    "realistic-following-tecs-point-noisy": {
        "controller": "tecs", "preset": "realistic", "encounter": "following", "sea_level": 6,
        "seed": 2, "radar_beam_deg": 0.0, "altimeter": _NOISY_RADAR, "ins": _NOISY_INS,
        "scenario": _SHORT},
    "realistic-head-ndoab-lift-footprint-noisy-clearance": {
        "controller": "ndoab-lift", "preset": "realistic", "encounter": "head", "sea_level": 6,
        "seed": 4, "height_mode": "clearance", "altimeter": _NOISY_RADAR, "ins": _NOISY_INS,
        "scenario": {"cruise_s": 5.0, "descent_s": 15.0, "duration_s": 60.0}},
    # the forward-looking sensor and ndoab-preview (issue 23): the honest plant (the
    # realistic preset's default, ``ideal_plant`` False) and the ideal one, both directions,
    # the sensor's settings varied (``preview``: PreviewParams fields)
    "preview-head-ndoab-preview-honest": {
        "controller": "ndoab-preview", "preset": "realistic", "encounter": "head",
        "sea_level": 5, "ideal_plant": False, "preview": {},
        "scenario": {"cruise_s": 5.0, "descent_s": 15.0, "duration_s": 60.0}},
    "preview-following-ndoab-preview-honest-seed2": {
        "controller": "ndoab-preview", "preset": "realistic", "encounter": "following",
        "sea_level": 5, "seed": 2, "ideal_plant": False, "preview": {}, "scenario": _SHORT},
    "preview-head-ndoab-preview-ideal-dense": {
        "controller": "ndoab-preview", "preset": "realistic", "encounter": "head",
        "sea_level": 6, "seed": 3, "preview": {
            "range_max_m": 150.0, "points": 56, "rate_hz": 10.0, "noise_std_m": 0.0,
            "dropout_prob": 0.0, "shadowing": False}, "scenario": _SHORT},
    "preview-head-ndoab-preview-ideal-sparse": {
        "controller": "ndoab-preview", "preset": "realistic", "encounter": "head",
        "sea_level": 5, "seed": 4, "preview": {
            "range_min_m": 5.0, "range_max_m": 60.0, "points": 12, "rate_hz": 2.0,
            "noise_std_m": 0.1, "dropout_prob": 0.3}, "scenario": _SHORT},
    "preview-head-ndoab-lift-sensor-on": {
        "controller": "ndoab-lift", "preset": "realistic", "encounter": "head",
        "sea_level": 5, "ideal_plant": False, "preview": {}, "scenario": _SHORT},
}

SIM_CASES: dict[str, list[str]] = {
    "sim-paper-ndoab": ["--duration", "10"],
    "sim-realistic-head-ndoab-lift-noisy": [
        "--duration", "10", "--preset", "realistic", "--encounter", "head", "--sea-state", "5",
        "--controller", "ndoab-lift", "--height-mode", "mean", "--seed", "2",
        "--radar-noise", "0.05", "--radar-dropout", "0.05", "--radar-latency", "0.03",
        "--ins-noise", "0.02", "--ins-bias-drift", "0.001"],
    "sim-realistic-head-ndoab-preview": [
        "--duration", "25", "--preset", "realistic", "--encounter", "head", "--sea-state", "5",
        "--controller", "ndoab-preview", "--preview"],
}

# run inside the tree under test (cwd and PYTHONPATH): prints {case: {array: sha256}}
_FLY = r"""
import hashlib, json, sys
from dataclasses import replace
import numpy as np
from autopilot.params import HEIGHT_MODES
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.ins import InsParams
from sitl_plant.plant import Plant

def sha(a):
    a = np.ascontiguousarray(a)
    return f"{a.dtype.str}{a.shape}:" + hashlib.sha256(a.tobytes()).hexdigest()

cases = json.loads(sys.argv[1])
out = {}
for name, kw in cases.items():
    kw = dict(kw)
    if "scenario" in kw:
        kw["scenario"] = PaperScenario(**kw["scenario"])
    if "altimeter" in kw:
        kw["altimeter"] = AltimeterParams(**kw["altimeter"])
    if "ins" in kw:
        kw["ins"] = InsParams(**kw["ins"])
    params = tuple(tuple(p) for p in kw.pop("params", ()))
    mode = kw.pop("height_mode", None)
    if mode is not None:
        params += (("HGT_MODE", float(HEIGHT_MODES.index(mode))),)
    kw["params"] = params
    if "preview" in kw:
        from sitl_plant.preview import PreviewParams
        kw["preview"] = PreviewParams(**kw["preview"])
    if "ideal_plant" in FlightSpec.__dataclass_fields__:  # the plant of before issue 21
        kw.setdefault("ideal_plant", True)  # unless a case asks for the honest plant
    r = fly(FlightSpec(**kw))
    h = {k: sha(v) for k, v in r.series.items()}
    h["outcome"] = f"{r.outcome.value} {r.steps}"
    out[name] = h
# the Plant's Python methods (measure, set_actuators, truth, advance, state); the Truth
# fields every revision has (issue 21 added the commands)
import math
TRUTH_V1 = ("t_s", "h_m", "h_cal_m", "eta_m", "eta_dot_m_s", "eta_ddot_m_s2", "d_m_s2",
            "thrust_n", "elevator_rad", "eta_radar_m", "load_factor", "envelope_mask")
spec = FlightSpec(preset="realistic", encounter="head", sea_level=5, seed=5,
                  altimeter=AltimeterParams(**json.loads(sys.argv[2])),
                  ins=InsParams(**json.loads(sys.argv[3])))
if "ideal_plant" in FlightSpec.__dataclass_fields__:
    spec = spec.with_(ideal_plant=True)
for beam in (0.0, 40.0):
    plant = Plant(spec.with_(radar_beam_deg=beam).plant_config())
    rows, states = [], []
    for k in range(600):
        m = plant.measure()
        applied = plant.set_actuators(plant.trim.thrust_n + 40.0 * math.sin(0.013 * k),
                                      plant.trim.elevator_rad - 0.02 * math.cos(0.007 * k))
        t = tuple(getattr(plant.truth(), f) for f in TRUTH_V1)
        rows.append((*m, *t, *applied, plant.impacted, plant.diverged, plant.stalled,
                     plant.frame, plant.t_s, plant.thrust_n, plant.elevator_rad,
                     *plant.measurement))
        states.append(tuple(plant.state))
        plant.advance()
    s = plant.state
    plant.state = s._replace(h_cal_m=s.h_cal_m + 1.0)
    after = [(*plant.measure(), *(getattr(plant.truth(), f) for f in TRUTH_V1))]
    plant.reset()
    after.append((*plant.measure(), *(getattr(plant.truth(), f) for f in TRUTH_V1)))
    states.append(tuple(plant.state))
    out[f"plant-methods-beam{beam:g}"] = {"rows": sha(np.array(rows, float)),
                                          "after": sha(np.array(after, float)),
                                          "states": sha(np.array(states, float))}
# the predictor alone (issue 23): scans of a synthetic sea, fits with and without the fade,
# the surface and its derivatives along the track, shaped and not
try:
    from autopilot.preview import Predictor, PredictorParams, surface_jets
except ImportError:
    Predictor = None
if Predictor is not None:
    for label, kw in (("default", {}), ("blend-fit1", {"blend_s": 0.4, "fit_every": 1}),
                      ("bank8-window4", {"n_freq": 8, "window_scans": 4, "k_hi_rad_m": 0.3})):
        pred = Predictor(PredictorParams(**kw))
        vals, models = [], []
        for k in range(60):
            t = 0.2 * k
            x = 25.0 * t
            r = 10.0 + 2.3 * np.arange(40)
            z = (0.8 * np.cos(0.05 * (x + r) + 0.7 * t) + 0.3 * np.sin(0.21 * (x + r) - 1.4 * t)
                 + 0.1 * np.cos(0.4 * (x + r) + 1.98 * t) - 15.0 + 0.01 * np.sin(7.0 * k + r))
            z[(k * 7 + np.arange(40) * 3) % 11 == 0] = np.nan
            fitted = pred.scan(t, x, 0.05 * np.sin(t), 10.0, 2.3, z)
            models.append(pred.model.copy())
            for tau in (0.0, 0.07, 0.5, 1.3, 3.1):
                for wc in (0.0, 2.5):
                    vals.append((fitted, *surface_jets(pred.model, t + tau, x + 25.0 * tau,
                                                       25.0, wc)))
        ms = np.concatenate(models)
        out[f"preview-predictor-{label}"] = {"values": sha(np.array(vals, float)),
                                     **{f"model.{f}": sha(ms[f]) for f in ms.dtype.names}}
print(json.dumps(out))
"""


def _env(tree: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(tree), "RERUN_ANALYTICS": "0",
            "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def fly_cases(tree: Path, cases: dict[str, dict[str, object]]) -> dict[str, dict[str, str]]:
    out = subprocess.run([sys.executable, "-c", _FLY, json.dumps(cases),
                          json.dumps(_NOISY_RADAR), json.dumps(_NOISY_INS)], cwd=tree,
                         env=_env(tree), capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"golden: the flights failed in {tree}:\n{out.stderr[-4000:]}")
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


_COLUMN_SHAS = r"""
import hashlib, json, sys
from seaskim.records import read_records
out = {}
for base in sys.argv[1:]:
    for k, v in read_records(base).items():
        out[f"{base.rsplit('/', 1)[-1]}:{k}"] = hashlib.sha256(v.tobytes()).hexdigest()
print(json.dumps(out))
"""


def sim_case(tree: Path, args: list[str]) -> dict[str, str]:
    if "add_honest_options" in (tree / "gcs_tools" / "commands" / "sim.py").read_text():
        args = [*args, "--ideal-plant"]
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run([sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out", d,
                            *args], cwd=tree, env=_env(tree), capture_output=True, text=True)
        got = {"exit": str(r.returncode)}
        bases = [str(Path(d) / n) for n in ("plant_truth", "autopilot_debug")
                 if (Path(d) / f"{n}.f64").exists()]
        cols = subprocess.run([sys.executable, "-c", _COLUMN_SHAS, *bases], cwd=tree,
                              env=_env(tree), capture_output=True, text=True, check=True)
        got |= json.loads(cols.stdout)  # each column's bytes (a file gains columns)
        summary = json.loads((Path(d) / "summary.json").read_text()) if (
            Path(d) / "summary.json").exists() else {}
        got["outcome"] = str(summary.get("outcome"))
        return got


def run_tree(tree: Path, only: str, sims: bool) -> dict[str, dict[str, str]]:
    cases = {k: v for k, v in CASES.items() if only in k}
    got = fly_cases(tree, cases)
    got = {k: v for k, v in got.items() if only in k}
    if sims:
        for name, args in SIM_CASES.items():
            if only in name:
                got[name] = sim_case(tree, args)
    return got


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ref", default="0a501af", help="the reference revision (default 0a501af)")
    ap.add_argument("--only", default="", help="only the cases whose name contains this")
    ap.add_argument("--no-sim", action="store_true", help="skip the two-process flights")
    ap.add_argument("--json", type=Path, default=None, help="write both sides' hashes here")
    ap.add_argument("--ref-hashes", type=Path, default=None, metavar="FILE",
                    help="take the reference's hashes from an earlier --json FILE instead of "
                         "flying --ref again (quicker while iterating)")
    args = ap.parse_args()
    if args.ref_hashes is not None:
        saved = json.loads(args.ref_hashes.read_text())["ref"]
        before = {k: v for k, v in saved.items() if args.only in k
                  and (not args.no_sim or k not in SIM_CASES)}
    else:
        with tempfile.TemporaryDirectory() as tmp:
            ref = Path(tmp) / "ref"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q",
                            str(ref), args.ref], check=True)
            try:
                before = run_tree(ref, args.only, not args.no_sim)
            finally:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(ref)], check=False)
    after = run_tree(ROOT, args.only, not args.no_sim)
    if args.json is not None:
        args.json.write_text(json.dumps({"ref": before, "tree": after}, indent=1))
    bad = 0
    width = max(len(k) for k in before | after)
    print(f"{'case':<{width}}  identical  arrays")
    for name in sorted(before | after):
        b, a = before.get(name), after.get(name)
        same = a is not None and b is not None and all(a.get(k) == v for k, v in b.items())
        bad += not same
        diff = "" if same or a is None or b is None else " differ: " + ", ".join(
            k for k in sorted(b) if a.get(k) != b[k])
        new = sorted(set(a or {}) - set(b or {}))
        extra = f" (new: {', '.join(new)})" if new else ""
        print(f"{name:<{width}}  {'yes' if same else 'NO':<9}  {len(a or {})}{diff}{extra}")
    ref = f"hashes {args.ref_hashes}" if args.ref_hashes is not None else f"ref {args.ref}"
    print(f"{len(before | after) - bad}/{len(before | after)} identical ({ref})")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
