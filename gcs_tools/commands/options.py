"""Command-line options shared by the gcs sub-commands (flight selection)."""

from __future__ import annotations

import argparse

from autopilot.params import CONTROLLERS, HEIGHT_MODES, PAPER_CONTROLLERS
from sitl_plant.waves import ENCOUNTERS, PRESETS


def add_sea_options(p: argparse.ArgumentParser, many: bool = False) -> None:
    """--sea-state(s), --preset, --encounter, --seed(s)."""
    if many:
        p.add_argument("--sea-states", type=int, nargs="+", default=[7, 5, 4], metavar="N",
                       choices=range(1, 9), help="sea levels 1-8 (default: 7 5 4)")
        p.add_argument("--controllers", nargs="+", default=list(PAPER_CONTROLLERS),
                       choices=CONTROLLERS, metavar="NAME",
                       help=f"controllers, from {', '.join(CONTROLLERS)} (default: the "
                            f"paper's, {' '.join(PAPER_CONTROLLERS)})")
        p.add_argument("--seeds", type=int, default=8, metavar="N",
                       help="number of seeds per case, seeds 0..N-1 (default: 8)")
    else:
        p.add_argument("--sea-state", type=int, default=7, choices=range(1, 9), metavar="N",
                       help="sea level 1-8 (default: 7)")
        p.add_argument("--controller", default="ndoab", choices=CONTROLLERS,
                       help="controller (default: ndoab)")
        p.add_argument("--seed", type=int, default=0, help="sea/sensor seed (default: 0)")
        p.add_argument("--height-mode", default="follow", choices=HEIGHT_MODES,
                       help="what the height loop holds (HGT_MODE): follow the local surface "
                            "(the paper), the estimated mean surface, or the mean surface at "
                            "max(h_cmd, H_MIN + HGT_CLR_K Hs_est) (default: follow)")
    p.add_argument("--preset", default="paper", choices=PRESETS,
                   help="paper: the paper's Table 3 (fp = 0.02 Hz); realistic: open-ocean "
                        "heights and peak periods (Bales 1983) (default: paper)")
    p.add_argument("--encounter", default=None, choices=ENCOUNTERS,
                   help="fixed: waves at a fixed point, as the paper; head/following: the "
                        "aircraft flies through the wave field (default: head if "
                        "--heading-deg is given, else fixed)")
    p.add_argument("--duration", type=float, default=708.0, metavar="S",
                   help="flight duration in seconds (default: 708)")
    p.add_argument("--physics-rate", type=float, default=100.0, metavar="HZ",
                   help="RK4 integration rate, a multiple of the control rate (default: 100)")


def height_mode_params(args: argparse.Namespace) -> dict[str, float]:
    """The parameter override ``--height-mode`` asks for (none for follow, the default)."""
    mode = HEIGHT_MODES.index(getattr(args, "height_mode", "follow"))
    return {"HGT_MODE": float(mode)} if mode else {}
