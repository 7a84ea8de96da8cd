"""IRB speed controller: the inverter-rectifier board's 100 Hz speed loop (paper Fig. 3).

The IRB turns the speed error into the electrical power it takes from (generating) or
gives to (motoring) the shaft.  The paper keeps the IRB's algorithm confidential; this
is a PI loop on shaft speed with a shaped, slew-limited reference, power limits for both
modes and conditional-integration anti-windup.  Sign: P_el > 0 generating.

    s_k     = shaped N_ref (below)
    ref_k   = ref_{k-1} + clip(s_k - ref_{k-1}, -ramp dt, +ramp dt)
    e_k     = ref_k - omega_k
    P_ff,k  = J_ff omega_k (ref_k - ref_{k-1}) / dt     (power the rotor needs to follow the ramp)
    P_el,k  = clip(I_k - K_p e_k - P_ff,k, -P_motor,max, P_gen,max),   I_{k+1} = I_k - K_i e_k dt

The inertia feed-forward (Eq. 20 with the IRB's estimate J_ff of the rotor inertia) lets
the speed follow the slew-limited reference without the lag, and so without the
overshoot, a plain PI shows at the end of a ramp.

Why the reference is shaped first.  N_ref reaches the 100 Hz loop as a 10 Hz staircase
(one value per sample period T_s).  Slew-limited alone, each stair is crossed in one or
two 10 ms ticks: the feed-forward then sees a one-tick acceleration of a whole stair and
the proportional term a stair-sized error -- a power kick of 0.3-1 kW at every sample
during the hot-start ramp, exactly on the tick the 10 Hz record samples (an energy audit
of the record shows it: recorded P_el 0.6-1.2 kW below the true mean).  The shaper ramps from
where it is to each new sample over one sample period, i.e. at the rate the last two
samples imply, so a staircase becomes the continuous ramp it samples (constant dref,
constant feed-forward, no kicks) at the cost of one sample period (0.1 s) of delay.  It
needs no future sample, so the live IRB node and the batch kernel run the same law, and
its memory (last sample, shaped value, rate) is plain state: kernel columns X.NREF_* or
the attributes of :class:`IRBSpeedController`.  A step larger than the slew limit allows
is still shaped by the slew limiter.
"""
from __future__ import annotations

from ..thermo.jit import core_jit
from ..units import RPM_TO_RAD_S  # noqa: F401 - re-exported for the IRB node


@core_jit
def shape_reference(started: bool, sample: float, shaped: float, rate: float, ref: float, n_ref_rpm: float,
                    period: float, dt: float):
    """One 100 Hz tick of the reference shaper: returns (sample, shaped, rate) in rad/s.

    ``started`` False (a fresh start or a bumpless restart) starts the shaper at the
    slew-limited reference ``ref``.  A new N_ref value (``n_ref_rpm`` differing from the
    last sample seen) starts a ramp from the shaped value to it over ``period`` (the N_ref
    sample period); the ramp ends exactly on the sample value.
    """
    target = n_ref_rpm * RPM_TO_RAD_S
    if not started:
        sample, shaped, rate = ref, ref, 0.0
    if target != sample:
        rate = (target - shaped) / max(period, dt)
        sample = target
    shaped = shaped + rate * dt
    if (rate > 0.0 and shaped >= sample) or (rate < 0.0 and shaped <= sample):
        shaped, rate = sample, 0.0
    return sample, shaped, rate


@core_jit
def update(integ: float, ref: float, omega_meas: float, target: float, kp: float, ki: float,
           ramp: float, p_gen_max: float, p_motor_max: float, dt: float, j_ff: float):
    """One 100 Hz tick of the loop on the shaped reference ``target`` (rad/s):
    returns (P_el, new integrator, new slew-limited reference, at_limit)."""
    step = ramp * dt
    d = target - ref
    dref = step if d > step else (-step if d < -step else d)
    ref = ref + dref
    e = ref - omega_meas
    u = integ - kp * e - j_ff * omega_meas * dref / dt
    limited = False
    if u > p_gen_max:
        u = p_gen_max
        limited = True
    elif u < -p_motor_max:
        u = -p_motor_max
        limited = True
    # integrate unless that pushes further into the active limit (anti-windup)
    if not (limited and ((u >= p_gen_max and e < 0.0) or (u <= -p_motor_max and e > 0.0))):
        integ = integ - ki * e * dt
    return u, integ, ref, limited


class IRBSpeedController:
    """Stateful wrapper of :func:`shape_reference` and :func:`update`, for the ROS node and tests.

    The batch plant kernel calls the same two functions, so both paths share one law.
    Assigning :attr:`ref` (a bumpless start at that reference, as the IRB node does from
    the start state) also restarts the shaper there, exactly as a kernel start state
    with ``X.NREF_STARTED`` = 0 does.
    """

    def __init__(self, kp: float, ki: float, ramp_rad_s2: float, p_gen_max: float, p_motor_max: float,
                 dt: float, j_ff: float = 0.0, ref_period: float = 0.0, integ: float = 0.0, ref: float = 0.0):
        self.kp, self.ki, self.ramp_rad_s2 = kp, ki, ramp_rad_s2
        self.p_gen_max, self.p_motor_max, self.dt, self.j_ff = p_gen_max, p_motor_max, dt, j_ff
        self.ref_period = ref_period          # N_ref sample period, s (<= dt: no shaping)
        self.integ = integ
        self.ref = ref
        self.limited = False

    @property
    def ref(self) -> float:
        """The slew-limited speed reference, rad/s."""
        return self._ref

    @ref.setter
    def ref(self, value: float) -> None:
        self._ref = float(value)
        self.started, self.sample, self.shaped, self.rate = False, self._ref, self._ref, 0.0

    @classmethod
    def from_config(cls, cfg) -> "IRBSpeedController":
        return cls(kp=cfg["irb.kp_w_per_rad_s"], ki=cfg["irb.ki_w_per_rad"],
                   ramp_rad_s2=cfg["irb.ramp_rpm_per_s"] * RPM_TO_RAD_S,
                   p_gen_max=cfg["irb.p_generate_max_w"], p_motor_max=cfg["irb.p_motor_max_w"],
                   dt=1.0 / cfg["irb.rate_hz"], j_ff=cfg["irb.inertia_estimate_kg_m2"],
                   ref_period=1.0 / cfg["sensors.sample_rate_hz"])

    def reset(self, omega: float, p_el: float) -> None:
        """Bumpless start at speed ``omega`` (rad/s) delivering ``p_el`` (W)."""
        self.ref, self.integ = omega, p_el

    def step(self, omega_meas: float, n_ref_rpm: float) -> float:
        self.sample, self.shaped, self.rate = shape_reference(
            self.started, self.sample, self.shaped, self.rate, self._ref, n_ref_rpm, self.ref_period, self.dt)
        self.started = True
        p_el, self.integ, self._ref, self.limited = update(
            self.integ, self._ref, omega_meas, self.shaped, self.kp, self.ki, self.ramp_rad_s2,
            self.p_gen_max, self.p_motor_max, self.dt, self.j_ff)
        return p_el
