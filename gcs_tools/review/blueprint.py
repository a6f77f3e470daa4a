"""The default rerun layout of a flight review (panels of docs/review.md).

Views select entities by path, so the same blueprint shows a gcs sim / gcs fly flight, a
MAVLink log (whatever of its entities exist) and an overlay of several runs (one entity prefix
per run label, :func:`review_blueprint` with several prefixes).
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

PANELS: tuple[str, ...] = ("Height tracking", "Sea and sensors", "Disturbance estimation",
                           "Controls", "Attitude and speed", "Envelope", "Stability", "3D",
                           "Events")
"""Panel (container) names of the default review, in layout order."""

# (panel, view title, entity paths relative to a run prefix)
_TIME_SERIES: tuple[tuple[str, tuple[tuple[str, tuple[str, ...]], ...]], ...] = (
    ("Height tracking", (
        ("h, h_d and the 3 % band (m)", ("height/tracking_m", "height/radar_h_m",
                                         "height/altitude_m", "height/distance_sensor_m")),
        ("sea surface eta and altitude h_cal (m)", ("height/sea_m", "height/h_cal_m",
                                                     "height/global_alt_m",
                                                     "height/vfr_alt_m")),
    )),
    ("Sea and sensors", (
        ("true vs radar-seen surface eta, eta_radar (m)", ("sensors/surface_m",)),
        ("inertial height h_cal (m)", ("sensors/inertial_height_m",
                                       "height/local_position_m")),
    )),
    ("Disturbance estimation", (
        ("d = -eta_ddot and d_hat (m/s^2)", ("disturbance/d_m_s2",)),
        ("NDO gain L(X)", ("disturbance/ndo_gain",)),
    )),
    ("Controls", (
        ("thrust T (N) and its limits", ("controls/thrust_n", "controls/thrust_limits_n",
                                          "controls/throttle_pct")),
        ("elevator delta_e (deg) and +-30 deg", ("controls/elevator_deg",
                                                 "controls/elevator_limits_deg")),
    )),
    ("Attitude and speed", (
        ("pitch theta, theta_d; alpha, gamma (deg)", ("attitude/pitch_deg",
                                                      "attitude/flight_path_deg",
                                                      "attitude/attitude_deg")),
        ("pitch rate q (deg/s)", ("attitude/q_deg_s", "attitude/rates_deg_s")),
        ("airspeed V (m/s)", ("speed/**",)),
    )),
    ("Envelope", (
        ("angle of attack alpha (deg) and its limits", ("envelope/alpha_deg",
                                                        "envelope/alpha_limits_deg")),
        ("airspeed V (m/s) and its limits", ("envelope/v_m_s", "envelope/v_limits_m_s")),
        ("load factor n and its limits", ("envelope/load_factor",
                                          "envelope/load_factor_limits")),
        ("excursions: alpha (1), V (2), n (3) outside", ("envelope/excursions",)),
    )),
    ("Stability", (
        ("sqrt of the Lyapunov function (Eq. 22)", ("stability/sqrt_lyapunov",)),
        ("backstepping errors e_h (m), e_2u (m/s)", ("stability/errors",)),
    )),
    # shown only when asked for (``optional``): flights that have their data
    ("Lift loop", (
        ("angle of attack: alpha_c vs alpha (deg)", ("lift/alpha_deg",)),
        ("pitch: theta_c, theta_f vs theta (deg)", ("lift/pitch_deg",)),
        ("speed loop: V vs V0 (m/s)", ("lift/speed_m_s",)),
        ("speed error V0 - V (m/s)", ("lift/v_err_m_s",)),
        ("thrust T (N)", ("controls/thrust_n",)),
    )),
    ("Sea estimator", (
        ("eta_est, eta_mean vs true and radar-seen eta (m)", ("estimator/eta_m",)),
        ("estimated significant height Hs_est (m)", ("estimator/hs_m",)),
        ("height mode HGT_MODE", ("estimator/height_mode",)),
    )),
)
OPTIONAL: tuple[str, ...] = ("Lift loop", "Sea estimator")
"""Panels of :func:`review_blueprint` shown only when named in its ``optional`` (see
:func:`gcs_tools.review.plots.optional_panels`)."""
_NAMED = ("named values (NAMED_VALUE_FLOAT)", ("named/**",))


def _contents(prefixes: Sequence[str], paths: Sequence[str]) -> list[str]:
    return [f"+ {p}/{path}" for p in prefixes for path in paths]


def _whole_flight(duration_s: float | None) -> rrb.TimeAxis:
    """The whole flight on the x axis (0 to ``duration_s``, else all data). (Linking the axes
    to the global time view instead shows a +-30 s window around the cursor in 0.41.)"""
    if duration_s is not None:
        start = rrb.TimeRangeBoundary.absolute(seconds=0.0)
        end = rrb.TimeRangeBoundary.absolute(seconds=duration_s)
    else:
        start = end = rrb.TimeRangeBoundary.infinite()
    return rrb.TimeAxis(view_range=rrb.TimeRange(start=start, end=end),
                        link=rrb.components.LinkAxis.Independent)


def review_blueprint(prefixes: Sequence[str] = ("",), with_3d: bool = True,
                     named_values: bool = False, duration_s: float | None = None,
                     timeline: str = "sim_time", optional: Sequence[str] = ()
                     ) -> rrb.Blueprint:
    """The review layout; ``prefixes`` are the runs' entity prefixes ("" for a single run,
    "/<label>" for an overlay); ``named_values`` adds a view of NAMED_VALUE_FLOAT (logs);
    ``duration_s`` (sim time) fixes the plots' x axis to the flight (else all the data);
    ``optional``: the :data:`OPTIONAL` panels to show as well (the lift loop, the estimator).
    The time cursor follows the newest data: the end of a finished flight."""
    prefixes = [p.rstrip("/") for p in prefixes]
    panels: list[rrb.Container | rrb.View] = []
    for panel, views in _TIME_SERIES:
        if panel in OPTIONAL and panel not in optional:
            continue
        if panel == "Stability" and named_values:
            views = (*views, _NAMED)
        panels.append(rrb.Vertical(
            *[rrb.TimeSeriesView(name=f"{panel}: {title}", origin="/",
                                 contents=_contents(prefixes, paths),
                                 axis_x=_whole_flight(duration_s),
                                 plot_legend=rrb.PlotLegend(rrb.Corner2D.RightTop))
              for title, paths in views],
            name=panel))
    if with_3d:
        panels.append(rrb.Vertical(rrb.Spatial3DView(
            name="3D: aircraft over the sea (x along track, z up)", origin="/",
            contents=_contents(prefixes, ["world/**"]), background=(8, 16, 32),
            eye_controls=rrb.EyeControls3D(
                kind=rrb.Eye3DKind.Orbital, position=(-70.0, -95.0, 40.0),
                look_target=(30.0, 0.0, 5.0), eye_up=(0.0, 0.0, 1.0))),
            name="3D"))
    events = rrb.Horizontal(
        rrb.StateTimelineView(name="Events: mode", origin="/",
                              contents=_contents(prefixes, ["mode"]),
                              time_view=_whole_flight(duration_s)),
        rrb.TextLogView(name="Events: log", origin="/", contents=_contents(prefixes, ["events"])),
        name="Events", column_shares=[1.0, 2.0])
    return rrb.Blueprint(
        rrb.Vertical(rrb.Grid(*panels, grid_columns=4, name="Flight"), events,
                     row_shares=[4.0, 1.2]),
        rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=timeline,
                      play_state="following"))
