# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Your own law against `ndoab-lift`
#
# A control law of your own is one Python module in a package whose entry point in the group
# `seaskim.laws` names it (docs/adding-a-law.md). Here it is the example of that page,
# `docs/examples/example_law.py` (`pd-height`: PD on the height error to a pitch demand, the
# attitude laws' airspeed loop on thrust), flown against `ndoab-lift` on the same seeds.
#
# In your own work you `pip install -e your-package/` once. So that this notebook changes
# nothing on your machine, it installs the example into a temporary folder and puts that on
# `sys.path` *before* seaskim is imported (the registry of laws is read once, at import).
# A process that has one more law compiles its own controller core, so it also gets a numba
# cache of its own (the first run compiles for about a minute; later runs load it).

# %%
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import seaskim  # cheap: the registry of laws is read when a flight is first asked for

root = Path(seaskim.__file__).resolve().parents[1]  # the checkout (an editable install)
os.environ["NUMBA_CACHE_DIR"] = os.path.join(tempfile.gettempdir(), "seaskim-own-law-numba")

pkg = Path(tempfile.mkdtemp(prefix="pd-height-"))
(pkg / "example_law.py").write_text((root / "docs/examples/example_law.py").read_text())
(pkg / "pyproject.toml").write_text("""\
[build-system]
requires = ["setuptools>=61"]
build-backend = "setuptools.build_meta"

[project]
name = "seaskim-example-law"
version = "0.1.0"

[project.entry-points."seaskim.laws"]
pd-height = "example_law"

[tool.setuptools]
py-modules = ["example_law"]
""")
site = pkg / "site"
subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                "--no-build-isolation", "--target", str(site), str(pkg)], check=True)
sys.path.insert(0, str(site))

# %%
import matplotlib.pyplot as plt
import pandas as pd

from autopilot.params import CONTROLLERS

assert "pd-height" in CONTROLLERS  # found through its entry point

# %% [markdown]
# Both laws, realistic sea state 4 (the honest plant), four seeds, 60 s flights.

# %%
rows, traces = [], {}
for controller in ("pd-height", "ndoab-lift"):
    for seed in range(4):
        r = seaskim.fly(controller=controller, preset="realistic", sea_state=4, seed=seed,
                        duration=60.0)
        rows.append({"controller": controller, "seed": seed, "outcome": r.outcome,
                     "rmse_m": r.metrics["rmse_m"], "accuracy": r.metrics["accuracy"],
                     "elevator_rate_rms_deg_s": r.metrics["elevator_rate_rms_deg_s"]})
        if seed == 0:
            traces[controller] = r.records
results = pd.DataFrame(rows)
results.pivot(index="seed", columns="controller", values="rmse_m")

# %%
fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
for name, rec in traces.items():
    ax[0].plot(rec.index, rec.h_m - rec.h_d_m, label=name)
    ax[1].plot(rec.index, rec.pd_rad if name == "pd-height" else rec.theta_d_rad,
               label=f"{name}: {'PD term' if name == 'pd-height' else 'theta_d'} (rad)")
ax[0].set_ylabel("h - h_d (m)")
ax[0].legend()
ax[1].legend()
ax[1].set_xlabel("t (s)")
fig.tight_layout()

# %% [markdown]
# The law's own debug value (`pd_rad`, its `own_fields`) is a column of the records, NaN for
# the other laws' flights. Compare the RMSE and how hard each law works its elevator (the
# example's gains are its defaults, not tuned for the honest plant: `gcs param set PDH_KP`,
# or `seaskim.sim(param={"PDH_KP": ...})`, changes them).

# %%
summary = results.groupby("controller")[["rmse_m", "accuracy", "elevator_rate_rms_deg_s"]].mean()
print(summary.round(4).to_string())
assert (results.outcome == "completed").all()
assert traces["pd-height"].pd_rad.notna().all() and traces["ndoab-lift"].pd_rad.isna().all()
