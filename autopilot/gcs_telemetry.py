"""The GCS link's telemetry messages built from the vehicle's state (``GcsLink`` streams
them at their rates; docs/protocol.md, "Telemetry"). No sockets, no clock."""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs_wire import cm_per_s, deg_e7, gps_raw_int, mm
from autopilot.gnss import HOME_LAT_DEG, HOME_LON_DEG, gnss_fix, track_position
from autopilot.laws._failsafe import FS_ENVELOPE, FS_HOLD, FS_INS
from autopilot.mission import mission_current
from autopilot.vehicle import Vehicle
from seaskim import modes

M = mavlink

UINT16_MAX = 0xFFFF
"""common.xml's "unknown / not sent" value of many uint16 fields."""
ALTITUDE_TERRAIN_UNKNOWN_M = -1001.0
"""ALTITUDE.altitude_terrain on a radar dropout (common.xml: < -1000 means unknown)."""
BOTTOM_CLEARANCE_UNKNOWN_M = -1.0
"""ALTITUDE.bottom_clearance on a radar dropout (common.xml: negative means no measurement)."""
_NVF_NAMES = ("DHAT", "NDO_L", "LYAP", "ETA_EST", "H_D", "HGT_MODE", "ETA_MEAN", "HS_EST")


def telemetry_message(v: Vehicle, msg_id: int) -> Any:
    """The stream message ``msg_id`` from the vehicle's state now (a list for
    NAMED_VALUE_FLOAT's values; None: none to send, e.g. no step yet)."""
    last = v.last
    boot_ms = int(v.t_s * 1000) & 0xFFFFFFFF
    if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
        mode_flags, custom_mode = modes.heartbeat_mode(v.mode)  # PX4's encoding
        base = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED
                | M.MAV_MODE_FLAG_HIL_ENABLED | mode_flags)
        # a failsafe flying: CRITICAL (ArduPlane's and PX4's way of saying it)
        state = (M.MAV_STATE_STANDBY if not last else M.MAV_STATE_CRITICAL if v.failsafe
                 else M.MAV_STATE_ACTIVE)
        return M.MAVLink_heartbeat_message(M.MAV_TYPE_FIXED_WING, modes.HEARTBEAT_AUTOPILOT,
                                           base, custom_mode, state, 3)
    if msg_id == M.MAVLINK_MSG_ID_SYS_STATUS:
        sensors = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_LASER_POSITION
                   | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | M.MAV_SYS_STATUS_SENSOR_GPS
                   | M.MAV_SYS_STATUS_AHRS)
        # No geofence, so never breached: its health bit stays set (as ArduPilot does);
        # MAVProxy's fence module reads a clear GEOFENCE health bit as "fence breach".
        health = (sensors if last else 0) | M.MAV_SYS_STATUS_GEOFENCE
        if last and not last[2].radar_healthy:  # no return; or judged unhealthy (FS_RADAR)
            health &= ~M.MAV_SYS_STATUS_SENSOR_LASER_POSITION
        if v.failsafe & FS_INS:  # the INS suspect (docs/failsafes.md)
            health &= ~M.MAV_SYS_STATUS_AHRS
        if v.failsafe & (FS_ENVELOPE | FS_HOLD):  # the height not controlled as asked
            health &= ~M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
        # no battery model: voltage UINT16_MAX, current -1, remaining -1 ("not sent")
        return M.MAVLink_sys_status_message(sensors, sensors, health, 0,
                                            UINT16_MAX, -1, -1, 0, 0, 0, 0, 0, 0)
    if msg_id == M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
        return M.MAVLink_extended_sys_state_message(
            M.MAV_VTOL_STATE_UNDEFINED,
            M.MAV_LANDED_STATE_IN_AIR if last else M.MAV_LANDED_STATE_ON_GROUND)
    if msg_id == M.MAVLINK_MSG_ID_MISSION_CURRENT:
        return mission_current(v.mission, v.mode == "AUTO")
    if msg_id == M.MAVLINK_MSG_ID_HOME_POSITION:
        return M.MAVLink_home_position_message(
            int(HOME_LAT_DEG * 1e7), int(HOME_LON_DEG * 1e7), 0, 0.0, 0.0, 0.0,
            [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0)
    if last is None:
        return None
    s, cmd, dbg = last
    if msg_id == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
        lat, lon = track_position(s.x_m)
        vx = s.v_m_s * math.cos(s.gamma_rad)
        vz = -s.v_m_s * math.sin(s.gamma_rad)
        return M.MAVLink_global_position_int_message(
            boot_ms, deg_e7(lat), deg_e7(lon), mm(s.h_cal_m),
            mm(s.h_cal_m), cm_per_s(vx), 0, cm_per_s(vz), 0)
    if msg_id == M.MAVLINK_MSG_ID_GPS_RAW_INT:
        return gps_raw_int(int(s.t_s * 1e6), gnss_fix(s.x_m, s.h_cal_m, s.v_m_s,
                                                       s.gamma_rad))
    if msg_id == M.MAVLINK_MSG_ID_ALTITUDE:
        # common.xml: altitude_terrain is the altitude above terrain (here the radar
        # height above the surface), unknown below -1000; bottom_clearance unknown if < 0
        radar_ok = math.isfinite(s.h_m)
        return M.MAVLink_altitude_message(
            int(s.t_s * 1e6), s.h_cal_m, s.h_cal_m, s.h_cal_m, s.h_cal_m,
            s.h_m if radar_ok else ALTITUDE_TERRAIN_UNKNOWN_M,
            s.h_m if radar_ok else BOTTOM_CLEARANCE_UNKNOWN_M)
    if msg_id == M.MAVLINK_MSG_ID_VFR_HUD:
        throttle = int(round(100 * cmd.thrust_n / v.params["THR_MAX"]))
        return M.MAVLink_vfr_hud_message(s.v_m_s, s.v_m_s * math.cos(s.gamma_rad), 0,
                                         max(0, min(100, throttle)), s.h_cal_m,
                                         s.v_m_s * math.sin(s.gamma_rad))
    if msg_id == M.MAVLINK_MSG_ID_ATTITUDE:
        return M.MAVLink_attitude_message(boot_ms, 0.0, s.theta_rad, 0.0, 0.0, s.q_rad_s,
                                          0.0)
    if msg_id == M.MAVLINK_MSG_ID_DISTANCE_SENSOR:
        cm = int(round(s.h_m * 100)) if math.isfinite(s.h_m) else 65535
        return M.MAVLink_distance_sensor_message(
            boot_ms, 20, 50000, max(0, min(65535, cm)), M.MAV_DISTANCE_SENSOR_RADAR, 0,
            M.MAV_SENSOR_ROTATION_PITCH_270, 255)
    if msg_id == M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT:
        values = (dbg.d_hat_m_s2, dbg.ndo_gain, dbg.lyap_ctrl, s.h_cal_m - s.h_m, dbg.h_d_m,
                  dbg.height_mode, dbg.eta_mean_m, dbg.hs_est_m)
        return [M.MAVLink_named_value_float_message(boot_ms, n.encode(), float(x))
                for n, x in zip(_NVF_NAMES, values, strict=True)]
    return None
