"""The plant node's state machines without rclpy: the fuel-loss and IRB-loss safe actions
(mgt_twin.ros.safe_action) and the lockstep pairing of commands with steps
(mgt_twin.ros.lockstep).  Times are plant steps of the shipped config's dt."""
from __future__ import annotations

import math
import subprocess
import sys

import pytest

from mgt_twin.ros.lockstep import LATEST, LOST, PAIRED, CommandChannel
from mgt_twin.ros.safe_action import HOLD, MIN, OK, RAMP, FuelLoss, SpeedHold


@pytest.fixture
def dt(cfg):
    return cfg["simulation.dt_s"]


def test_safe_action_modules_import_without_rclpy():
    """They are plain Python: importable with rclpy blocked."""
    code = ("import sys; sys.modules['rclpy'] = None\n"
            "import mgt_twin.ros.safe_action, mgt_twin.ros.lockstep\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_fuel_hold_then_ramp_then_min(dt):
    timeout, hold, ramp, fmin, m0 = 0.4, 1.0, 1.0e-4, 2.0e-5, 4.0e-4
    f = FuelLoss(dt, timeout, hold, ramp, fmin, m0)
    states, flows = [], []
    n = int(round((timeout + hold + m0 / ramp + 1.0) / dt))
    for k in range(n):
        f.step(k)
        states.append(f.state)
        flows.append(f.m_f)
    t = [k * dt for k in range(n)]
    first_hold = t[states.index(HOLD)]
    first_ramp = t[states.index(RAMP)]
    first_min = t[states.index(MIN)]
    # ERROR (hold) as soon as the command is older than the timeout, one step late at most
    assert timeout < first_hold <= timeout + 1.5 * dt
    assert all(flows[i] == m0 for i in range(states.index(RAMP)))            # held exactly
    assert first_ramp - first_hold == pytest.approx(hold, abs=1.5 * dt)
    # the ramp runs at the stated rate down to the minimum and stays there
    i = states.index(RAMP)
    assert (flows[i] - flows[i + 10]) / (10 * dt) == pytest.approx(ramp, rel=1e-9)
    assert first_min - first_ramp == pytest.approx((m0 - fmin) / ramp, abs=2 * dt)
    assert flows[-1] == fmin and states[-1] == MIN


def test_fuel_command_ends_the_loss_and_declare_lost_starts_it(dt):
    f = FuelLoss(dt, 0.4, 1.0, 1.0e-4, 0.0, 4.0e-4)
    for k in range(100):
        f.step(k)
    assert f.lost and f.state == HOLD
    f.heard(100)
    assert f.apply(3.0e-4) is True and f.state == OK and f.m_f == 3.0e-4
    assert f.step(101) is False and f.state == OK
    f.declare_lost(150)                     # lockstep timeout / the launcher's report
    assert f.step(150) is True and f.state == HOLD and f.m_f == 3.0e-4
    assert f.apply(3.5e-4) is True and not f.lost


def test_speed_hold_holds_the_speed_bumpless(cfg, dt):
    """The stand-in governor starts at the last power (no bump) and pulls a disturbed
    speed back towards the speed it took over at (a rotor model of Eq. 20 with an
    unbalanced turbine surplus)."""
    h = SpeedHold.from_config(cfg, dt, 0.25)
    omega0 = 0.8 * cfg["design.speed_rpm"] * 2 * math.pi / 60
    p0 = 4000.0
    assert not h.stale(25) and h.stale(26)
    h.engage(omega0, p0)
    assert h.active
    assert h.power(omega0) == pytest.approx(p0, rel=1e-12)                 # bumpless
    j = cfg["shaft.inertia_kg_m2"]
    surplus = p0 + 1500.0                   # the turbine now delivers 1.5 kW more than before
    omega = omega0
    for _ in range(int(20.0 / dt)):
        p = h.power(omega)
        omega += (surplus - p) / (j * omega) * dt
    assert abs(omega - omega0) < 0.002 * omega0, (omega, omega0)
    assert h.power(omega) == pytest.approx(surplus, rel=0.01)
    assert h.release() is True and not h.active and h.release() is False


def test_channel_paired_by_order_and_by_stamp():
    ch = CommandChannel(every=10)
    assert ch.ready(3) and not ch.ready(0)              # only due steps wait
    assert ch.put(1.0) is False and ch.ready(0)
    assert ch.take(0) == 1.0 and not ch.ready(10)
    ch.put(2.0, step=20)
    ch.put(3.0, step=10)
    assert ch.take(10) == 3.0 and ch.take(20) == 2.0


def test_channel_lost_then_latest_then_lost_again():
    ch = CommandChannel(every=1)
    ch.put(1.0)
    assert ch.lose() is True and ch.mode == LOST and ch.lose() is False
    assert ch.ready(5) and ch.take(5) is None                # nothing awaited
    assert ch.put(2.0) is True and ch.mode == LATEST         # applied as it arrives
    assert ch.ready(6)                                       # it arrived since the last due step
    ch.take(6)
    assert not ch.ready(7)                                   # waits for a fresh one
    ch.put(2.5)
    assert ch.ready(7)
    ch.take(7)
    assert ch.lose() is True and ch.ready(8)                 # timed out again
    ch.reset()
    assert ch.mode == PAIRED and not ch.ready(0)


def test_stamped_channel_back_after_a_loss_waits_for_the_current_step():
    """A stamped sender back after a loss (an IRB working off its backlog): the first
    answer of any step ends the stepping on; answers to old steps never act and are
    counted; the answer to the step the plant is at is taken."""
    ch = CommandChannel(every=1)
    ch.put(1.0, step=0)
    assert ch.take(0) == 1.0
    assert ch.lose() and ch.ready(500)                      # lost: the plant steps on
    assert ch.put(7.0, step=120) is False                   # an answer to an old sample
    assert ch.mode == PAIRED and not ch.ready(500)          # ... stops the stepping on
    ch.put(8.0, step=121)
    assert not ch.ready(500) and ch.take(500) is None and ch.dropped == 2
    ch.put(9.0, step=500)
    assert ch.ready(500) and ch.take(500) == 9.0 and ch.dropped == 2
    ch.put(9.5, step=499)                                    # late, older than the step taken
    ch.put(10.0, step=501)
    assert ch.take(501) == 10.0 and ch.dropped == 3



def test_overspeed_trip_shuts_the_fuel_off_runs_the_rotor_down_and_latches(cfg, dt):
    """The batch plant run away (twice the fuel against a fixed 8 kW load) with the trip
    between it and its commands, as the plant node wires it: it fires on the first step
    above the limit, the fuel is off from then on, the stand-in governor takes the rotor
    down to the cool-down speed and holds it there; only a new run clears it."""
    from mgt_twin.model.layout import X
    from mgt_twin.model.plant import Plant
    from mgt_twin.model.start import initial_state
    from mgt_twin.ros.safe_action import OverspeedTrip
    start = initial_state(cfg, "", 0.95)
    plant = Plant(cfg, n=1)
    plant.x[0] = start.x
    trip = OverspeedTrip.from_config(cfg)
    hold = SpeedHold.from_config(cfg, dt, 0.25)
    limit = cfg["shaft.overspeed_trip_rpm"] * 2 * math.pi / 60
    cool = cfg["shaft.trip_cooldown_rpm"] * 2 * math.pi / 60
    m_f, p_el = 2.0 * float(start.x[X.M_F]), 8000.0
    speeds, fuels = [], []
    for k in range(int(40.0 / dt)):
        omega = float(plant.x[0, X.OMEGA])
        fired = trip.check(omega, k)
        assert fired == (k == trip.step_at_trip)
        if fired:
            hold.engage(omega, p_el, trip.cooldown_rpm)
        if hold.active:
            p_el = hold.power(omega)
        fuels.append(trip.fuel(m_f))
        plant.step(p_el, fuels[-1], cfg["ambient.t_k"], cfg["ambient.p_pa"], cfg["ambient.p_pa"])
        speeds.append(omega)
    k_trip = trip.step_at_trip
    assert trip.active and k_trip > 0
    assert speeds[k_trip] > limit >= speeds[k_trip - 1]
    assert all(f == m_f for f in fuels[:k_trip]) and all(f == 0.0 for f in fuels[k_trip:])
    assert max(speeds) < 1.05 * limit, max(speeds) / limit
    # down at the slew rate, then held at the cool-down speed
    ramp_s = (limit - cool) / (cfg["irb.ramp_rpm_per_s"] * 2 * math.pi / 60)
    settled = speeds[k_trip + int((ramp_s + 5.0) / dt):]
    assert settled and all(abs(w - cool) < 0.02 * cool for w in settled), (min(settled), max(settled), cool)
    assert not trip.check(0.5 * limit, len(speeds)) and trip.active and trip.fuel(m_f) == 0.0   # latched
    assert "overspeed trip" in trip.describe(dt) and f"{cfg['shaft.overspeed_trip_rpm']:.0f} rpm" in trip.describe(dt)
