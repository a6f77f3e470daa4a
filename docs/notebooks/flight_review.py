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
# # A flight and its review plots
#
# One in-process flight of the `ndoab-lift` law over a realistic sea (sea state 5, the honest
# plant: wind, Dryden gusts, servo, engine lag, a dispersed airframe), exactly what
# `gcs fly --controller ndoab-lift --preset realistic --sea-state 5 --duration 90` flies, then
# its records as a pandas DataFrame and the plots a review starts with. See docs/api.md.
#
# This notebook runs in the test suite (tests/test_notebooks.py); keep it short.

# %%
import matplotlib.pyplot as plt
import numpy as np

import seaskim

r = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=5, duration=90.0)
r

# %% [markdown]
# `r.metrics` is the summary `gcs fly --json` writes: Tables 5-7's metrics and the sea
# metrics (docs/api.md lists where each is defined).

# %%
{k: r.metrics[k] for k in ("outcome", "rmse_m", "accuracy", "level_flight_rmse_m",
                           "min_clearance_m", "elevator_rate_rms_deg_s", "mean_thrust_n")}

# %% [markdown]
# `r.records`: one row per 10 ms frame, indexed by the simulated time `t_s`, SI units in the
# column names.

# %%
rec = r.records
rec[["h_m", "h_d_m", "eta_m", "thrust_n", "elevator_rad", "d_m_s2", "d_hat_m_s2"]].describe()

# %% [markdown]
# Height above the local surface against its demand, the sea under the aircraft, the
# controls, and the disturbance observer's estimate of the wave acceleration (Eq. 15).

# %%
fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
ax[0].plot(rec.index, rec.h_m, label="h (radar, truth)")
ax[0].plot(rec.index, rec.h_d_m, "--", label="h_d")
ax[0].set_ylabel("height above surface (m)")
ax[0].legend()
ax[1].plot(rec.index, rec.eta_m, color="tab:cyan")
ax[1].set_ylabel("sea surface eta (m)")
ax[2].plot(rec.index, np.degrees(rec.elevator_rad), label="elevator (deg)")
ax[2].plot(rec.index, rec.thrust_n, label="thrust (N)")
ax[2].legend()
ax[3].plot(rec.index, rec.d_m_s2, label="d (truth)")
ax[3].plot(rec.index, rec.d_hat_m_s2, label="d_hat (NDO)")
ax[3].set_ylabel("m/s^2")
ax[3].set_xlabel("t (s)")
ax[3].legend()
fig.tight_layout()

# %% [markdown]
# The height error in the hold (after the descent, 60 s on) and its distribution.

# %%
hold = rec.loc[60.0:]
err = hold.h_m - hold.h_d_m
fig, ax = plt.subplots(1, 2, figsize=(10, 3))
ax[0].plot(err.index, err)
ax[0].set_xlabel("t (s)")
ax[0].set_ylabel("h - h_d (m)")
ax[1].hist(err, bins=50)
ax[1].set_xlabel("h - h_d (m)")
fig.tight_layout()
print(f"hold RMSE {np.sqrt((err ** 2).mean()):.3f} m over {len(hold)} frames")

# %% [markdown]
# Checks (the test suite runs this notebook): the flight completed, the records are one row
# a frame, and the summary's RMSE is the records' own. In this short flight's hold the law
# does only a little better than flying level would (an error of the sea's own spread; over
# the whole 708 s flight `level_flight_rmse_m` is 0.81 m against its 0.55 m).

# %%
assert r.outcome == "completed"
assert rec.shape[0] == 9001 and rec.index[-1] == 90.0
rmse_records = float(np.sqrt(((rec.h_m - rec.h_d_m) ** 2).mean()))
assert np.isclose(rmse_records, r.metrics["rmse_m"], rtol=1e-12)
print(f"RMSE {rmse_records:.4f} m; hold RMSE {np.sqrt((err ** 2).mean()):.3f} m, "
      f"sea std {hold.eta_m.std():.3f} m")
