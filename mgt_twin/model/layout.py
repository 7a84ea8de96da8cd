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
    # --- states of the effect channels (appended after the wall cells; 0 = neutral) ---
    Q_LAG_INLET = 38     # lagged heat of heat site 0 (intake air), W  (first-order lag, P.FX_HEAT_*_TAU)
    Q_LAG_C_CASING = 39  # lagged heat of site 1 (compressor casing, Eq. 8 node), W
    Q_LAG_COMBUSTOR = 40  # lagged heat of site 2 (combustor liner, Eq. 19 node), W
    Q_LAG_T_CASING = 41  # lagged heat of site 3 (turbine casing, Eq. 11 node), W
    Q_LAG_WALL = 42      # lagged heat of site 4 (recuperator wall, Eq. 16 node), W
    T_RUN = 43           # s of running since the start (not advanced while speed or wall are held): ramps
    M_LEAK = 44          # recuperator cold-to-hot leak flow of the last step, kg/s
    P_PE_LAST = 45       # generator + power-electronics loss of the last step, W
    # --- IRB reference shaper memory (control/irb.shape_reference) ---
    NREF_STARTED = 46    # 0 in a start state: the shaper starts at IRB_REF on the first tick
    NREF_SAMPLE = 47     # last N_ref sample the shaper saw, rad/s
    NREF_SHAPED = 48     # shaped reference (input of the slew limiter), rad/s
    NREF_RATE = 49       # slope of the shaper's current ramp, rad/s^2
    # --- power meter, P_el averaged over each sample period ---
    PEL_SUM = 50         # sum of the per-step P_el over the current sample period, W
    PEL_COUNT = 51       # steps summed so far in the current sample period
    PEL_MEAN = 52        # mean P_el of the last complete sample period, W
    PEL_HAVE = 53        # 1 once PEL_MEAN holds a complete period (0: report the step's P_el)
    # --- matching predictor memory: the start of the next step's Newton on beta ---
    BETA_C1 = 54         # beta matched one step before X.BETA_C
    BETA_C2 = 55         # beta matched two steps before X.BETA_C
    BETA_HIST = 56       # how many of BETA_C1, BETA_C2 hold matched betas (0 in a start state, then 1, 2)
    # --- bounded recuperator's memory of the last step (recuperator.step's ``mem``) ---
    REC_E_C0 = 57        # cold stream's factor E = exp(-UA_cell/(m c_p,mean)) per cell, REC_E_C0 .. +MAX_CELLS-1
    REC_K_C0 = 81        # cold stream's dT/dh = 1/c_p,mean per cell
    REC_E_H0 = 105       # hot stream's factor E per cell
    REC_K_H0 = 129       # hot stream's dT/dh per cell
    REC_A_C = 153        # -UA_cell/m of the cold stream in that step
    REC_A_H = 154        # -UA_cell/m of the hot stream
    REC_HAVE = 155       # 1 once the memory holds a step (0 in a start state: cells start without it)
    # --- isentropic outlets of the last step (core5): where this step's Newton on T(s°) starts ---
    T_IS_C = 156         # compressor's isentropic outlet temperature T_is, K (0 in a start state: none)
    T_IS_T = 157         # turbine's isentropic outlet temperature T_is, K (0: none)


assert X.Q_LAG_INLET == X.T_W0 + MAX_CELLS, "effect states must follow the wall cells"
assert X.REC_K_C0 == X.REC_E_C0 + MAX_CELLS and X.REC_A_C == X.REC_E_C0 + 4 * MAX_CELLS, "recuperator.step's mem"
assert X.REC_HAVE == X.REC_A_C + 2
NX = max(int(m) for m in X) + 1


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
    # --- generic effect channels.  Neutral values: FX_NEUTRAL below, same order ---
    # Heat sites s = 0..4 (HEAT_SITES), HEAT_FIELDS columns each, from FX_HEAT_INLET_Q0:
    #   Q_raw = Q0 + G (T[A] - T[B])   (T selectors: TSEL below), W into the site;
    #   TAU > 0: the site receives Q_raw through a first-order lag (state X.Q_LAG_*);
    #   SRC: the node the heat is taken from (a site index 1..4), 0 = the test cell outside.
    FX_HEAT_INLET_Q0 = 64; FX_HEAT_INLET_G = 65; FX_HEAT_INLET_A = 66; FX_HEAT_INLET_B = 67
    FX_HEAT_INLET_TAU = 68; FX_HEAT_INLET_SRC = 69
    FX_HEAT_C_CASING_Q0 = 70; FX_HEAT_C_CASING_G = 71; FX_HEAT_C_CASING_A = 72; FX_HEAT_C_CASING_B = 73
    FX_HEAT_C_CASING_TAU = 74; FX_HEAT_C_CASING_SRC = 75
    FX_HEAT_COMBUSTOR_Q0 = 76; FX_HEAT_COMBUSTOR_G = 77; FX_HEAT_COMBUSTOR_A = 78; FX_HEAT_COMBUSTOR_B = 79
    FX_HEAT_COMBUSTOR_TAU = 80; FX_HEAT_COMBUSTOR_SRC = 81
    FX_HEAT_T_CASING_Q0 = 82; FX_HEAT_T_CASING_G = 83; FX_HEAT_T_CASING_A = 84; FX_HEAT_T_CASING_B = 85
    FX_HEAT_T_CASING_TAU = 86; FX_HEAT_T_CASING_SRC = 87
    FX_HEAT_WALL_Q0 = 88; FX_HEAT_WALL_G = 89; FX_HEAT_WALL_A = 90; FX_HEAT_WALL_B = 91
    FX_HEAT_WALL_TAU = 92; FX_HEAT_WALL_SRC = 93
    # pressure-loss multipliers per flow path (on top of FX_DP_SCALE)
    FX_DP_CR = 94        # pipe compressor -> recuperator (Eq. 21)
    FX_DP_REC_C = 95     # recuperator cold side (Eq. 17)
    FX_DP_RC = 96        # pipe recuperator -> combustor (Eq. 21)
    FX_DP_CC = 97        # combustor (Eq. 21)
    FX_DP_TR = 98        # pipe turbine -> recuperator (Eq. 21)
    FX_DP_REC_H = 99     # recuperator hot side (Eq. 17)
    FX_DP_EX = 100       # exhaust pipe (Eq. 21)
    FX_DP_INTAKE = 101   # Pa: extra intake loss at (M_REF, T_REF, P_REF), scales as m^2 T / p
    FX_DP_EXHAUST = 102  # Pa: extra exhaust back-pressure at (M_REF, T_REF, P_REF), m^2 T / p
    M_REF = 103          # kg/s: reference flow of the two losses above (config design.exhaust_flow_kg_s)
    FX_LEAK = 104        # kg/s per sqrt(Pa): leak from station 2 (compressor delivery) to station 6
    FX_UA = 105          # multiplier on the recuperator UA (Eqs. 12-16)
    FX_ETA_CC = 106      # multiplier on the combustion efficiency (Eq. 19)
    FX_BEARING = 107     # multiplier on the bearing and windage loss (Eq. 20)
    FX_CAP_C = 108       # multiplier on the compressor-casing heat capacity (Eq. 8)
    FX_CAP_T = 109       # multiplier on the turbine-casing heat capacity (Eq. 11)
    FX_CAP_CC = 110      # multiplier on the combustor heat capacity (Eq. 19)
    FX_CAP_W = 111       # multiplier on the recuperator-wall heat capacity (Eq. 16)
    FX_GEN_TO_INLET = 112  # fraction of the generator + power-electronics loss released into the intake air
    FX_RAMP_CH = 113     # the P column (a multiplier) that ramps over the run; 0 = none
    FX_RAMP_RATE = 114   # relative change of that multiplier per hour of running, 1/h
    FX_RAMP_BASE = 115   # value of that multiplier at the start of the run
    FX_LEAK_NOW = 116    # kernel-written each step: the leak flow the matching uses (X.M_LEAK), kg/s
    # --- per-engine calibration channels: set from the config by parameter_row,
    # so the engines of one ensemble (the calibration's Jacobian) may differ in them although
    # they share one compressor map table.  Neutral values: CAL_NEUTRAL below.
    CAL_PR_SCALE = 117   # multiplier on PR - 1 of the compressor map (Eq. 4); the calibration's pr_design
    CAL_SPEED_PR_C1 = 118; CAL_SPEED_PR_C2 = 119      # PR - 1 x (1 + c1 (n-1) + c2 (n-1)^2), n: map speed
    CAL_SPEED_FLOW_C1 = 120; CAL_SPEED_FLOW_C2 = 121  # corrected flow x (1 + c1 (n-1) + c2 (n-1)^2)
    CAL_SPEED_ETA_C1 = 122; CAL_SPEED_ETA_C2 = 123    # efficiency x (1 + c1 (n-1) + c2 (n-1)^2)
    CAL_UA_FLOW_EXP = 124  # recuperator UA x (m_gas / M_REF)^n (Eqs. 12-16); 0 = constant UA


NP = len(P)

HEAT_SITES = 5       # inlet air, compressor casing, combustor, turbine casing, recuperator wall
HEAT_FIELDS = 6      # Q0, G, A, B, TAU, SRC
HEAT_SITE_NAMES = ("inlet", "c_casing", "combustor", "t_casing", "wall")


class TSEL(IntEnum):
    """Temperature selectors of the heat sites' A and B columns (cycle temperatures)."""

    T_AMB = 0; T1 = 1; T2 = 2; T3 = 3; T4 = 4; T5 = 5; T6 = 6; T_WALL = 7   # T_WALL: mean of the cells


def _heat_neutral() -> dict:
    out = {}
    for s in range(HEAT_SITES):
        for f in range(HEAT_FIELDS):
            out[P(P.FX_HEAT_INLET_Q0 + HEAT_FIELDS * s + f)] = 0.0      # no heat, no lag, from outside
    return out


# The neutral value of every effect channel: the value at which the channel changes nothing
# (multipliers 1, added heats/flows/losses 0).  parameter_row() writes these; a channel
# missing here is caught there (the row starts as NaN), so a new channel cannot default to 0.
FX_NEUTRAL: dict[P, float] = {
    P.FX_ETA_C: 1.0, P.FX_ETA_T: 1.0, P.FX_FLOW_C: 1.0, P.FX_FLOW_T: 1.0,
    P.FX_G_INLET: 0.0, P.FX_Q_C: 0.0, P.FX_G_REC_LOSS: 0.0, P.FX_DP_SCALE: 1.0,
    **_heat_neutral(),
    P.FX_DP_CR: 1.0, P.FX_DP_REC_C: 1.0, P.FX_DP_RC: 1.0, P.FX_DP_CC: 1.0, P.FX_DP_TR: 1.0,
    P.FX_DP_REC_H: 1.0, P.FX_DP_EX: 1.0,
    P.FX_DP_INTAKE: 0.0, P.FX_DP_EXHAUST: 0.0,
    P.FX_LEAK: 0.0,
    P.FX_UA: 1.0, P.FX_ETA_CC: 1.0, P.FX_BEARING: 1.0,
    P.FX_CAP_C: 1.0, P.FX_CAP_T: 1.0, P.FX_CAP_CC: 1.0, P.FX_CAP_W: 1.0,
    P.FX_GEN_TO_INLET: 0.0,
    P.FX_RAMP_CH: 0.0, P.FX_RAMP_RATE: 0.0, P.FX_RAMP_BASE: 1.0,
    P.FX_LEAK_NOW: 0.0,
}
# The neutral value of every calibration channel (the map table as scaled, a constant UA);
# parameter_row writes the config's values (compressor.speed_*, recuperator.ua_flow_exponent).
CAL_NEUTRAL: dict[P, float] = {
    P.CAL_PR_SCALE: 1.0, P.CAL_SPEED_PR_C1: 0.0, P.CAL_SPEED_PR_C2: 0.0, P.CAL_SPEED_FLOW_C1: 0.0,
    P.CAL_SPEED_FLOW_C2: 0.0, P.CAL_SPEED_ETA_C1: 0.0, P.CAL_SPEED_ETA_C2: 0.0, P.CAL_UA_FLOW_EXP: 0.0,
}
# multiplier channels a ramp may act on (FX_RAMP_CH)
RAMPABLE = (P.FX_ETA_C, P.FX_ETA_T, P.FX_FLOW_C, P.FX_FLOW_T, P.FX_UA, P.FX_ETA_CC, P.FX_BEARING,
            P.FX_DP_SCALE, P.FX_DP_CR, P.FX_DP_REC_C, P.FX_DP_RC, P.FX_DP_CC, P.FX_DP_TR, P.FX_DP_REC_H,
            P.FX_DP_EX)


def heat_col(site: int, field: str) -> int:
    """P column of a heat site's field ("Q0", "G", "A", "B", "TAU", "SRC")."""
    return int(P.FX_HEAT_INLET_Q0) + HEAT_FIELDS * site + ("Q0", "G", "A", "B", "TAU", "SRC").index(field)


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
    # effect channels
    Q_HX_INLET = 49; Q_HX_C_CASING = 50; Q_HX_COMBUSTOR = 51; Q_HX_T_CASING = 52; Q_HX_WALL = 53  # W per heat site
    Q_FX_ENV = 54        # net heat the heat sites take in from the test cell, W (energy balance)
    Q_GEN_INLET = 55     # generator + power-electronics loss released into the intake air, W
    M_LEAK = 56          # recuperator cold-to-hot leak, kg/s
    DP_INTAKE = 57       # extra intake loss, Pa
    DP_EXHAUST = 58      # extra exhaust back-pressure, Pa
    P_EL_INST = 59   # P_el of this 10 ms step; Y.P_EL is the power meter's period mean


NY = len(Y)


class S(IntEnum):
    """Status bits of ``Y.STATUS`` (OR-ed over the sample interval)."""

    C_SURGE = 1; C_CHOKE = 2; C_SPEED_LOW = 4; C_SPEED_HIGH = 8
    T_BETA_HIGH = 16; T_BETA_LOW = 32; T_SPEED_LOW = 64; T_SPEED_HIGH = 128
    REC_SECOND_LAW = 256     # paper-form outlet crossed the wall temperature
    MATCH_FAILED = 512
    FUEL_LIMIT = 1024
    IRB_LIMIT = 2048
    NONFINITE = 4096         # a state turned NaN or infinite (inputs or parameters outside the model)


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
    S.NONFINITE: "a plant state turned NaN or infinite: inputs or parameters outside the model's domain",
}


def describe_status(bits: int) -> list[str]:
    """Human-readable list of the status bits set in ``bits``."""
    return [text for bit, text in STATUS_TEXT.items() if int(bits) & int(bit)]
