"""The gains for the honest plant (issue 22 item 1) reach a realistic flight, not an ideal one,
and --param still overrides them."""

from __future__ import annotations

import pytest

from gcs_tools.flight import FlightSpec
from gcs_tools.flight.honest_gains import HONEST_GAINS


def test_tuned_gains_only_on_the_honest_plant() -> None:
    real = FlightSpec(controller="ndoab-lift", preset="realistic", sea_level=5,
                      encounter="head")
    p = real.param_set()
    for name, value in HONEST_GAINS["ndoab-lift"].items():
        assert p[name] == value
    assert p["THR_MAX"] == 26.0
    ideal = real.with_(ideal_plant=True).param_set()
    paper = FlightSpec(controller="ndoab-lift").param_set()
    for name in HONEST_GAINS["ndoab-lift"]:
        assert ideal[name] == paper[name] != HONEST_GAINS["ndoab-lift"][name]
    assert ideal["THR_MAX"] == 800.0
    mine = real.with_(params=(("LIFT_K1", 0.9),)).param_set()
    assert mine["LIFT_K1"] == 0.9  # --param over the tuned gains
    # a law without tuned gains keeps its defaults on the honest plant
    assert FlightSpec(controller="ndoab", preset="realistic", sea_level=5).param_set()[
        "THR_MAX"] == 26.0


def test_tecs_height_priority_beats_the_energy_balance_in_gusts() -> None:
    """tecs's honest set flies the pitch loop for height alone (TECS_SPDWGHT 0): with the
    tuner's weight 1 every airspeed gust is traded into height (honest_gains.py). Level 5,
    head seas, two seeds off the tuning ones, 200 s: the RMSE at least a third lower."""
    from autopilot.reference import PaperScenario
    from gcs_tools.flight import fly

    def rmse(seed: int, *params: tuple[str, float]) -> float:
        spec = FlightSpec(controller="tecs", preset="realistic", sea_level=5,
                          encounter="head", seed=seed, params=params,
                          scenario=PaperScenario(duration_s=200.0))
        m = fly(spec).metrics()
        assert m["outcome"] == "completed"
        return float(m["rmse_m"])

    assert HONEST_GAINS["tecs"]["TECS_SPDWGHT"] == 0.0
    for seed in (3, 11):
        assert rmse(seed) < 0.67 * rmse(seed, ("TECS_SPDWGHT", 1.0))


def _clearance_flight(law: str, level: int, seed: int, honest: tuple[tuple[str, float], ...],
                      *params: tuple[str, float]) -> dict[str, object]:
    """The metrics of a 300 s clearance-mode flight commanding h_cmd = H_MIN (5 m) on the
    honest plant, head seas unless ``honest`` gives a heading."""
    from autopilot.reference import PaperScenario
    from gcs_tools.flight import fly

    spec = FlightSpec(controller=law, preset="realistic", sea_level=level, encounter="head",
                      seed=seed, honest=honest, params=(("HGT_MODE", 2.0), *params),
                      scenario=PaperScenario(duration_s=300.0, final_h_m=5.0))
    return dict(fly(spec).metrics())


def test_tecs_keeps_clear_of_the_sea_at_level_7_with_the_gust_floor() -> None:
    """tecs's honest set flies the gust floor on its airspeed command (honest_gains.py): in
    clearance mode at level 7, beam seas, h_cmd = H_MIN, seed 2007 (off the tuning seeds and
    the study's) completes above H_MIN with it and stalls without it."""
    beam = (("heading_deg", 90.0),)
    assert HONEST_GAINS["tecs"]["SPD_GUST_K"] > 0.0
    with_floor = _clearance_flight("tecs", 7, 2007, beam)
    assert with_floor["outcome"] == "completed"
    assert float(with_floor["min_clearance_m"]) > 5.0  # type: ignore[arg-type]
    assert _clearance_flight("tecs", 7, 2007, beam, ("SPD_GUST_K", 0.0))["outcome"] == "envelope"


@pytest.mark.parametrize(("law", "seed", "without"), [("ndoab", 2000, "completed"),
                                                     ("pid", 2003, "impact")])
def test_thrust_laws_keep_clear_of_the_sea_with_their_clearance_margin(
        law: str, seed: int, without: str) -> None:
    """The thrust-channel laws' honest set raises clearance mode's HGT_CLR_K to 6 (pid 10;
    honest_gains.py, paper-notes 44). Level 4, head seas, h_cmd = H_MIN, seeds off the
    tuning ones and the study's: with it the flight completes above H_MIN; with the paper's
    1.25 it comes below H_MIN, ndoab's completing, pid's into the sea."""
    assert HONEST_GAINS[law]["HGT_CLR_K"] == (10.0 if law == "pid" else 6.0)
    with_margin = _clearance_flight(law, 4, seed, ())
    assert with_margin["outcome"] == "completed"
    assert float(with_margin["min_clearance_m"]) > 5.0  # type: ignore[arg-type]
    bare = _clearance_flight(law, 4, seed, (), ("HGT_CLR_K", 1.25))
    assert bare["outcome"] == without
    if without == "completed":
        assert float(bare["min_clearance_m"]) < 5.0  # type: ignore[arg-type]


def test_preview_law_rides_out_a_tail_gust_with_the_envelope_protection() -> None:
    """ndoab-preview's honest set arms the envelope protection (honest_gains.py): at level 5
    in following seas, seed 4's tail gust at ~617 s takes the airspeed below the envelope's
    18 m/s for longer than a stall's 0.5 s without it, and not with it."""
    from autopilot.reference import PaperScenario
    from gcs_tools.flight import fly
    from sitl_plant.preview import PreviewParams

    def outcome(*params: tuple[str, float]) -> str:
        spec = FlightSpec(controller="ndoab-preview", preset="realistic", sea_level=5,
                          encounter="head", seed=4, honest=(("heading_deg", 0.0),),
                          params=params, scenario=PaperScenario(duration_s=640.0),
                          preview=PreviewParams())
        return str(fly(spec).metrics()["outcome"])

    assert HONEST_GAINS["ndoab-preview"]["FS_ENVL_ENABLE"] == 1.0
    assert outcome() == "completed"
    assert outcome(("FS_ENVL_ENABLE", 0.0)) == "envelope"
