"""Index layout of the plant kernel's arrays (states, parameters, inputs, outputs).

The numba kernel works on plain float64 arrays with a leading ensemble axis:
``x[n, X.*]`` states, ``p[n, P.*]`` parameters, ``u[k, U.*]`` inputs at the 10 Hz sample
instants, ``y[n, k, Y.*]`` recorded outputs.  These IntEnums name every column so the
kernel and the Python side agree on one layout (numba treats IntEnum members as constants).
"""
from __future__ import annotations

from enum import IntEnum

MAX_CELLS = 24   # upper bound of recuperator wall cells (1 for the paper form)


class X(IntEnum):
    """State columns.  Integrated states first, then memories of the previous step."""

    OMEGA = 0        # shaft angular speed, rad/s (Eq. 20)
    T_C_OUT = 1      # compressor outlet / virtual casing temperature, K (Eq. 8)
    T_CC_OUT = 2     # combustor outlet temperature = TIT, K (Eq. 19)
    T_T_OUT = 3      # turbine outlet / virtual casing temperature = TOT, K (Eq. 11)
    IRB_INT = 4      # IRB speed-loop integrator, W
    IRB_REF = 5      # IRB slew-limited speed reference, rad/s
    P_EL = 6         # electrical power command of the IRB, W (held between ticks)
    FUEL_INT = 7     # fuel-controller integrator, kg/s
    M_F = 8          # fuel mass flow command, kg/s (held between 10 Hz ticks)
    TOT_MEAS = 9     # thermocouple-lagged TOT seen by the fuel controller, K
    BETA_C = 10      # last matched compressor beta (warm start of the matching)
    T_REC_C_OUT = 11  # last recuperator cold outlet temperature, K (pipe corrected flow)
    T_REC_H_OUT = 12  # last recuperator hot outlet temperature, K
    M_AIR = 13       # last air mass flow, kg/s (effects that scale with flow)
    T_W0 = 14        # recuperator wall temperature(s), K (Eq. 16); cells T_W0 .. T_W0+MAX_CELLS-1
    # --- appended (issue 10): IRB reference shaper memory (control/irb.shape_reference) ---
    NREF_STARTED = T_W0 + MAX_CELLS   # 0 in a start state: the shaper starts at IRB_REF on the first tick
    NREF_SAMPLE = T_W0 + MAX_CELLS + 1  # last N_ref sample the shaper saw, rad/s
    NREF_SHAPED = T_W0 + MAX_CELLS + 2  # shaped reference (input of the slew limiter), rad/s
    NREF_RATE = T_W0 + MAX_CELLS + 3    # slope of the shaper's current ramp, rad/s^2
    # --- appended (issue 10): power meter, P_el averaged over each sample period ---
    PEL_SUM = T_W0 + MAX_CELLS + 4      # sum of the per-step P_el over the current sample period, W
    PEL_COUNT = T_W0 + MAX_CELLS + 5    # steps summed so far in the current sample period
    PEL_MEAN = T_W0 + MAX_CELLS + 6     # mean P_el of the last complete sample period, W
    PEL_HAVE = T_W0 + MAX_CELLS + 7     # 1 once PEL_MEAN holds a complete period (0: report the step's P_el)


NX = X.PEL_HAVE + 1


class P(IntEnum):
    """Parameter columns (SI)."""

    T_REF = 0; P_REF = 1; OMEGA_NOM = 2; DT = 3
    C_FLOW_SCALE = 4; C_CASING = 5; G_TC = 6
    T_FLOW_SCALE = 7; T_CASING = 8; G_T_LOSS = 9; T_TIT_DESIGN = 10
    REC_MODEL = 11; UA = 12; N_CELLS = 13; C_WALL = 14; DP_COLD = 15; DP_HOT_A = 16; DP_HOT_B = 17
    C_CC = 18; ETA_CC = 19; H_FUEL = 20; LHV = 21; CC_A = 22; CC_B = 23
    PIPE_CR_A = 24; PIPE_CR_B = 25; PIPE_RC_A = 26; PIPE_RC_B = 27
    PIPE_TR_A = 28; PIPE_TR_B = 29; PIPE_EX_A = 30; PIPE_EX_B = 31
    INERTIA = 32; P_BEARING_NOM = 33; BEARING_EXP = 34; ETA_GEN = 35; ETA_PE = 36
    IRB_KP = 37; IRB_KI = 38; IRB_B = 39; IRB_RAMP = 40; IRB_PMAX = 41; IRB_PMOTOR = 42
    FUEL_KP = 43; FUEL_KI = 44; FUEL_MIN = 45; FUEL_MAX = 46
    TC_TAU = 47; SAMPLE_DT = 48; ISEN_METHOD = 49; MATCH_TOL = 50
    THERMAL_SCALE = 51   # multiplies every heat capacity (1 = physical; <1 for steady marching)
    WALL_FROZEN = 52     # 1 holds the recuperator wall temperatures (hot-start initialisation)
    T_AMB = 53
    # --- effect channels: where extra physics plugs in without editing the components ---
    FX_ETA_C = 54        # multiplier on compressor isentropic efficiency (1 = none)
    FX_ETA_T = 55        # multiplier on turbine isentropic efficiency
    FX_FLOW_C = 56       # multiplier on compressor corrected flow
    FX_FLOW_T = 57       # multiplier on turbine corrected flow (swallowing capacity)
    FX_G_INLET = 58      # W/K, turbine-casing heat into the compressor *inlet* flow (diabatic compression)
    FX_Q_C = 59          # W, extra heat into the compressor casing (Eq. 8 source term)
    FX_G_REC_LOSS = 60   # W/K, recuperator wall heat loss to ambient
    FX_DP_SCALE = 61     # multiplier on all pressure losses
    SPEED_HELD = 62      # 1 holds the shaft speed; P_el then closes Eq. (20) (steady solves)
    IRB_JFF = 63         # IRB's rotor-inertia estimate for its acceleration feed-forward, kg m^2


NP = 64


class U(IntEnum):
    """Input columns, one row per sample instant (10 Hz), held in between."""

    N_REF_RPM = 0    # speed reference, rpm
    TOT_REF = 1      # TOT reference, K
    FUEL_MODE = 2    # 0 = open loop (fuel given), 1 = closed loop on TOT_ref
    M_F_OPEN = 3     # open-loop fuel mass flow, kg/s
    T_IN = 4         # compressor inlet temperature, K (boundary condition)
    P_IN = 5         # compressor inlet pressure, Pa (boundary condition)
    P_AMB = 6        # exhaust discharge pressure, Pa
    TOT_NOISE = 7    # additive noise on the TOT measurement the fuel controller sees, K


NU = 8


class Y(IntEnum):
    """Recorded output columns (at the sample instants).

    Algebraic outputs are the values at the step starting at the sample instant, except
    ``P_EL``: the power meter's mean over the sample period just ended (kernel._power_meter;
    ``P_EL_INST`` is the step's own value)."""

    TIME = 0; OMEGA = 1; SPEED_RPM = 2
    T1 = 3; P1 = 4; T2 = 5; P2 = 6; T3 = 7; P3 = 8; T4 = 9; P4 = 10; T5 = 11; P5 = 12; T6 = 13; P6 = 14
    M_AIR = 15; M_GAS = 16; M_F = 17; FAR = 18
    PR_C = 19; BETA_C = 20; NC_NORM = 21; ETA_C = 22; PR_T = 23; BETA_T = 24; NT_NORM = 25; ETA_T = 26
    P_C = 27; P_T = 28; P_B = 29; P_PE = 30; P_EL = 31
    Q_TC = 32; Q_T_LOSS = 33; Q_REC = 34; EPS_REC = 35; T_WALL = 36
    TOT_MEAS = 37; STATUS = 38; MATCH_RESIDUAL = 39; Q_INLET = 40; Q_REC_LOSS = 41
    DT2 = 42; DT4 = 43; DT5 = 44; DTW = 45; DOMEGA = 46   # time derivatives, for steady checks
    N_REF_RPM = 47; TOT_REF = 48
    P_EL_INST = 49   # appended (issue 10): P_el of this 10 ms step; Y.P_EL is the power meter's period mean


NY = 50


class S(IntEnum):
    """Status bits of ``Y.STATUS`` (OR-ed over the sample interval)."""

    C_SURGE = 1; C_CHOKE = 2; C_SPEED_LOW = 4; C_SPEED_HIGH = 8
    T_BETA_HIGH = 16; T_BETA_LOW = 32; T_SPEED_LOW = 64; T_SPEED_HIGH = 128
    REC_SECOND_LAW = 256     # paper-form outlet crossed the wall temperature
    MATCH_FAILED = 512
    FUEL_LIMIT = 1024
    IRB_LIMIT = 2048


STATUS_TEXT = {
    S.C_SURGE: "compressor beyond the surge line (beta > 1)",
    S.C_CHOKE: "compressor beyond the choke line (beta < 0)",
    S.C_SPEED_LOW: "compressor corrected speed below the map",
    S.C_SPEED_HIGH: "compressor corrected speed above the map",
    S.T_BETA_HIGH: "turbine pressure ratio above the map",
    S.T_BETA_LOW: "turbine pressure ratio below the map",
    S.T_SPEED_LOW: "turbine corrected speed below the map",
    S.T_SPEED_HIGH: "turbine corrected speed above the map",
    S.REC_SECOND_LAW: "recuperator (paper form) outlet crossed the wall temperature",
    S.MATCH_FAILED: "compressor-turbine matching did not converge",
    S.FUEL_LIMIT: "fuel command at its limit",
    S.IRB_LIMIT: "IRB power at its limit",
}


def describe_status(bits: int) -> list[str]:
    """Human-readable list of the status bits set in ``bits``."""
    return [text for bit, text in STATUS_TEXT.items() if int(bits) & int(bit)]
