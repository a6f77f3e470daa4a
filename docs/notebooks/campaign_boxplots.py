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
# # A small campaign and its box plots
#
# Three of the lift laws (`ndoab-lift`, `tecs`, `pid-lift`) over the realistic sea at sea
# states 4 and 5, eight seeds each, 60 s flights: 48 in-process flights, as
# `gcs campaign --controllers ndoab-lift tecs pid-lift --presets realistic --sea-states 4 5
# --seeds 8 --duration 60` flies them (resumable: a rerun with the same `out` flies only what
# is missing). `seaskim.campaign` returns one row per flight as a DataFrame. See docs/api.md
# and docs/campaign.md.

# %%
import tempfile

import matplotlib.pyplot as plt

import seaskim

out = tempfile.mkdtemp(prefix="seaskim-campaign-")
df = seaskim.campaign(controllers=["ndoab-lift", "tecs", "pid-lift"], presets=["realistic"],
                      sea_states=[4, 5], seeds=8, duration=60.0, jobs=2, out=out,
                      no_report=True)
df[["controller", "sea_state", "seed", "outcome", "rmse_m", "accuracy", "min_clearance_m"]].head()

# %% [markdown]
# The RMSE of the height above the local surface, per controller and sea state.

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
for ax, (sea, group) in zip(axes, df.groupby("sea_state"), strict=True):
    group.boxplot(column="rmse_m", by="controller", ax=ax)
    ax.set_title(f"sea state {sea}")
    ax.set_xlabel("")
axes[0].set_ylabel("RMSE (m)")
fig.suptitle("height RMSE, 8 seeds, 60 s, realistic sea")
fig.tight_layout()

# %%
table = df.pivot_table(index="controller", columns="sea_state", values="rmse_m",
                       aggfunc="median")
table

# %% [markdown]
# Reading it back later: `seaskim.load(out)` gives the same DataFrame (from the campaign's
# `flights.jsonl`).

# %%
back = seaskim.load(out)
assert len(df) == len(back) == 48 and df.attrs["missing"] == 0
assert (df.outcome == "completed").all()
assert set(back.key) == set(df.key)
print(table.round(3).to_string())
