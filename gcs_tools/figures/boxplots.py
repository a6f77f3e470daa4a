"""A campaign's RMSE box plots (PNG), drawn with pyplot on the Agg canvas."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from seaskim.outcomes import Outcome  # noqa: E402

Row = dict[str, Any]


def _finite(x: Any) -> bool:
    return x is not None and math.isfinite(x)


def draw_boxplots(rows: Sequence[Row], scenarios: Sequence[Any],
                  conditions: Sequence[tuple[str, str]], sea_levels: Sequence[int],
                  controllers: Sequence[str], out: Path,
                  height_modes: Sequence[str] = ("follow",)) -> list[Path]:
    """One PNG per (preset, encounter, scenario; ``scenarios`` have a ``name``): RMSE per
    controller (and height mode) over its completed flights, a panel per sea level, the
    level-flight baseline (``level_flight_rmse_m`` of the same flights) first."""
    cases = [(c, m) for c in controllers for m in height_modes]
    written = []
    for sc in scenarios:
        for preset, encounter in conditions:
            sel = [r for r in rows if (r["preset"], r["encounter"], r["scenario"])
                   == (preset, encounter, sc.name)]
            if not sel:
                continue
            levels = list(sea_levels)
            panel_w = max(3.2, 0.28 * (len(cases) + 1))  # room for every box's label
            rows_of_panels = 1 if len(cases) <= 12 else len(levels)
            cols = len(levels) if rows_of_panels == 1 else 1
            fig, axes_grid = plt.subplots(rows_of_panels, cols,
                                          figsize=(panel_w * cols + 1, 4.2 * rows_of_panels),
                                          sharey=True, squeeze=False)
            axes = [list(axes_grid.flat)]
            for ax, level in zip(axes[0], levels, strict=True):
                here = [r for r in sel if r["sea_state"] == level]
                first = [r for r in here if (r["controller"], r.get("height_mode", "follow"))
                         == cases[0]]
                base = [r["level_flight_rmse_m"] for r in first
                        if _finite(r.get("level_flight_rmse_m"))]
                data = [base if base else [math.nan]]
                labels = [f"baseline{chr(10) if len(cases) <= 12 else ' '}{len(base)}"]
                for c, m in cases:
                    mine = [r for r in here
                            if (r["controller"], r.get("height_mode", "follow")) == (c, m)]
                    v = [r["rmse_m"] for r in mine
                         if r["outcome"] == Outcome.COMPLETED and _finite(r["rmse_m"])]
                    data.append(v if v else [math.nan])
                    sep = "\n" if len(cases) <= 12 else " "  # rotated labels: one line
                    label = c if m == "follow" else f"{c}{sep}[{m}]"
                    labels.append(f"{label}{sep}{len(v)}/{len(mine)}")
                ax.boxplot(data, tick_labels=labels)
                ax.set_yscale("log")
                ax.set_title(f"sea level {level}")
                ax.tick_params(axis="x", labelsize=7 if len(cases) <= 12 else 6,
                               labelrotation=0 if len(cases) <= 12 else 90)
                ax.grid(True, axis="y", alpha=0.3)
            axes[0][0].set_ylabel("RMSE of h - h_d (m)")
            fig.suptitle(f"{preset} preset, {encounter} encounter, scenario {sc.name}: RMSE "
                         "per controller (completed/flown under each)", fontsize=9)
            fig.tight_layout()
            path = out / f"boxplot_rmse_{preset}_{encounter}_{sc.name}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written
