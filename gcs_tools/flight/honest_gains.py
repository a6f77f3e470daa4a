"""The gains each law flies on the honest plant (issue 22 item 1), and what the autopilot is
told of that plant: its engine's thrust limit.

:data:`HONEST_GAINS` come from scripts/tune_honest.py's tuning runs (differential
evolution, seeds 1000-1001, docs/results/tuning/LAW.json; docs/paper-notes.md, "Gains for
the honest plant"); for the lift laws since paper-notes 49, of a search's six best the
lowest validation cost that passes scripts/long_flight_check.py's 708 s test. A flight
whose plant is not ideal (``HonestPlant.ideal`` false: the realistic preset's default)
flies them over the law's defaults; ``--param`` overrides them in turn; the ideal plant
(the paper preset, ``--ideal-plant``) keeps the defaults, so every flight of before is
unchanged. The paper's thrust-channel laws keep their gains (with the
26 N engine no gain set flies them: docs/paper-notes.md 32) and get only a clearance margin.
"""

from __future__ import annotations

from sitl_plant.honest import HonestPlant, controller_params

HONEST_GAINS: dict[str, dict[str, float]] = {
    # HGT_CLR_K: the smallest of 1.25 / 1.5 / 1.75 / 2 whose clearance-mode flights (h_cmd =
    # H_MIN 5 m, levels 4-6, headings 180 / 90 / 0, seeds 1000-1007, 300 s) all kept 0.5 m
    # above H_MIN (docs/paper-notes.md 35; tecs's below). Chosen again with the sets of 49
    # (docs/results/hgt-clr-k/honest-plant-lift-laws-49.json, 1.25-3): ndoab-lift 1.75
    # (1.5: 5.37 m at level 4), bs-lift 1.5 (1.25: 5.18 m; at level 6 seed 1003 stalls at
    # every k), pid-lift 1.5 (1.25: 5.21 m), tecs 1.5 (1.25: 5.22 m). And with the gust
    # floor's caps of 50 (docs/results/hgt-clr-k/honest-plant-lift-laws-50.json): ndoab-lift
    # 1.75 (1.5: 5.14 m; at level 6 seed 1003 stalls at every k), bs-lift 1.5 (1.25: 5.30 m),
    # pid-lift 1.75 (1.5: 5.47 m), tecs 1.75 (1.5: 5.41 m)
    # ATT_AMAX stays the envelope's 12 deg (the tuner's 12.99 flew its 300 s flights, but
    # gusts then carry alpha past the stall limit more often on the study's long ones)
    # ATT_FILT_W 6 (until paper-notes 49, which flies the search's 10.51: below) and
    # ATT_AMAX 11 (the tuner's 4.315 and 12) and the NDO gust fade
    # LIFT_GUST_LO/HI 1.8/2.4 m/s: a hand sweep with the gust floor on, seeds 1000-1011,
    # 708 s (docs/paper-notes.md 41). At level 7 (headings 135 / 90 / 0) with the fade's
    # limit (no NDO feed-forward): ATT_FILT_W 6 and ATT_AMAX 11 completed 34 of 36 flights
    # at 0.83 / 0.80 / 0.96 x the baseline, against 32 (FILT_W 5 or 6 with AMAX 12), 33
    # (6 / 9, with an impact) and 31 (8 / 9 and 10 / 8, with impacts); the old set 33 at
    # 1.07 / 1.04 / 1.21 x. At levels 4-6 (headings 180 / 90 / 0, the NDO on) FILT_W 6 /
    # AMAX 11 was the lower median in all 9 cells (level 6: 0.80-0.93 x against
    # 0.88-1.05 x). Fade ramps 1.4-2.0 / 1.6-2.2 / 1.8-2.4 / 2.0-2.6 m/s at levels 5-7,
    # headings 180 / 135 / 90 / 0: 1.8-2.4 the lowest median in 6 of the 11 cells and within
    # 0.01 x of the lowest in the rest (level 5 0.72-0.83 x as without the fade; level 6
    # 0.75-0.88 x against 0.80-0.93 x)
    # The six gains of LIFT_K1 .. HGT_FOLLOW_K (docs/paper-notes.md 49): of the third
    # search's six best (docs/results/tuning/ndoab-lift-round3.json), with the pitch limit
    # and envelope protection below, the lowest validation cost of those that pass the
    # done-when's 708 s test on seeds 2000-2007 (lift-laws-708s-validation-49.json). The set
    # before, the first search's with ATT_FILT_W 6: LIFT_K1 0.5723, LIFT_K3 6.249, ATT_A2
    # 3.239, ATT_A4 16.1, HGT_FOLLOW_K 0.3686
    "ndoab-lift": {"LIFT_K1": 2.004, "LIFT_K3": 6.337, "ATT_A2": 5.002, "ATT_A4": 5.675,
                   "ATT_FILT_W": 10.51, "ATT_AMAX": 11.0, "HGT_FOLLOW_K": 0.5906,
                   "HGT_CLR_K": 1.75, "LIFT_GUST_LO": 1.8, "LIFT_GUST_HI": 2.4},
    # bs-lift: ATT_FILT_W 6 (until 49) and ATT_AMAX 11 as ndoab-lift's (the tuner's 3.918
    # and 12), tried
    # after ndoab-lift's sweep on the same seeds 1000-1011, 708 s, levels 5-7, headings
    # 180 / 90 / 0: the lower median in 8 of 8 cells (level 6 0.89-0.94 x against
    # 0.95-1.00 x, level 7 0.92 / 0.98 x against 1.00 / 1.05 x), the same 94 of 96
    # completed. pid-lift, tried the same way, was lower in 8 of 8 cells but completed one
    # flight fewer (a level-7 stall), so it keeps its set
    # (paper-notes 49: bs-lift and pid-lift fly of their second searches' six best,
    # bs-lift-round2 and pid-lift-round2.json, the one chosen as ndoab-lift's, with the
    # pitch limit and the protection. The sets before:
    # bs-lift LIFT_K1 0.6145, LIFT_K3 10.73, ATT_A2 11.78, ATT_A4 3.022, ATT_FILT_W 6,
    # HGT_FOLLOW_K 0.1675; pid-lift PIDL_KP 0.03032, PIDL_KI 0.001275, PIDL_KD 0.03112,
    # ATT_A2 2.788, ATT_A4 6.607, ATT_FILT_W 3.579, HGT_FOLLOW_K 0.7675)
    "bs-lift": {"LIFT_K1": 1.579, "LIFT_K3": 4.658, "ATT_A2": 3.481, "ATT_A4": 9.169,
                "ATT_FILT_W": 13.54, "ATT_AMAX": 11.0, "HGT_FOLLOW_K": 0.5777,
                "HGT_CLR_K": 1.5},
    "pid-lift": {"PIDL_KP": 0.08388, "PIDL_KI": 0.008351, "PIDL_KD": 0.05641, "ATT_A2": 6.149,
                 "ATT_A4": 5.302, "ATT_FILT_W": 13.57, "HGT_FOLLOW_K": 0.6169,
                 "HGT_CLR_K": 1.75},
    # tecs: TECS_SPDWGHT 0 (height priority: pitch holds the height, thrust the total energy;
    # AP_TECS's own setting without an airspeed sensor, and TECS_LAND_SPDWGT's for the
    # approach) and the envelope protection (FS_ENVL_ENABLE, FS_ASPD_MIN 20 m/s) over the
    # tuner's set: seeds 1000-1007, 300 s, headings 180 / 90 / 0, follow mode. The tuner's
    # weight 1 trades height for every airspeed gust (SKE = V^2 / 2 moves ~V sigma_u):
    # level 4-7 RMSE 1.06-1.24 / 1.75-1.91 / 3.19-4.29 / 4.96-5.73 m; with both,
    # 0.34-0.57 / 0.57-0.91 / 1.24-1.48 / 2.31-3.01 m, completing 24 / 24 / 22 / 12 of
    # 24 / 24 / 24 / 16 (the tuner's set 24 / 24 / 22 / 14, its failures all impacts; weight
    # 0 alone 24 / 24 / 20 / 11, its failures all stalls). In clearance mode (h_cmd = H_MIN)
    # weight 1 came below H_MIN in every cell; AP_TECS's underspeed protection (pitch for
    # speed only below 0.9 TASmin at full thrust) was tried with TASmin 21-23 m/s: at 15 m it
    # trades the height into the sea (level 6: 10-19 of 24 completed, the rest impacts).
    # HGT_CLR_K 1.75 since 50 (top of the table). 1.5 before: with the second search's set
    # the smallest of 1.25 / 1.5 / 1.75 / 2 / 2.5 / 3 by the rule above (lowest 5.68 / 6.16
    # / 7.28 m at levels 4 / 5 / 6; 1.25: 5.22 m at level 4; docs/results/hgt-clr-k/
    # honest-plant-tecs-round2.json). The first set needed 2 (1.5: 3.38 m;
    # honest-plant-tecs.json)
    # The seven tuned gains: the second search (docs/paper-notes.md 48-49; docs/results/
    # tuning/tecs-round2.json), flown on the structure above (weight 0, the protection and
    # both floors). On the validation seeds 2000-2005 its cost is 1.523 against the first
    # set's 1.913 (both 63 of 66 completed; median RMSE 0.60 x the level-flight baseline
    # against 1.06 x); with the pitch limit below 1.046, 65 of 66. The first set:
    # TECS_TCONST 0.2738, TECS_PTCH_DAMP 2.276, TECS_THR_DAMP 0.6414, ATT_A2 8.064, ATT_A4
    # 2.572, ATT_FILT_W 4.5, HGT_FOLLOW_K 0.9486
    "tecs": {"TECS_TCONST": 0.3463, "TECS_PTCH_DAMP": 0.8331, "TECS_THR_DAMP": 0.4981,
             "ATT_A2": 2.899, "ATT_A4": 11.20, "ATT_FILT_W": 10.33, "HGT_FOLLOW_K": 0.8977,
             "TECS_SPDWGHT": 0.0, "HGT_CLR_K": 1.75},
}
# ndoab-preview (issue 23): scripts/tune_preview.py, three rounds (docs/results/tuning/
# ndoab-preview-round*.json; docs/preview.md): level 5, headings 180 and 0, seeds 1000-1001
HONEST_GAINS["ndoab-preview"] = {
    "LIFT_K1": 2.050, "LIFT_K3": 5.126, "LIFT_L0": 63.33, "ATT_A2": 4.227, "ATT_A4": 9.345,
    "ATT_FILT_W": 11.19, "PV_WC": 3.315, "PV_LEAD": 0.03527, "PV_INV": 1.0,
}
# The envelope protection (full thrust, the nose no higher than gamma + FS_AOA_MAX - 2 deg
# once V < FS_ASPD_MIN or alpha > 12 deg for 0.25 s; docs/paper-notes.md 42) for tecs (its
# comment above; FS_ASPD_MIN 19 / 20 / 21 completed 7 / 8 / 8 of 8 at level 6 heading 90) and
# ndoab-preview: seeds 1000-1011, 708 s, headings 180 / 90 / 0, against none: levels
# 5 / 6 / 7 completed 36 / 36 / 19 of 36 / 36 / 24 against 36 / 35 / 20 (FS_ASPD_MIN 19 and
# 21 the same); median RMSE +0.008 m at level 5 head seas, +0.029 m at level 6. It rides out
# the level-5 gust of seed 4 at 617 s (docs/preview.md); the level-7 tail gusts of 14-17 m/s
# in 3 s, with the engine at its limit, it does not
# Since paper-notes 49 every lift law flies it, with the pitch limit ATT_PMAX 20 deg
# (ArduPlane's PTCH_LIM_MAX_DEG default): the two together let the searches' faster sets
# (48) complete their validation flights: seeds 2000-2005, 11 cells, ndoab-lift / bs-lift /
# pid-lift / tecs 66 / 66 / 66 / 65 of 66 at a validation cost of 0.759 / 0.737 / 0.785 /
# 1.046 (the sets chosen), against 0.920 / 0.978 / 1.506 / 1.523 for the sets before
# (without either); the protection alone 61-63 of 66, the pitch limit alone 65. No tecs set
# passes the 708 s test (each loses 1-3 following-sea flights at level 7), so tecs flies
# the lowest validation cost. Not ndoab-preview's pitch limit (its own study,
# docs/preview.md, was flown without it)
ENVELOPE_PROTECTION: dict[str, float] = {"FS_ENVL_ENABLE": 1.0, "FS_ASPD_MIN": 20.0}
PITCH_LIMIT: dict[str, float] = {"ATT_PMAX": 20.0}
for _law in ("ndoab-lift", "bs-lift", "pid-lift", "tecs", "ndoab-preview"):
    HONEST_GAINS[_law] = HONEST_GAINS[_law] | ENVELOPE_PROTECTION
for _law in ("ndoab-lift", "bs-lift", "pid-lift", "tecs"):
    HONEST_GAINS[_law] = HONEST_GAINS[_law] | PITCH_LIMIT
# The paper's thrust-channel laws keep their paper gains (no set flies them on the 26 N engine:
# docs/paper-notes.md 32) but get the clearance margin their error needs: HGT_CLR_K 6, and 10
# for pid (docs/paper-notes.md 44), each law's smallest of 5 / 6 / 8 / 10 by the rule above
# on seeds 1000-1015, levels 4-5, headings 180 / 90 / 0 (docs/results/hgt-clr-k/
# honest-plant-thrust-laws-k10.json): the lowest clearance at 6 is 5.99-6.47 m (pid 2.21 m;
# 3.42 at 8, 6.43 at 10); at 5 ndoab, bs and smc came to 5.47, 5.30 and 3.48 m (seeds
# 1000-1015, every heading). Most of their flights stall before (level 5: 10-34 of 48
# complete)
for _law, _k in (("ndoab", 6.0), ("bs", 6.0), ("pid", 10.0), ("smc", 6.0), ("ndi", 6.0),
                 ("eso", 6.0), ("ldo", 6.0)):
    HONEST_GAINS[_law] = {"HGT_CLR_K": _k}
# The gust floor on the airspeed command (docs/paper-notes.md 40): every attitude law's speed
# loop. SPD_GUST_K 5 with SPD_GUST_VS 16 m/s, SPD_GUST_TAU 30 s and SPD_GUST_VMAX 31 m/s (the
# defaults) chosen on seeds 1000-1011, 708 s, levels 5-7 at headings 180 / 90 / 0
# (ndoab-lift): the level-6 and -7 flights completed 31 of 36 and 22 of 24, against 16 and 6
# at CRUISE_SPD; K 5.5 completed 32 and 22 and moved level 5 more. Not tecs with its weight
# TECS_SPDWGHT 1: its energy balance trades height for the faster command (seeds 1000-1007,
# the floor's first setting: at level 6, headings 180 and 90, 8 impacts in 16 with the floor,
# 4 without; at level 7, heading 90, 8 and 7 of 8); with weight 0 below
# SPD_GUST_S0 3 m/s: the floor starts at the cap and comes down as the gusts are measured
# (level 7, seeds 0-7, headings 90 and 0: 12 of 16 ndoab-preview flights completed against
# 8 without it, 6 of whose 8 stalls came in the first 70 s; ndoab-lift 16 of 16 against 14)
# SPD_GUST_VS 18 m/s (the default's 16 + 2): V_cmd 25.3-25.4 m/s median at level 5 and
# 29.9-30.2 at level 6 (ndoab-lift, seeds 1000-1011, headings 180 / 90 / 0: 36 of 36 level-6
# flights completed, against 30 with VS 16; ndoab-preview at headings 180 and 0: 48 of 48 at
# levels 5-6, against 46)
# tecs flies it too since its TECS_SPDWGHT 0 (the pitch no longer trades the faster command
# into height; docs/paper-notes.md 43): seeds 1000-1031, 300 s, clearance mode (h_cmd =
# H_MIN), every heading: levels 6 / 7 completed 160 / 128 of 160 / 128 with it (lowest
# clearance 6.75 / 8.31 m), against 147 / 89 without (3 and 11 flights below H_MIN); follow
# mode, seeds 1000-1015, headings 180 / 90 / 0: levels 6 / 7 48 / 32 of 48 / 32 against
# 42 / 23, the median RMSE 0.93-1.52 / 1.61-2.29 m against 1.04-1.48 / 1.91-2.67, and at
# levels 4-5 3-11 % higher (0.36-0.95 m against 0.34-0.90)
GUST_FLOOR: dict[str, float] = {"SPD_GUST_K": 5.0, "SPD_GUST_S0": 3.0, "SPD_GUST_VS": 18.0}
for _law in ("ndoab-lift", "bs-lift", "pid-lift", "tecs", "ndoab-preview"):
    HONEST_GAINS[_law] = HONEST_GAINS[_law] | GUST_FLOOR
# The lift-margin floor (docs/paper-notes.md 45-46): V_cmd x sqrt(r / 1.1) while the measured
# lift ratio r is above 1.1. Chosen on seeds 1032-1063 (clearance mode, every level and
# heading, these four laws): 2 flights below H_MIN with it, 20 without (18 of them seed
# 1048's airframe, 27 % short of lift); follow mode, seeds 1000-1015: cell medians within
# 0.027 m. Then checked on the study's seeds 0-31, which it was not chosen on (clearance mode,
# 2,432 flights): 703 flights changed (325 up, 272 down by more than 0.01 m, -3.4 to +3.9 m),
# the lowest clearance of no law and level came down, of 7 of the 16 it went up (0.12-0.91
# m), no flight below H_MIN was added or removed. Not ndoab-preview (its own study,
# docs/preview.md, was not flown with it)
LIFT_FLOOR: dict[str, float] = {"SPD_LIFT_ON": 1.0}
for _law in ("ndoab-lift", "bs-lift", "pid-lift", "tecs"):
    HONEST_GAINS[_law] = HONEST_GAINS[_law] | LIFT_FLOOR
# The gust floor's cap (docs/paper-notes.md 50): SPD_GUST_VMAX per lift law, of 31 (the
# default) / 32 / 33 m/s (34 is the envelope's top: half a flight at the cap would be outside
# it), the fewest flights lost on the tuning seeds 1000-1031 at level 7 (708 s, headings
# 135 / 90 / 0, 96 flights) among the caps that pass the 708 s test on seeds 2000-2007
# (scripts/long_flight_check.py's rule); tecs passes it at none, so its fewest lost over
# both. Lost at level 7 of 96 at 31 / 32 / 33: ndoab-lift 6 / 3 / 1 (33 fails the test: 1.01 x
# the baseline in following seas), bs-lift 7 / 0 / 0 (32 fails: a level-5 stall), pid-lift
# 4 / 0 / 0 (33 fails: a level-5 stall), tecs 3 / 0 / 0 and 2 / 2 / 1 of the test's 56.
# The cap binds where 18 + 5 s > 31 m/s, s > 2.6 m/s: level 7, and gusty minutes of 5-6
# (docs/results/tuning/gust-cap-50.json). Not ndoab-preview (its own study, docs/preview.md)
GUST_CAP: dict[str, float] = {"ndoab-lift": 32.0, "bs-lift": 33.0, "pid-lift": 32.0,
                              "tecs": 33.0}
for _law, _vmax in GUST_CAP.items():
    HONEST_GAINS[_law] = HONEST_GAINS[_law] | {"SPD_GUST_VMAX": _vmax}
"""Law -> parameter -> value, for the honest plant."""


def honest_params(controller: str, hp: HonestPlant) -> dict[str, float]:
    """The parameters a flight of ``controller`` on the plant ``hp`` gets over the law's
    defaults (before any ``--param``): the engine's thrust limit, and on a non-ideal plant the
    law's gains tuned for it."""
    out = controller_params(hp)
    if not hp.ideal:
        out |= HONEST_GAINS.get(controller, {})
    return out
