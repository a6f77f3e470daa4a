"""The compiled controller's array layouts (``autopilot/laws/_core.py``'s module doc): the law
numbers, the slots of the configuration ``g`` (G_*), of the state ``st`` (S_*, A_*) and of the
output ``out`` (O_*). Constants only (the compiled code reads them as literals)."""

from __future__ import annotations

# ---- law numbers (CTRL_TYPE, fixed for ever: ground stations store them) -----------------
LAW_NDOAB = 0
LAW_BS = 1
LAW_PID = 2
LAW_SMC = 3
LAW_NDI = 4
LAW_ESO = 5
LAW_LDO = 6
LAW_NDOAB_LIFT = 7
LAW_BS_LIFT = 8
LAW_TECS = 9
LAW_PID_LIFT = 10
LAW_NUMBERS: tuple[int, ...] = tuple(range(11))
"""The CTRL_TYPE numbers :func:`law_step` has a branch for."""

# ---- g: the configuration ------------------------------------------------------------------
G_LAW = 0  # CTRL_TYPE
G_MODE = 1  # HGT_MODE (0 follow, 1 mean, 2 clearance)
G_THETA_D = 2  # trim pitch at CRUISE_SPD (rad)
G_THRUST_TRIM = 3  # trim thrust (N)
G_THR_MIN = 4  # THR_MIN (N)
G_THR_MAX = 5  # THR_MAX (N)
G_ELEV_MAX = 6  # ELEV_MAX (rad)
G_SIN_MIN = 7  # sin(PITCH_MIN_DEG)
G_MASS = 8  # model mass (kg)
G_RHO = 9  # model air density (kg/m^3)
G_AREA = 10  # model wing area (m^2)
G_CL0 = 11
G_CLA = 12  # CL_alpha (1/rad)
G_H_MIN = 13  # H_MIN (m)
G_CLR_K = 14  # HGT_CLR_K
G_MEAN_TAU = 15  # HGT_MEAN_TAU (s)
G_VAR_TAU = 16  # HGT_VAR_TAU (s)
G_K = 17  # 12 slots: AirframeParams.kernel_constants (seaskim/_kernels.py gives the order)
N_K = 12
# shared gains of the paper's laws (ThrustLaw)
G_A1 = 29
G_A3 = 30
G_A2 = 31
G_A4 = 32
G_L0 = 33
G_KH = 34
G_KHD = 35
# the laws' own gains
G_PID_KP = 36
G_PID_KI = 37
G_PID_KD = 38
G_PID_IMAX = 39
G_SMC_LAM = 40
G_SMC_K = 41
G_SMC_KS = 42
G_SMC_PHI = 43
G_NDI_KP = 44
G_NDI_KD = 45
G_ESO_B1 = 46
G_ESO_B2 = 47
G_ESO_B3 = 48
# the attitude laws' shared rows (ATTITUDE_PARAMS) and V0
G_ATT_W = 49
G_ATT_Z = 50
G_ATT_A2 = 51
G_ATT_A4 = 52
G_ATT_AMIN = 53  # rad
G_ATT_AMAX = 54  # rad
G_SPD_KV = 55
G_SPD_KI = 56
G_SPD_IMAX = 57
G_V0 = 58  # CRUISE_SPD (m/s)
G_LIFT_K1 = 59
G_LIFT_K3 = 60
G_LIFT_L0 = 61
G_LIFT_KH = 62
G_LIFT_KHD = 63
G_TECS_TCONST = 64
G_TECS_THR_DAMP = 65
G_TECS_THR_I = 66
G_TECS_PTCH_DAMP = 67
G_TECS_PTCH_I = 68
G_TECS_SPDWGHT = 69
G_TECS_SPD_K = 70
G_TECS_VACC = 71
G_TECS_IMAX = 72
G_PIDL_KP = 73
G_PIDL_KI = 74
G_PIDL_KD = 75
G_PIDL_IMAX = 76
N_G = 77

# ---- st: the state -------------------------------------------------------------------------
S_RADAR_T = 0  # last valid radar sample: t (s), h (m), hdot (m/s)
S_RADAR_H = 1
S_RADAR_HDOT = 2
S_RADAR_HAS = 3  # 1: a valid sample was seen since the last reset
S_INVALID_FRAMES = 4  # frames without a valid sample (never reset)
S_NO_SAMPLE_FRAMES = 5  # of them, flown before any valid sample (never reset)
S_NDO_Z = 6  # the NDO of Eq. 15 (one per controller, shared by the laws that use it)
S_NDO_ON = 7  # 1: started
S_PID_I = 8  # pid: int e_h dt
S_ESO_X1 = 9  # eso: x1hat, x2hat, x3hat, started
S_ESO_X2 = 10
S_ESO_X3 = 11
S_ESO_ON = 12
S_SEA_N = 13  # sea estimator: samples, mean, variance, then its last estimate
S_SEA_MEAN = 14
S_SEA_VAR = 15
S_SEA_ETA = 16
S_SEA_ETA_MEAN = 17
S_SEA_RATE = 18
S_SEA_HS = 19
S_MODE_PREV = 20  # HGT_MODE of the last configuration (never reset)
S_CREATED = 21  # 11 slots: 1 once a law has been selected (never reset)
S_ATT = 32  # 4 blocks of N_ATT slots, one per attitude law (number - LAW_NDOAB_LIFT)
N_ATT = 6
A_FILT_V = 0  # command filter theta_f (rad), theta_f' (rad/s), started
A_FILT_R = 1
A_FILT_ON = 2
A_SPD_I = 3  # airspeed loop int (V0 - V) dt (m)
A_TPREV = 4  # thrust applied over the last step (N), known
A_TPREV_ON = 5
S_TECS_I_THR = 56
S_TECS_I_PITCH = 57
S_PIDL_I = 58
N_ST = 59
SEA_N_ST = 7
"""Slots of one sea estimator (from S_SEA_N: count, mean, var, eta, eta_mean, rate, hs)."""

# ---- out: the command and the debug record ------------------------------------------------
O_THRUST = 0
O_ELEVATOR = 1
O_H_D = 2
O_HDOT_D = 3
O_THETA_D = 4
O_E_H = 5
O_E_2U = 6
O_E_TH = 7
O_E_2D = 8
O_D_HAT = 9
O_NDO_GAIN = 10
O_LYAP = 11
O_THRUST_UNSAT = 12
O_ELEVATOR_UNSAT = 13
O_SINGULAR = 14
O_RADAR_VALID = 15
O_HEIGHT_MODE = 16
O_ETA_EST = 17
O_ETA_MEAN = 18
O_HS_EST = 19
O_N_EXTRA = 20
O_EXTRA = 21
N_EXTRA_MAX = 8
N_OUT = 29
