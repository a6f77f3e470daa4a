"""Control laws as plug-ins (autopilot/laws/): the registry, the table it feeds, the interface."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from numba import njit

from autopilot import laws
from autopilot.control import Command, Controller, Sensors
from autopilot.laws import _core, layout
from autopilot.laws.base import LIMIT_PARAMS, SHARED_PARAMS, Law
from autopilot.paramdef import Param
from autopilot.params import CONTROLLERS, PAPER_CONTROLLERS, TABLE, ParamSet, for_paper
from autopilot.reference import RefPoint


def test_registry_orders_the_laws_by_their_ctrl_type_number() -> None:
    """Given the registered laws, then CONTROLLERS lists them by number 0..n-1 (the CTRL_TYPE
    values ground stations store), the paper's seven keep their historic numbers (and are
    the ones marked ``in_paper``), issue 11's attitude laws follow, then issue 23's
    preview law."""
    paper = ("ndoab", "bs", "pid", "smc", "ndi", "eso", "ldo")
    assert CONTROLLERS == tuple(laws.LAWS) == (*paper, "ndoab-lift", "bs-lift", "tecs",
                                               "pid-lift", "ndoab-preview")
    assert PAPER_CONTROLLERS == paper
    assert [cls.number for cls in laws.LAWS.values()] == list(range(len(CONTROLLERS)))


def test_the_table_collects_every_law_row_once_in_order() -> None:
    """Given the laws' declared rows, then TABLE holds CTRL_TYPE, the shared rows, each law's
    rows in CTRL_TYPE order, the limits and the vehicle's rows, each name once."""
    names = [p.name for p in TABLE]
    assert len(names) == len(set(names))
    own = [p.name for cls in laws.LAWS.values() for p in cls.params]
    shared = [p.name for p in SHARED_PARAMS]
    limits = [p.name for p in LIMIT_PARAMS]
    assert names[: 1 + len(shared) + len(own) + len(limits)] == ["CTRL_TYPE", *shared, *own,
                                                                  *limits]
    assert own[:4] == ["PID_KP", "PID_KI", "PID_KD", "PID_IMAX"]


def test_a_second_law_with_a_taken_name_is_refused() -> None:
    with pytest.raises(laws.LawError, match="two control laws"):
        laws.register(_law("ndoab", 99))


@njit(cache=False)
def _hold_step(c: object, s: object, x: object, out: object) -> None:  # pragma: no cover
    pass


def _law(name: str, number: int | None, **kw: object) -> type[Law]:
    """A law class declared as a module would (not registered)."""
    attrs: dict[str, object] = {"name": name, "number": number, "summary": "test only",
                                "step": _hold_step, **kw}
    return type(f"Law_{name}", (Law,), attrs)


def test_the_registry_gives_undeclared_numbers_after_the_declared_ones_by_name() -> None:
    builtin = list(laws.LAWS.values())
    n = len(builtin)
    b, a = _law("zz-b", None), _law("zz-a", None)
    try:
        ordered = laws._numbered([*builtin, b, a])
        assert [c.name for c in ordered[n:]] == ["zz-a", "zz-b"]
        assert (a.number, b.number) == (n, n + 1)
    finally:
        a.number = b.number = None


@pytest.mark.parametrize("bad, why", [
    (lambda: _law("gap", 40), "without a gap"),
    (lambda: _law("twin-number", 3), "both declare CTRL_TYPE 3"),
])
def test_numbers_that_clash_or_leave_a_gap_are_refused(bad: Callable[[], type[Law]],
                                                       why: str) -> None:
    with pytest.raises(laws.LawError, match=why):
        laws._numbered([*laws.LAWS.values(), bad()])


@pytest.mark.parametrize("bad, why", [
    (lambda: _law("plain", 11, step=lambda c, s, x, out: None), "must be an @njit"),
    (lambda: _law("chatty", 11, debug_fields=tuple(f"v{i}" for i in range(9))),
     "at most 8 debug fields"),
    (lambda: _law("sea", 11, state=(("i", 0.0),)), "state name 'sea' is taken"),
    (lambda: _law("tecs2", 11, params=(Param("TECS_NEW", "", 0, 1, 0.5, "clash"),)),
     "group 'tecs' of tecs"),
    (lambda: _law("reader", 11, reads=(Param("NOPE_K", "", 0, 1, 0.5, "nobody's"),)),
     r"reads \['NOPE_K'\], which no registered law declares"),
    (lambda: _law("dup-state", 11, state=(("i", 0.0), ("i", 1.0))), "declared twice"),
])
def test_a_law_whose_layout_clashes_or_is_missing_is_refused(bad: Callable[[], type[Law]],
                                                            why: str) -> None:
    """The registry's checks (autopilot.laws._check): each refusal names the law and why."""
    cls = bad()
    with pytest.raises(laws.LawError, match=why) as e:
        laws._check([*laws.LAWS.values(), cls])
    assert repr(cls.name) in str(e.value)


def test_every_law_reads_records_made_from_its_declarations() -> None:
    """The composed records hold each law's gains (from its rows, degrees in radians) and
    its state (from its declaration), and the controller writes the parameter values there."""
    ctrl = Controller(ParamSet(for_paper("tecs") | {"TECS_TCONST": 1.25, "ATT_AMIN": -4.0}))
    c, st = ctrl.core()["c"][0], ctrl.core()["s"][0]
    assert c["tecs"]["tconst"] == 1.25
    assert c["att"]["amin_rad"] == math.radians(-4.0)
    assert c["law"] == laws.LAWS["tecs"].number
    assert set(st["tecs"].dtype.names) == {"att", "i_thr_m2_s3", "i_pitch_m2_s2"}
    assert st["tecs"]["att"]["thrust_prev_on"] == np.False_
    for cls in laws.LAWS.values():
        for row in cls.rows():
            group, field = layout.gain_field(row)
            assert field in c[group].dtype.names, (cls.name, row.name)
        if cls.state:
            assert tuple(st[cls.key()].dtype.names) == tuple(n for n, _ in cls.state)
    assert _core.OUT.names[:2] == Command._fields


def test_a_reset_restores_the_declared_initial_values_and_keeps_the_counters() -> None:
    ctrl = Controller(ParamSet(for_paper("pid")))
    for k in range(3):
        ctrl.update(Sensors(k * 0.01, math.nan if k == 0 else 48.0, 0.0, 25.0, 0.0, 0.07, 0.0),
                    RefPoint(50.0, 0.0, 0.0), 0.01)
    st = ctrl.core()["s"]
    assert st["pid"]["i_m_s"][0] != 0.0 and st["radar"]["has"][0]
    ctrl.reset()
    assert st["pid"]["i_m_s"][0] == 0.0 and not st["radar"]["has"][0]
    assert math.isnan(st["radar"]["h_m"][0])
    assert ctrl.radar.counts() == {"invalid_frames": 1, "no_sample_frames": 1}
    assert st["created"][0][laws.LAWS["pid"].number] == 1  # selected before: no re-entry
