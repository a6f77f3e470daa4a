"""Height reference: quintic segments joined in position, velocity and acceleration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.reference import HeightReference, PaperScenario, Quintic, RefPoint

EPS = 1e-7  # s, one-sided probe around a joint


def _jump(ref: HeightReference, t: float) -> tuple[float, float, float]:
    """|left - right| of (h, hdot, hddot) across t."""
    a, b = ref.at(t - EPS), ref.at(t + EPS)
    return abs(a.h_m - b.h_m), abs(a.hdot_m_s - b.hdot_m_s), abs(a.hddot_m_s2 - b.hddot_m_s2)


def _assert_continuous(ref: HeightReference, t: float, scale_h: float) -> None:
    """Jumps no bigger than what one smooth step of EPS can explain."""
    dh, dv, da = _jump(ref, t)
    assert dh < 1e-6 * max(1.0, scale_h), ("h", t, dh)
    assert dv < 1e-5 * max(1.0, scale_h), ("hdot", t, dv)
    assert da < 1e-4 * max(1.0, scale_h), ("hddot", t, da)


@settings(max_examples=200, deadline=None)
@given(h0=st.floats(-100, 200), v0=st.floats(-10, 10), a0=st.floats(-5, 5),
       h1=st.floats(-100, 200), T=st.floats(0.5, 200), t0=st.floats(0, 1000))
def test_quintic_meets_its_boundary_conditions(h0: float, v0: float, a0: float, h1: float,
                                               T: float, t0: float) -> None:
    """Given any start (h, hdot, hddot), target and duration, when the joining quintic is built,
    then it starts at the start point and ends at rest at the target."""
    q = Quintic.joining(t0, T, RefPoint(h0, v0, a0), h1)
    scale = 1.0 + abs(h0) + abs(h1) + abs(v0) * T + abs(a0) * T * T
    start, end = q.at(t0), q.at(t0 + T - 1e-9 * T)
    assert start == pytest.approx((h0, v0, a0), abs=1e-9 * scale)
    assert end.h_m == pytest.approx(h1, abs=1e-8 * scale)
    assert end.hdot_m_s == pytest.approx(0.0, abs=1e-7 * scale / T)
    assert end.hddot_m_s2 == pytest.approx(0.0, abs=1e-6 * scale / T**2)
    assert q.at(t0 + T) == pytest.approx((h1, 0.0, 0.0), abs=1e-8 * scale)
    assert q.at(t0 + 10 * T) == pytest.approx((h1, 0.0, 0.0), abs=1e-8 * scale)  # holds


def test_quintic_derivatives_are_consistent() -> None:
    """Given a quintic from a moving start, when h and hdot are differenced centrally, then they
    match hdot and hddot (1e-6)."""
    q = Quintic.joining(3.0, 20.0, RefPoint(50.0, -1.0, 0.2), 15.0)
    for t in np.linspace(3.5, 22.5, 13):
        h = 1e-4
        p, m, c = q.at(t + h), q.at(t - h), q.at(t)
        assert (p.h_m - m.h_m) / (2 * h) == pytest.approx(c.hdot_m_s, abs=1e-6)
        assert (p.hdot_m_s - m.hdot_m_s) / (2 * h) == pytest.approx(c.hddot_m_s2, abs=1e-6)


def test_quintic_refuses_non_positive_duration() -> None:
    """Given a zero duration, when a quintic is built, then ValueError names duration_s."""
    with pytest.raises(ValueError, match="duration_s"):
        Quintic.joining(0.0, 0.0, RefPoint(1.0, 0.0, 0.0), 2.0)


def test_paper_scenario_descends_smoothly_to_15_m() -> None:
    """Given the paper scenario, when sampled, then it holds 50 m for 40 s, descends over 80 s
    with continuous h, hdot, hddot (zero at both ends) and holds 15 m to 708 s."""
    ref = PaperScenario().reference()
    assert ref.at(0.0) == (50.0, 0.0, 0.0)
    assert ref.at(39.9) == (50.0, 0.0, 0.0)
    for t in (40.0, 120.0):
        _assert_continuous(ref, t, 50.0)
    mid = ref.at(80.0)
    assert mid.h_m == pytest.approx(32.5, abs=1e-9)  # a rest-to-rest quintic is symmetric
    assert mid.hdot_m_s == pytest.approx(-35.0 / 80.0 * 1.875, rel=1e-9)  # peak 15/8 of mean
    assert ref.at(120.0) == pytest.approx((15.0, 0.0, 0.0), abs=1e-9)
    assert ref.at(708.0) == pytest.approx((15.0, 0.0, 0.0), abs=1e-12)
    assert ref.target_h_m == pytest.approx(15.0, abs=1e-12)
    h = np.array([ref.at(t).h_m for t in np.linspace(40, 120, 200)])
    assert np.all(np.diff(h) <= 0.0)


def test_retarget_mid_manoeuvre_keeps_continuity_and_ends_at_rest() -> None:
    """Given the paper descent under way, when a new target (30 m) is commanded at 70 s, then
    h, hdot, hddot are continuous across 70 s, the old plan is dropped, and the new move ends at
    rest at 30 m after |dh| / rate (min 2 s)."""
    ref = PaperScenario().reference()
    before = ref.at(70.0)
    assert before.hdot_m_s < -0.5 and abs(before.hddot_m_s2) > 1e-3  # moving, accelerating
    duration = ref.retarget(70.0, 30.0, mean_rate_m_s=1.0)
    assert duration == pytest.approx(abs(30.0 - before.h_m) / 1.0)
    assert ref.at(70.0) == pytest.approx(before, abs=1e-12)
    _assert_continuous(ref, 70.0, 50.0)
    _assert_continuous(ref, 70.0 + duration, 50.0)
    assert ref.at(70.0 + duration) == pytest.approx((30.0, 0.0, 0.0), abs=1e-9)
    assert ref.at(500.0) == pytest.approx((30.0, 0.0, 0.0), abs=1e-9)
    assert ref.target_h_m == pytest.approx(30.0, abs=1e-12)


def test_retarget_twice_mid_manoeuvre_keeps_continuity() -> None:
    """Given a retarget under way, when retargeted again mid-move, then all three joints stay
    continuous and the reference ends at rest at the last target."""
    ref = PaperScenario().reference()
    d1 = ref.retarget(60.0, 40.0, 0.5)
    assert d1 > 2.0
    ref.retarget(62.5, 10.0, 2.0)
    for t in (40.0, 60.0, 62.5):
        _assert_continuous(ref, t, 50.0)
    assert ref.at(200.0) == pytest.approx((10.0, 0.0, 0.0), abs=1e-9)


def test_retarget_same_target_is_harmless() -> None:
    """Given a move to 30 m under way, when 30 m is commanded again (a retried command), then
    the reference is unchanged at every time and the same duration is returned."""
    ref = HeightReference(50.0)
    d1 = ref.retarget(10.0, 30.0, 1.0)
    samples = [ref.at(t) for t in np.linspace(0, 60, 121)]
    d2 = ref.retarget(15.0, 30.0, 1.0)
    assert d2 == d1 == pytest.approx(20.0)
    assert [ref.at(t) for t in np.linspace(0, 60, 121)] == samples


def test_retarget_to_current_height_at_rest_is_harmless() -> None:
    """Given a reference at rest at 50 m, when 50 m is commanded, then it stays 50 m at rest."""
    ref = HeightReference(50.0)
    assert ref.retarget(5.0, 50.0, 1.0) == 2.0  # the minimum duration
    for t in (0.0, 5.0, 6.0, 100.0):
        assert ref.at(t) == pytest.approx((50.0, 0.0, 0.0), abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(targets=st.lists(st.tuples(st.floats(0.1, 30.0), st.floats(3.0, 150.0)),
                        min_size=1, max_size=5),
       rate=st.floats(0.2, 5.0))
def test_any_retarget_sequence_is_continuous(targets: list[tuple[float, float]],
                                             rate: float) -> None:
    """Given any sequence of retargets at increasing times, when sampled around each command,
    then h, hdot, hddot are continuous and the end is at rest at the last target."""
    ref = HeightReference(50.0)
    t = 0.0
    for gap, h1 in targets:
        t += gap
        ref.retarget(t, h1, rate)
        _assert_continuous(ref, t, 150.0)
    end = ref.at(t + 200.0 / rate + 10.0)
    assert end == pytest.approx((targets[-1][1], 0.0, 0.0), abs=1e-8)


@pytest.mark.parametrize("bad", [
    lambda: HeightReference(math.nan),
    lambda: HeightReference(10.0).retarget(1.0, math.inf, 1.0),
    lambda: HeightReference(10.0).retarget(1.0, 5.0, 0.0),
    lambda: PaperScenario(final_h_m=0.0),
    lambda: PaperScenario(cruise_s=-1.0),
])
def test_invalid_reference_inputs_raise(bad: object) -> None:
    """Given a non-finite height or non-positive rate/height, when used, then ValueError."""
    with pytest.raises(ValueError):
        bad()  # type: ignore[operator]


def test_moves_must_be_added_in_time_order() -> None:
    """Given a move at 50 s, when one is added at 10 s, then ValueError."""
    ref = HeightReference(20.0)
    ref.add_move(50.0, 10.0, 5.0)
    with pytest.raises(ValueError, match="time order"):
        ref.add_move(10.0, 30.0, 5.0)
