"""Plant node: :class:`mgt_twin.plant.Plant` on the ROS graph.

Subscribes  control/generator_power (IRB), control/fuel_flow (fuel controller).
Publishes   truth/shaft_speed (JointState ['shaft'], velocity rad/s) every 10 ms step;
            truth/<name> of every contract signal at the 10 Hz sample instants, in the
            contract's type and unit (Temperature degC, variance 0; FluidPressure Pa;
            Float64); /diagnostics (DiagnosticArray, 1 Hz): plant status bits
            (describe_status) -> WARN (map edges, limits) / ERROR (surge, choke, matching
            failed); stale command input -> ERROR.

Time.  One fixed plant step (``simulation.dt_s`` = 10 ms) per tick.  Every stamp is the
plant's simulated time t_k = k dt of the step the value belongs to (integer ns), so
stamps identify steps exactly; the sensor node keeps only sample-instant stamps of the
100 Hz speed topic.

Free-running mode (lockstep false): a timer of period dt on the node clock (wall, or
/clock with use_sim_time) steps with the latest commands (zero-order hold, one step of
transport delay, like a real bench).

Lockstep mode (lockstep true), the order of the batch kernel (mgt_twin.kernel.run):
for step k the plant publishes truth/shaft_speed(t_k) and, at a sample instant, the true
TOT (the state x[T_T_OUT], which *is* the output y[T5] of that step) first; then waits for
the IRB command of step k and, at a sample instant, the fuel command of that sample
(IRB <- speed; sensor -> measured TOT -> fuel controller); then steps and publishes the
other truth signals of t_k.  No timer: the graph runs as fast as it answers.  The
command topics are std_msgs/Float64 (no stamp) in the contract, so commands are matched
to steps by order: reliable QoS with a deep queue, the controllers answer each input
exactly once, and the plant only starts once every loop endpoint is matched.  If the
contract's command type has a header (e.g. JointState), commands are matched by stamp
instead (stale or duplicate ones dropped) -- no node code change needed.
"""
from __future__ import annotations

import collections
import time

import numpy as np

from .common import SHARED, Param, declare, decode, encode, engine_config, initial_state, loop_qos, msg_class, \
    run_node, step_of

NODE_NAME = "plant"
PARAMS = SHARED + (
    Param("t_in_k", 288.15, "compressor inlet temperature boundary condition, K (no scenario)", 200.0, 350.0),
    Param("p_in_pa", 101325.0, "compressor inlet pressure boundary condition, Pa (no scenario)", 5.0e4, 1.2e5),
    Param("p_amb_pa", 101325.0, "exhaust discharge pressure, Pa (no scenario)", 5.0e4, 1.2e5),
    Param("stale_timeout_s", 0.5, "a command older than this (wall s) is stale -> diagnostics ERROR", 0.02, 60.0),
    Param("duration_s", 0.0, "stop stepping after this simulated time, s (0: run forever)", 0.0, 1.0e7),
    Param("wait_subscribers", 1, "lockstep: matched subscribers each truth topic needs before the first step "
                                 "(1 = the sensor node; more when recorders listen)", 0, 100),
)

WARN_BITS = 4 | 8 | 16 | 32 | 64 | 128 | 256 | 1024 | 2048
ERROR_BITS = 1 | 2 | 512


class PlantNode:
    """Factory wrapper so the module imports without rclpy initialised."""

    def __new__(cls, **kwargs):
        return _make()(**kwargs)


def _make():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rclpy.node import Node

    from ..contract import load_contract
    from ..layout import P, U, X, Y, describe_status
    from ..plant import Plant

    class _PlantNode(Node):
        def __init__(self, **kwargs):
            super().__init__(NODE_NAME, **kwargs)
            self.prm = declare(self, PARAMS)
            self.cfg = engine_config(self.prm["engine_config"])
            self.contract = c = load_contract()
            self.start = initial_state(self.cfg, self.prm["scenario"], self.prm["initial_speed_frac"])
            self.plant = Plant(self.cfg, n=1)
            self.plant.x[0] = self.start.x
            self.dt = float(self.plant.p[0, P.DT])
            self.dt_ns = int(round(self.dt * 1e9))
            self.sps = self.plant.steps_per_sample
            self.lockstep = self.prm["lockstep"]
            self.k = 0
            self.p_el = float(self.start.x[X.P_EL])
            self.m_f = float(self.start.x[X.M_F])
            self.finished = False
            self.status_acc = 0
            self.last_status = 0
            now = time.monotonic()
            self.last_cmd = {"generator_power": now, "fuel_command": now}
            self.waiting_since = None
            self.queues = {"generator_power": collections.deque(), "fuel_command": collections.deque()}
            self.stamped = {"generator_power": {}, "fuel_command": {}}
            qos = loop_qos()
            # publishers: the 100 Hz speed topic doubles as truth/shaft_speed at the sample instants
            sp = c.internal["shaft_speed_true"]
            self.speed_topic = sp
            self.speed_pub = self.create_publisher(msg_class(sp.msg_type), sp.topic, qos)
            self.truth = {}
            for name, sig in c.signals.items():
                topic = c.truth_topic(name)
                if topic == sp.topic:
                    continue
                self.truth[name] = (sig, self.create_publisher(msg_class(sig.msg_type), topic, qos))
            self.tot_name = next(n for n, s in c.signals.items() if s.column == Y.T5)
            self.subs = {}
            for key in ("generator_power", "fuel_command"):
                t = c.internal[key]
                self.subs[key] = self.create_subscription(msg_class(t.msg_type), t.topic,
                                                          lambda m, key=key: self._on_cmd(key, m), qos)
            d = c.internal["diagnostics"]
            self.diag_pub = self.create_publisher(DiagnosticArray, d.topic, 10)
            self.create_timer(1.0, self._diagnostics)
            if self.lockstep:
                self._ready_since = None
                self._start_timer = self.create_timer(0.05, self._try_start)
            else:
                self.create_timer(self.dt, self._tick)

        # -- inputs ----------------------------------------------------------------------
        def _boundary(self, k):
            row = self.start.row(k)
            if row is None:
                return self.prm["t_in_k"], self.prm["p_in_pa"], self.prm["p_amb_pa"]
            return float(row[U.T_IN]), float(row[U.P_IN]), float(row[U.P_AMB])

        def _on_cmd(self, key, msg):
            t = self.contract.internal[key]
            value, stamp = decode(msg, t.field)
            self.last_cmd[key] = time.monotonic()
            if not self.lockstep:
                if key == "generator_power":
                    self.p_el = float(value)
                else:
                    self.m_f = float(value)
                return
            if stamp is None:
                self.queues[key].append(float(value))
            else:
                self.stamped[key][step_of(stamp, self.dt)] = float(value)
            self._try_step()

        def _take(self, key, k):
            st = self.stamped[key]
            if st:
                for old in [i for i in st if i < k]:
                    del st[old]
                if k in st:
                    return st.pop(k)
            q = self.queues[key]
            return q.popleft() if q else None

        def _have(self, key, k):
            return (k in self.stamped[key]) or bool(self.queues[key])

        # -- outputs ---------------------------------------------------------------------
        def _publish_head(self, k):
            """Values of step k known before stepping: shaft speed; the true TOT at samples."""
            ns = k * self.dt_ns
            x = self.plant.x[0]
            self.speed_pub.publish(encode(self.speed_topic.msg_type, self.speed_topic.field, x[X.OMEGA], ns))
            if k % self.sps == 0:
                sig, pub = self.truth[self.tot_name]
                pub.publish(encode(sig.msg_type, sig.field, sig.from_si(x[X.T_T_OUT]), ns, variance=0.0))

        def _publish_tail(self, k, y):
            if k % self.sps:
                return
            ns = k * self.dt_ns
            for name, (sig, pub) in self.truth.items():
                if name == self.tot_name:
                    continue
                pub.publish(encode(sig.msg_type, sig.field, sig.from_si(y[sig.column]), ns, variance=0.0))

        def _advance(self, p_el, m_f):
            k = self.k
            t_in, p_in, p_amb = self._boundary(k)
            y = self.plant.step(p_el, m_f, t_in, p_in, p_amb)
            st = int(y[Y.STATUS])
            self.status_acc |= st
            self.last_status = st
            self._publish_tail(k, y)
            self.k = k + 1
            dur = self.prm["duration_s"]
            if dur > 0 and self.k * self.dt > dur + 0.5 * self.dt:
                self.finished = True

        # -- free-running ----------------------------------------------------------------
        def _tick(self):
            if self.finished:
                return
            self._publish_head(self.k)
            self._advance(self.p_el, self.m_f)

        # -- lockstep --------------------------------------------------------------------
        def _try_start(self):
            c = self.contract
            need = self.prm["wait_subscribers"]
            tot_meas = c.signals[self.tot_name].topic
            ready = (self.speed_pub.get_subscription_count() >= need + 1
                     and all(pub.get_subscription_count() >= need for _, pub in self.truth.values())
                     and all(s.get_publisher_count() >= 1 for s in self.subs.values())
                     and self.count_subscribers(tot_meas) >= 1 and self.count_publishers(tot_meas) >= 1)
            if not ready:
                self._ready_since = None
                return
            if self._ready_since is None:          # let discovery settle on the far side too
                self._ready_since = time.monotonic()
                return
            if time.monotonic() - self._ready_since < 0.3:
                return
            self._start_timer.cancel()
            self.get_logger().info("lockstep: loop endpoints matched, starting")
            self._begin()

        def _begin(self):
            if self.finished:
                return
            self.waiting_since = time.monotonic()
            self._publish_head(self.k)

        def _try_step(self):
            if self.waiting_since is None or self.finished:
                return
            k = self.k
            sample = k % self.sps == 0
            if not self._have("generator_power", k) or (sample and not self._have("fuel_command", k)):
                return
            p_el = self._take("generator_power", k)
            m_f = self._take("fuel_command", k) if sample else self.m_f
            self.p_el, self.m_f = p_el, m_f
            self.waiting_since = None
            self._advance(p_el, m_f)
            self._begin()

        # -- diagnostics -----------------------------------------------------------------
        def _diagnostics(self):
            now = time.monotonic()
            bits = self.status_acc
            self.status_acc = 0
            st = DiagnosticStatus(name="mgt_twin/plant", hardware_id="MICRO-10")
            msgs = describe_status(bits)
            level = DiagnosticStatus.OK
            if bits & WARN_BITS:
                level = DiagnosticStatus.WARN
            if bits & ERROR_BITS:
                level = DiagnosticStatus.ERROR
            stale = []
            if not self.finished:
                if self.lockstep:
                    if self.waiting_since is not None and now - self.waiting_since > self.prm["stale_timeout_s"]:
                        stale.append(f"lockstep: no command for step {self.k} for {now - self.waiting_since:.1f} s")
                else:
                    for key, t in self.last_cmd.items():
                        age = now - t
                        if age > self.prm["stale_timeout_s"]:
                            stale.append(f"stale command input {self.contract.internal[key].topic} ({age:.1f} s)")
            if stale:
                level = DiagnosticStatus.ERROR
            st.level = level
            st.message = "; ".join(stale + msgs) or ("finished" if self.finished else "OK")
            st.values = [KeyValue(key="step", value=str(self.k)),
                         KeyValue(key="sim_time_s", value=f"{self.k * self.dt:.3f}"),
                         KeyValue(key="status_bits", value=str(bits)),
                         KeyValue(key="lockstep", value=str(self.lockstep).lower()),
                         KeyValue(key="finished", value=str(self.finished).lower())]
            arr = DiagnosticArray()
            arr.header.stamp = self.get_clock().now().to_msg()
            arr.status = [st]
            self.diag_pub.publish(arr)

    return _PlantNode


def main(argv=None) -> int:
    return run_node(lambda: PlantNode(), NODE_NAME, PARAMS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
