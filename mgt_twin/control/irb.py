"""IRB speed controller: the inverter-rectifier board's 100 Hz speed loop (paper Fig. 3).

The IRB turns the speed error into the electrical power it takes from (generating) or
gives to (motoring) the shaft.  The paper keeps the IRB's algorithm confidential; this
is a PI loop on shaft speed with a slew-limited reference, power limits for both modes
and conditional-integration anti-windup.  Sign: P_el > 0 generating.

    ref_k   = ref_{k-1} + clip(N_ref - ref_{k-1}, -ramp dt, +ramp dt)
    e_k     = ref_k - omega_k
    P_ff,k  = J_ff omega_k (ref_k - ref_{k-1}) / dt     (power the rotor needs to follow the ramp)
    P_el,k  = clip(I_k - K_p e_k - P_ff,k, -P_motor,max, P_gen,max),   I_{k+1} = I_k - K_i e_k dt

The inertia feed-forward (Eq. 20 with the IRB's estimate J_ff of the rotor inertia) lets
the speed follow the slew-limited reference without the lag, and so without the
overshoot, a plain PI shows at the end of a ramp.
"""
from __future__ import annotations

from dataclasses import dataclass

from numba import njit

from ..units import RPM_TO_RAD_S  # noqa: F401 - re-exported for the IRB node


@njit(cache=True)
def update(integ: float, ref: float, omega_meas: float, n_ref_rpm: float, kp: float, ki: float,
           ramp: float, p_gen_max: float, p_motor_max: float, dt: float, j_ff: float):
    """One 100 Hz tick: returns (P_el, new integrator, new ramped reference, at_limit)."""
    target = n_ref_rpm * RPM_TO_RAD_S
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


@dataclass
class IRBSpeedController:
    """Stateful wrapper of :func:`update` used by the ROS node and by tests.

    The batch plant kernel calls the same :func:`update`, so both paths share one law.
    """

    kp: float
    ki: float
    ramp_rad_s2: float
    p_gen_max: float
    p_motor_max: float
    dt: float
    j_ff: float = 0.0
    integ: float = 0.0
    ref: float = 0.0
    limited: bool = False

    @classmethod
    def from_config(cls, cfg) -> "IRBSpeedController":
        return cls(kp=cfg["irb.kp_w_per_rad_s"], ki=cfg["irb.ki_w_per_rad"],
                   ramp_rad_s2=cfg["irb.ramp_rpm_per_s"] * RPM_TO_RAD_S,
                   p_gen_max=cfg["irb.p_generate_max_w"], p_motor_max=cfg["irb.p_motor_max_w"],
                   dt=1.0 / cfg["irb.rate_hz"], j_ff=cfg["irb.inertia_estimate_kg_m2"])

    def reset(self, omega: float, p_el: float) -> None:
        """Bumpless start at speed ``omega`` (rad/s) delivering ``p_el`` (W)."""
        self.ref, self.integ = omega, p_el

    def step(self, omega_meas: float, n_ref_rpm: float) -> float:
        p_el, self.integ, self.ref, self.limited = update(
            self.integ, self.ref, omega_meas, n_ref_rpm, self.kp, self.ki, self.ramp_rad_s2,
            self.p_gen_max, self.p_motor_max, self.dt, self.j_ff)
        return p_el
