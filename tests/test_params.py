"""The parameter table: defaults, ids, validation, consistency (autopilot.params)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control import Controller, Sensors
from autopilot.params import (
    BY_NAME,
    CONTROLLERS,
    PAPER_NDO_GAINS,
    TABLE,
    ParamError,
    ParamSet,
    check,
    for_paper,
    markdown_table,
)
from autopilot.reference import RefPoint
from seaskim.airframe import AirframeParams, trim_level


def _snapshot(ps: ParamSet) -> tuple[dict[str, float], int]:
    return dict(ps), ps.version


def test_defaults_are_in_range_and_ids_fit_mavlink() -> None:
    """Given the table, when inspected, then every default lies in [min, max], min < max, every
    id is unique, upper-case and at most 16 characters (MAVLink param_id)."""
    names = [p.name for p in TABLE]
    assert len(set(names)) == len(names)
    for p in TABLE:
        assert p.min < p.max, p.name
        assert p.min <= p.default <= p.max, p.name
        assert len(p.name) <= 16 and p.name == p.name.upper(), p.name
        assert p.description
    ps = ParamSet()
    assert dict(ps) == {p.name: float(p.default) for p in TABLE}
    assert ps.controller == "ndoab" and ps.version == 0


def test_defaults_match_the_paper() -> None:
    """Given the defaults, when read, then they are the paper's: alpha1..4 = 6/2/5/12 as the
    spec assigns them, L0 = 2, Kh/Khd = 0.3/0.05, V0 = 25 m/s, T <= 800 N, elevator 30 deg."""
    ps = ParamSet()
    assert (ps["BS_A1"], ps["BS_A3"], ps["BS_A2"], ps["BS_A4"]) == (6.0, 2.0, 5.0, 12.0)
    assert (ps["NDO_L0"], ps["NDO_KH"], ps["NDO_KHD"]) == (2.0, 0.3, 0.05)
    assert (ps["CRUISE_SPD"], ps["THR_MAX"], ps["ELEV_MAX"]) == (25.0, 800.0, 30.0)


def _bad_values(name: str) -> list[float]:
    p = BY_NAME[name]
    span = p.max - p.min
    return [p.min - 0.01 * span - 1e-6, p.max + 0.01 * span + 1e-6, math.nan, math.inf,
            -math.inf]


@pytest.mark.parametrize("name", [p.name for p in TABLE])
def test_out_of_range_and_non_finite_values_are_refused(name: str) -> None:
    """Given a parameter set, when a value below min, above max, NaN or infinite is set, then
    ParamError names the parameter and the set (values and version) is unchanged."""
    ps = ParamSet()
    before = _snapshot(ps)
    for value in _bad_values(name):
        with pytest.raises(ParamError, match=name):
            ps.set(name, value)
        assert _snapshot(ps) == before


@pytest.mark.parametrize("value", ["3", None, True, [1.0]])
def test_non_numbers_are_refused(value: object) -> None:
    """Given a value that is not a number (a string, None, a bool), when set, then ParamError and
    the set is unchanged."""
    ps = ParamSet()
    before = _snapshot(ps)
    with pytest.raises(ParamError):
        ps.set("BS_A1", value)  # type: ignore[arg-type]
    assert _snapshot(ps) == before


def test_unknown_name_is_refused() -> None:
    """Given an unknown id, when set or checked, then ParamError names it, the set unchanged."""
    ps = ParamSet()
    before = _snapshot(ps)
    with pytest.raises(ParamError, match="NOT_A_PARAM"):
        ps.set("NOT_A_PARAM", 1.0)
    with pytest.raises(ParamError, match="bs_a1"):
        check("bs_a1", 1.0)  # ids are case-sensitive
    assert _snapshot(ps) == before
    with pytest.raises(ParamError):
        ParamSet({"NOT_A_PARAM": 1.0})


@pytest.mark.parametrize("value", [0.5, 2.25, 6.0 - 1e-9])
def test_non_integer_ctrl_type_is_refused(value: float) -> None:
    """Given CTRL_TYPE, when a non-integer value is set, then ParamError and nothing changes;
    an integral float selects that controller."""
    ps = ParamSet()
    before = _snapshot(ps)
    with pytest.raises(ParamError, match="CTRL_TYPE"):
        ps.set("CTRL_TYPE", value)
    assert _snapshot(ps) == before
    ps.set("CTRL_TYPE", 3.0)
    assert ps.controller == CONTROLLERS[3] == "smc"
    with pytest.raises(ParamError, match="CTRL_TYPE"):
        ps.set("CTRL_TYPE", float(len(CONTROLLERS)))


@pytest.mark.parametrize("thr_min, thr_max", [(100.0, 100.0), (300.0, 200.0)])
def test_thrust_min_not_below_max_is_refused(thr_min: float, thr_max: float) -> None:
    """Given THR_MAX set, when THR_MIN >= THR_MAX is asked (either order), then ParamError and
    the set is unchanged."""
    ps = ParamSet()
    ps.set("THR_MAX", thr_max)
    before = _snapshot(ps)
    with pytest.raises(ParamError, match="THR_MIN"):
        ps.set("THR_MIN", thr_min)
    assert _snapshot(ps) == before
    ps2 = ParamSet({"THR_MIN": min(thr_min, 799.0)})
    before2 = _snapshot(ps2)
    with pytest.raises(ParamError, match="THR_MAX"):
        ps2.set("THR_MAX", min(thr_min, 799.0))
    assert _snapshot(ps2) == before2
    with pytest.raises(ParamError):
        ParamSet({"THR_MAX": thr_max, "THR_MIN": thr_min})


def test_alt_floor_not_below_ceiling_is_refused() -> None:
    """Given ALT_CEIL 20 m, when ALT_FLOOR 20 m is set, then ParamError, set unchanged."""
    ps = ParamSet({"ALT_CEIL": 20.0})
    before = _snapshot(ps)
    with pytest.raises(ParamError, match="ALT_FLOOR"):
        ps.set("ALT_FLOOR", 20.0)
    assert _snapshot(ps) == before


@settings(max_examples=300, deadline=None)
@given(name=st.sampled_from([p.name for p in TABLE]),
       value=st.floats(allow_nan=True, allow_infinity=True, width=64))
def test_set_accepts_exactly_the_valid_values(name: str, value: float) -> None:
    """Given any float for any parameter, when set, then it is accepted iff finite, in range,
    integral where required and consistent; accepted values are stored and bump the version."""
    p = BY_NAME[name]
    ps = ParamSet()
    before = _snapshot(ps)
    trial = dict(ps)
    trial[name] = value
    valid = (math.isfinite(value) and p.min <= value <= p.max
             and (not p.integer or value == int(value))
             and trial["THR_MIN"] < trial["THR_MAX"] and trial["ALT_FLOOR"] < trial["ALT_CEIL"])
    if valid:
        assert ps.set(name, value) == value
        assert ps[name] == value and ps.version == before[1] + 1
    else:
        with pytest.raises(ParamError):
            ps.set(name, value)
        assert _snapshot(ps) == before


@settings(max_examples=60, deadline=None)
@given(v0=st.floats(BY_NAME["CRUISE_SPD"].min, BY_NAME["CRUISE_SPD"].max))
def test_every_accepted_cruise_speed_can_be_flown(v0: float) -> None:
    """Given any CRUISE_SPD the table accepts, when the controller trims at it and updates,
    then it does not raise (an accepted parameter must not crash the autopilot in flight)."""
    trim_level(AirframeParams(), v0)
    ctrl = Controller(ParamSet({"CRUISE_SPD": v0}))
    cmd, _ = ctrl.update(Sensors(0.0, 50.0, 0.0, v0, 0.0, 0.05, 0.0), RefPoint(50, 0, 0), 0.01)
    assert math.isfinite(cmd.thrust_n) and math.isfinite(cmd.elevator_rad)


def test_for_paper_selects_controller_and_table4_gains() -> None:
    """Given a controller and sea level, when for_paper builds overrides, then CTRL_TYPE is its
    index and Kh/Khd follow Table 4 (level 7 for 6-8, levels 5/4 for 1-5)."""
    assert PAPER_NDO_GAINS[7] == (0.3, 0.05) and PAPER_NDO_GAINS[5] == PAPER_NDO_GAINS[4]
    for level, gains in ((8, (0.3, 0.05)), (7, (0.3, 0.05)), (6, (0.3, 0.05)),
                         (5, (0.5, 0.03)), (4, (0.5, 0.03)), (1, (0.5, 0.03))):
        o = for_paper("ldo", level)
        assert o["CTRL_TYPE"] == CONTROLLERS.index("ldo")
        assert (o["NDO_KH"], o["NDO_KHD"]) == gains
    assert for_paper("pid") == {"CTRL_TYPE": 2.0}
    with pytest.raises(ParamError, match="controller"):
        for_paper("lqr")


def test_markdown_table_lists_every_parameter() -> None:
    """Given the table, when rendered as markdown, then there is one row per parameter."""
    rows = [r for r in markdown_table().splitlines() if r.startswith("| `")]
    assert [r.split("`")[1] for r in rows] == [p.name for p in TABLE]
