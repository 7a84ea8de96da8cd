"""The plant node's safe actions when a command input is lost (plain Python, no rclpy).

Two controllers feed the plant: the IRB (generator power, every 10 ms step) and the fuel
(TOT) controller (fuel flow, every 10 Hz sample).  When one of them falls silent -- the
node died, or the sensor node died and the fuel controller has no TOT to act on -- the
plant node stands in for it the way the engine's own hardware would:

* :class:`FuelLoss` -- no fuel command: **hold** the last command for ``hold_s``
  (a short sensor or network drop must not upset the engine), then **ramp** the fuel
  flow down at ``ramp_kg_s2`` to ``fuel_min`` and stay there.  The combustor stays lit
  and the IRB keeps holding the speed, drawing on the stored heat, so the TIT and TOT
  fall slowly instead of rising with nobody watching them (fuel is the only input that
  can overheat the turbine; Eq. 19 heat release).  The first fuel command after the
  loss ends it.
* :class:`SpeedHold` -- no generator-power command: the plant's **stand-in speed
  governor** holds the shaft at the speed it had when the IRB fell silent.  It is the
  IRB's own law (:class:`mgt_twin.control.irb.IRBSpeedController`, same gains and power
  limits from the engine config), started bumpless from the last applied power.  This
  is what an inverter does when it loses its supervisor ("hold the last set point"):
  a microturbine's generator is its only speed brake (Eq. 20: with the load gone, the
  turbine surplus accelerates the rotor towards overspeed within seconds), so neither
  holding a fixed power (no speed feedback: the shaft drifts as the TOT loop moves the
  fuel) nor dropping the load is safe.  The first IRB command after the loss ends it.

Both are timed in plant steps (simulated time), so they behave the same at wall speed,
under ``/clock`` and in lockstep.

* :class:`OverspeedTrip` -- the engine control unit's last line, independent of both
  loops: shaft speed above ``shaft.overspeed_trip_rpm`` shuts the fuel off and the
  generator runs the rotor down to ``shaft.trip_cooldown_rpm``, latched.
"""
from __future__ import annotations

from ..control.irb import RPM_TO_RAD_S, IRBSpeedController

OK, HOLD, RAMP, MIN = 0, 1, 2, 3
FUEL_STATE = ("ok", "hold", "ramp", "min")


class FuelLoss:
    """Fuel-command staleness and the hold-then-ramp safe action.

    ``heard(k)`` marks a command's arrival at step k, ``apply(value)`` applies it (and
    ends a loss), ``step(k)`` is called before every plant step and returns True when
    the state changed; ``m_f`` is the fuel flow to apply at that step.
    """

    def __init__(self, dt: float, timeout_s: float, hold_s: float, ramp_kg_s2: float, fuel_min: float,
                 m_f0: float):
        self.dt, self.timeout_s, self.hold_s, self.ramp, self.fuel_min = dt, timeout_s, hold_s, ramp_kg_s2, fuel_min
        self.m_f = self.m_cmd = float(m_f0)        # applied, last commanded (kg/s)
        self.last_step = 0                         # step at which the last command arrived
        self.state = OK

    @property
    def name(self) -> str:
        return FUEL_STATE[self.state]

    @property
    def lost(self) -> bool:
        return self.state != OK

    def age(self, k: int) -> float:
        """Simulated seconds since the last command arrived."""
        return (k - self.last_step) * self.dt

    def heard(self, k: int) -> None:
        self.last_step = k

    def apply(self, value: float) -> bool:
        """Apply a fuel command; True if it ended a loss."""
        self.m_cmd = self.m_f = float(value)
        was, self.state = self.state, OK
        return was != OK

    def declare_lost(self, k: int) -> None:
        """The command is known to be lost at step k (lockstep timeout, the launcher's
        report): start the safe action now, as if ``timeout_s`` had just run out."""
        self.last_step = min(self.last_step, k - int(self.timeout_s / self.dt) - 1)

    def step(self, k: int) -> bool:
        """Update the safe action for step k; True if the state changed."""
        age = self.age(k)
        state = self.state
        if age > self.timeout_s:
            if age <= self.timeout_s + self.hold_s:
                state = HOLD
                self.m_f = self.m_cmd
            else:
                self.m_f = max(self.fuel_min, min(self.m_f, self.m_cmd) - self.ramp * self.dt)
                state = MIN if self.m_f <= self.fuel_min else RAMP
        changed = state != self.state
        self.state = state
        return changed

    def describe(self) -> str:
        return {HOLD: f"holding {self.m_f:.3e} kg/s",
                RAMP: f"ramping fuel down, {self.m_f:.3e} kg/s",
                MIN: f"fuel at minimum {self.m_f:.3e} kg/s"}.get(self.state, "ok")


class SpeedHold:
    """Generator-power staleness and the stand-in speed governor (IRB loss).

    ``heard(k)`` marks an IRB command's arrival, ``stale(k)`` says whether it is older
    than ``timeout_s``; ``engage(omega, p_el)`` starts the governor bumpless at the
    current speed and power, ``power(omega)`` is its command for one step, ``release()``
    hands the speed loop back (the IRB's next command is applied as usual).
    """

    def __init__(self, ctl: IRBSpeedController, dt: float, timeout_s: float):
        self.ctl, self.dt, self.timeout_s = ctl, dt, timeout_s
        self.last_step = 0
        self.active = False
        self.n_hold_rpm = 0.0

    @classmethod
    def from_config(cls, cfg, dt: float, timeout_s: float) -> "SpeedHold":
        return cls(IRBSpeedController.from_config(cfg), dt, timeout_s)

    def heard(self, k: int) -> None:
        self.last_step = k

    def age(self, k: int) -> float:
        return (k - self.last_step) * self.dt

    def stale(self, k: int) -> bool:
        return self.age(k) > self.timeout_s

    def engage(self, omega: float, p_el: float, target_rpm: float | None = None) -> None:
        """Take over the speed loop at speed ``omega`` (rad/s) delivering ``p_el`` (W); hold
        that speed, or go to ``target_rpm`` at the IRB's slew rate (the overspeed trip)."""
        self.ctl.reset(float(omega), float(p_el))
        self.n_hold_rpm = float(omega) / RPM_TO_RAD_S if target_rpm is None else float(target_rpm)
        self.active = True

    def power(self, omega: float) -> float:
        """Generator power (W) of the stand-in governor for one step at speed ``omega``."""
        return self.ctl.step(float(omega), self.n_hold_rpm)

    def release(self) -> bool:
        """The IRB is back; True if the governor was active."""
        was, self.active = self.active, False
        return was

    def describe(self, p_el: float) -> str:
        return f"the plant holds the speed at {self.n_hold_rpm:.0f} rpm itself (stand-in governor), {p_el:.0f} W"


class OverspeedTrip:
    """The overspeed trip: shaft speed above the limit shuts the fuel off and sends the
    rotor to its cool-down speed, latched.

    The generator is the rotor's only brake (Eq. 20).  When the speed loop fails -- a
    controller acting on stale samples, a set point above what the engine may run, a
    turbine surplus larger than the IRB's generating limit -- the rotor accelerates
    without bound: a twin without a trip can run to 630 krpm in a fault test, far outside
    its maps, where a real rotor bursts.  Every gas turbine's control unit therefore acts
    above a fixed speed, whatever the loops do; the plant node does the same, so a control
    fault ends in a loud, safe state (ERROR, no fuel, the rotor run down) instead of
    numbers nobody can trust.  Fuel alone is not enough: unfuelled and unloaded, the heat
    stored in the recuperator and casings drives the rotor on through the limit (seen:
    124 krpm against a 115 krpm limit with the speed loop still chasing its set point).
    So, like a microturbine's own shutdown, the generator takes the rotor from the speed
    loop, brakes it down at the IRB's slew rate and holds it at ``cooldown_rpm``
    (motoring as needed) while the hot section cools: the plant's stand-in governor
    (:class:`SpeedHold`) with that set point.  Latched like a real trip: only a restarted
    run clears it.  The batch kernel has no trip: its controllers run in the same process
    as the plant and cannot go stale.
    """

    def __init__(self, limit_rpm: float, cooldown_rpm: float):
        self.limit_rpm, self.cooldown_rpm = float(limit_rpm), float(cooldown_rpm)
        self.limit = self.limit_rpm * RPM_TO_RAD_S
        self.active = False
        self.rpm_at_trip = 0.0
        self.step_at_trip = -1

    @classmethod
    def from_config(cls, cfg) -> "OverspeedTrip":
        return cls(cfg["shaft.overspeed_trip_rpm"], cfg["shaft.trip_cooldown_rpm"])

    def check(self, omega: float, k: int) -> bool:
        """Speed ``omega`` (rad/s) at step k; True if the trip fires now."""
        if self.active or not omega > self.limit:
            return False
        self.active = True
        self.rpm_at_trip = float(omega) / RPM_TO_RAD_S
        self.step_at_trip = int(k)
        return True

    def fuel(self, m_f: float) -> float:
        """The fuel flow to apply (kg/s): none once tripped."""
        return 0.0 if self.active else m_f

    def describe(self, dt: float) -> str:
        return (f"overspeed trip at {self.step_at_trip * dt:.2f} s: {self.rpm_at_trip:.0f} rpm above the "
                f"{self.limit_rpm:.0f} rpm limit; fuel shut off, the generator runs the rotor down to "
                f"{self.cooldown_rpm:.0f} rpm (latched until the run restarts)")
