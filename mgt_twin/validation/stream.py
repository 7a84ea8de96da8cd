"""The twin beside a running bench: ``compare``'s bench model, sample by sample.

:class:`StreamingTwin` takes the bench's readings as they arrive (a value of a contract
signal or desk command, with its header stamp when the message has one), puts them on the
10 Hz sample grid, drives the twin exactly as :func:`mgt_twin.validation.compare.compare`
drives it and scores it with compare's own scoring.  It knows nothing of ROS: the shadow
node (:mod:`mgt_twin.ros.shadow`) is a thin adapter around it, so a recorded run and a live
one are one model.

**Same inputs as compare.**  Compare's input table is not causal: the fuel flow is averaged
over a centred 1 s window, the inlet temperature and pressure over 5 s, the TOT noise of a
closed-loop twin is the reading minus its centred 5 s mean, and the initial state needs
the first ``STEADY_CHECK_S`` (10 s) of readings.  So sample k is *final* -- its inputs are
computed and the twin stepped over it -- once the bench is ``LOOKAHEAD_S`` (2.5 s, the half
width of the widest window) past it; the twin runs that far behind the bench and, in
exchange, its inputs and outputs are compare's to the last bit (at the end of the run the
windows shrink as compare's do at the record's end).

**Time base.**  A stamped reading (``sensor_msgs``: header stamp) is sample
``round((stamp - first stamp) / Ts)``.  An unstamped one (``std_msgs/Float64``: fuel and air
flow, electrical power, the open-loop fuel command) is put at the newest stamped sample seen
or one after that topic's previous reading, whichever is later: a bench publishing every
topic once per sample, in any order across topics, puts each at its own sample.  Several
readings in one sample period are averaged (commands: the last one holds), as the bag
reader does.

**What is not silent.**  A reading for a sample already final is *late*: counted, not used
(the twin has stepped past it).  A sample final with an input missing is *held*: counted, its
outputs masked, the input filled as compare fills a masked sample from the readings in so
far -- interpolated when a later reading is in (a gap within the lookahead), else the last
one held; compare of the finished record interpolates across a longer gap, so there the two
differ by what holding does (``test/test_shadow.py`` bounds it over a 4 s fuel gap).  Both are in
:meth:`StreamingTwin.samples`, with the samples received.
"""
from __future__ import annotations

import math

import numpy as np

from ..io.bag import COMMAND_KEYS, REQUIRED_SIGNALS, BenchRecord, hold
from ..io.drive import STEADY_CHECK_S, initial_plant, twin_inputs
from ..model.config import EngineConfig
from ..model.contract import load_contract
from ..model.layout import NY, U
from ..model.sensors import SensorEmulator

LOOKAHEAD_S = 2.5      # s: half the widest centred input window (inlet T and p: 5 s)
CONTEXT_S = 10.0       # s: samples before the first one of a step taken into its input windows
START_S = STEADY_CHECK_S  # s: readings the initial state is made from (compare's steady check)


class _Grow:
    """A float array on the sample grid that grows with the run (NaN where nothing came)."""

    def __init__(self, cols: int = 0) -> None:
        self.cols = cols
        self.a = np.full((1024, cols) if cols else 1024, np.nan)

    def ensure(self, n: int) -> None:
        if n > len(self.a):
            new = np.full((max(n, 2 * len(self.a)),) + self.a.shape[1:], np.nan)
            new[:len(self.a)] = self.a
            self.a = new


class StreamingTwin:
    """Compare's twin, fed one reading at a time (module docstring).

    ``put(name, value_si, stamp_ns)`` a measured signal (SI); ``put_command(key, value,
    stamp_ns)`` a desk command under its :data:`~mgt_twin.io.bag.COMMAND_KEYS` name
    (``n_ref``, ``tot_ref``, ``fuel_mode``, ``fuel_open_loop``; SI: rpm, K, 0/1, kg/s);
    ``advance()`` steps the twin over the samples that became final and returns their
    range; ``finish()`` the rest at the end of the run; ``summary()`` compare's figures.
    """

    def __init__(self, cfg: EngineConfig, *, closed_loop: bool = False, source: str = "live bench",
                 lookahead_s: float = LOOKAHEAD_S, bank=()) -> None:
        self.cfg, self.closed_loop, self.source = cfg, closed_loop, source
        self.con = load_contract()
        fs = float(cfg["sensors.sample_rate_hz"])
        self.fs, self.ts_ns = fs, int(round(1e9 / fs))
        self.lookahead = int(round(lookahead_s * fs))
        self.context = int(round(CONTEXT_S * fs))
        self.start_n = int(round(START_S * fs))
        self.t0_ns: int | None = None
        self._sum = {n: _Grow() for n in self.con.signals}
        self._cnt = {n: _Grow() for n in self.con.signals}
        self._cmd = {k: _Grow() for k in COMMAND_KEYS}
        self._last_unstamped: dict[str, int] = {}
        self._pending: list[tuple[str, str, float]] = []     # unstamped readings before the first stamp
        self.newest = -1            # newest sample with a stamped reading
        self.n = 0                  # samples on the grid so far (any reading)
        self.done = 0               # samples final (twin stepped over them)
        self.received = self.late = self.merged = 0
        self.held_samples = 0
        self.y = _Grow(NY)
        self.plant = None
        self.info: dict = {}
        self.status = 0
        self._lag = SensorEmulator(cfg, noise=False)
        self._lag_state: dict[str, np.ndarray] = {}
        # a bank of models: one more engine per effect, stepped beside the twin from its
        # initial state (a health tracker's sensitivities); only the newest range is kept
        self.bank = list(bank)
        self.bank_y: np.ndarray | None = None          # (len(bank), b - a, NY) of the last advance
        self._bank_lag: dict[str, np.ndarray] = {}

    # --- readings -------------------------------------------------------------------------
    def _index(self, topic: str, stamp_ns: int | None) -> int | None:
        if stamp_ns is not None:
            if self.t0_ns is None:
                self.t0_ns = int(stamp_ns)
            k = self.sample_of(stamp_ns)
            self.newest = max(self.newest, k)
            return k
        if self.t0_ns is None:
            return None
        k = max(self.newest, self._last_unstamped.get(topic, -1) + 1, 0)
        self._last_unstamped[topic] = k
        return k

    def sample_of(self, stamp_ns: int) -> int:
        """The grid sample of a header stamp (the first stamp seen is sample 0)."""
        t0 = self.t0_ns if self.t0_ns is not None else int(stamp_ns)
        return int(math.floor((int(stamp_ns) - t0) / self.ts_ns + 0.5))

    def _accept(self, k: int | None) -> bool:
        if k is None:
            return False
        if k < self.done or k < 0:
            self.late += 1
            return False
        self.n = max(self.n, k + 1)
        return True

    def put(self, name: str, value_si: float, stamp_ns: int | None = None) -> bool:
        """One reading of the measured signal ``name``; False if it came too late to use."""
        self.received += 1
        if stamp_ns is None and self.t0_ns is None:
            self._pending.append(("signal", name, float(value_si)))
            return True
        k = self._index(name, stamp_ns)
        if not self._accept(k):
            return False
        s, c = self._sum[name], self._cnt[name]
        s.ensure(k + 1)
        c.ensure(k + 1)
        if math.isfinite(value_si):
            if np.isnan(c.a[k]):
                s.a[k], c.a[k] = 0.0, 0.0
            elif c.a[k] >= 1:
                self.merged += 1
            s.a[k] += float(value_si)
            c.a[k] += 1.0
        self._flush_pending()
        return True

    def put_command(self, key: str, value: float, stamp_ns: int | None = None) -> bool:
        """One desk command (``n_ref`` rpm, ``tot_ref`` K, ``fuel_mode`` 0/1, ``fuel_open_loop``
        kg/s); the last one in a sample period holds."""
        self.received += 1
        if stamp_ns is None and self.t0_ns is None:
            self._pending.append(("command", key, float(value)))
            return True
        k = self._index("cmd:" + key, stamp_ns)
        if not self._accept(k):
            return False
        g = self._cmd[key]
        g.ensure(k + 1)
        g.a[k] = float(value)
        self._flush_pending()
        return True

    def _flush_pending(self) -> None:
        if self.t0_ns is None or not self._pending:
            return
        pending, self._pending = self._pending, []
        for kind, name, value in pending:
            self.received -= 1          # counted when it came
            (self.put if kind == "signal" else self.put_command)(name, value, None)

    # --- the grid as a record ---------------------------------------------------------------
    def record(self, lo: int = 0, hi: int | None = None) -> BenchRecord:
        """Samples [lo, hi) as a :class:`BenchRecord` (compare's input), commands held."""
        hi = self.n if hi is None else hi
        signals, mask = {}, {}
        for name in self.con.signals:
            self._sum[name].ensure(hi)
            self._cnt[name].ensure(hi)
            c = self._cnt[name].a[lo:hi]
            with np.errstate(invalid="ignore", divide="ignore"):
                v = np.where(c > 0, self._sum[name].a[lo:hi] / c, np.nan)
            signals[name] = v
            mask[name] = np.isfinite(v)
        commands = {}
        for key, rec_key in COMMAND_KEYS.items():
            g = self._cmd[key]
            g.ensure(hi)
            commands[rec_key] = hold(g.a[:hi])[lo:]
        _command_defaults(commands, signals, mask, self.cfg, hi - lo)
        t = (lo + np.arange(hi - lo)) / self.fs
        return BenchRecord(self.source, t, signals, mask, commands,
                           start_ns=int(self.t0_ns or 0) + lo * self.ts_ns,
                           missing=[n for n, m in mask.items() if not m.any()])

    # --- stepping -----------------------------------------------------------------------------
    def ready(self) -> bool:
        """Enough readings for the initial state (the first ``START_S``), and every input the
        twin needs among them."""
        if self.plant is not None:
            return True
        if self.n < self.start_n + self.lookahead:
            return False
        head = self.record(0, self.start_n)
        return all(head.mask[s].any() for s in REQUIRED_SIGNALS)

    def advance(self, final: bool = False) -> tuple[int, int]:
        """Step the twin over every sample that is final now (``final``: all of them, the run
        has ended); the range [a, b) stepped (a == b: none)."""
        if not self.ready() and not (final and self.n > 0):
            return self.done, self.done
        b = self.n if final else self.n - self.lookahead
        if not final and self.lookahead == 0:
            b = self._complete_until(b)
        a = self.done
        if b <= a:
            return a, a
        if self.plant is None:
            head = self.record(0, min(self.n, max(b, self.start_n + self.lookahead)))
            u0, _ = twin_inputs(head, self.cfg, closed_loop=self.closed_loop)
            self.plant, self.info = initial_plant(head, self.cfg, u0)
            if self.bank:
                self.plant = self._with_bank(self.plant)
        lo = max(0, a - self.context)
        rec = self.record(lo, self.n)
        u, ok = twin_inputs(rec, self.cfg, closed_loop=self.closed_loop)
        rows = slice(a - lo, b - lo)
        self.held_samples += int((~ok[rows]).sum())
        r = self.plant.simulate(u[rows], t0=a / self.fs)
        self.status |= int(r.status[0])
        self.y.ensure(b)
        self.y.a[a:b] = r.y[0]
        self.bank_y = r.y[1:] if self.bank else None
        self.done = b
        return a, b

    def _complete_until(self, b: int) -> int:
        """With no lookahead: the newest sample is final once its readings are all in (every
        topic that had one in the sample before has one), so it is stepped as soon as the
        bench has published it; the ones before it are final anyway."""
        return b if self._complete(b - 1) else b - 1     # a period later it is final anyway

    def _complete(self, k: int) -> bool:
        if k <= 0:
            return True
        for name in self.con.signals:
            c = self._cnt[name]
            c.ensure(k + 1)
            if not np.isnan(c.a[k - 1]) and np.isnan(c.a[k]):
                return False
        for key in COMMAND_KEYS:
            g = self._cmd[key]
            g.ensure(k + 1)
            if not np.isnan(g.a[k - 1]) and np.isnan(g.a[k]):
                return False
        return True

    def _with_bank(self, one):
        """The twin ``one`` (row 0, unchanged) and one engine per bank effect beside it, each
        from the same initial state with its effect applied to its parameter row."""
        from ..model.plant import Plant
        pl = Plant(self.cfg, n=1 + len(self.bank))
        pl.x[:] = one.x[0]
        pl.p[:] = one.p[0]
        self._x0, self._p0 = one.x[0].copy(), one.p[0].copy()
        for i, e in enumerate(self.bank):
            e.apply(pl.p[i + 1:i + 2])
        return pl

    def bank_readings(self) -> dict[str, np.ndarray]:
        """The bank's outputs over the last advance, as the instruments read them (lag, no
        noise), SI: ``name`` -> (len(bank), samples); call after every advance."""
        out = {}
        if self.bank_y is None or not self.bank_y.shape[1]:
            return out
        for name, sig in self.con.signals.items():
            out[name], self._bank_lag[name] = self._lag.lag_chunk(name, self.bank_y[:, :, sig.column],
                                                                  self._bank_lag.get(name))
        return out

    def rebank(self, i: int, effect) -> dict[str, np.ndarray]:
        """Put bank row ``i`` at ``effect`` as if it had run so from the start: the row is run
        again over every sample stepped so far (one engine, from the twin's initial state, on
        the same inputs) and goes on from there.  Its readings over [0, done) (SI, lag
        applied, per signal)."""
        from ..model.plant import Plant
        self.bank[i] = effect
        one = Plant(self.cfg, n=1)
        one.x[0], one.p[0] = self._x0, self._p0
        effect.apply(one.p[0:1])
        u, _ = twin_inputs(self.record(0, self.n), self.cfg, closed_loop=self.closed_loop)
        y = one.simulate(u[:self.done]).y[0]
        self.plant.x[1 + i], self.plant.p[1 + i] = one.x[0], one.p[0]
        out = {}
        for name, sig in self.con.signals.items():
            out[name], zf = self._lag.lag_chunk(name, y[:, sig.column])
            if zf is not None and self._bank_lag.get(name) is not None:
                self._bank_lag[name][i] = zf
        return out

    def finish(self) -> tuple[int, int]:
        """The run has ended: the last samples (windows shrinking at the end, as compare's)."""
        return self.advance(final=True)

    def twin_readings(self, a: int, b: int) -> dict[str, np.ndarray]:
        """The twin's outputs over [a, b) as the bench instruments read them (thermocouple
        lag, no noise), SI, per contract signal; call with consecutive ranges."""
        out = {}
        for name, sig in self.con.signals.items():
            x = self.y.a[a:b, sig.column]
            if b <= a:
                out[name] = x.copy()
                continue
            out[name], self._lag_state[name] = self._lag.lag_chunk(name, x, self._lag_state.get(name))
        return out

    # --- results ------------------------------------------------------------------------------
    def samples(self) -> dict:
        return {"received": self.received, "grid": self.n, "stepped": self.done, "late": self.late,
                "held": self.held_samples, "merged": self.merged}

    def summary(self) -> dict:
        """Compare's per-signal figures of the run so far (the twin's outputs as stepped),
        ``overall`` with the samples received, held and late."""
        from .compare import _score_outputs
        from .scoring import json_safe, summarise
        rec = self.record(0, self.done)
        u, in_ok = twin_inputs(rec, self.cfg, closed_loop=self.closed_loop)
        outputs = [(n, s) for n, s in self.con.signals.items()
                   if s.role == "output" or (self.closed_loop and n == "fuel_mass_flow" and u[:, U.FUEL_MODE].any())]
        y = self.y.a[:self.done]
        signals, _ = _score_outputs(outputs, rec, self.cfg, y, in_ok, {}, False, lambda f: None)
        overall = {"bag": self.source, **summarise(signals, rec, in_ok), "stream": self.samples(),
                   "initial_state": json_safe(self.info), "twin_status_bits": int(self.status),
                   "fuel": ("closed loop on cmd/tot_ref where cmd/fuel_closed_loop, measured elsewhere"
                            if self.closed_loop else "measured (open loop)")}
        return {"signals": signals, "overall": overall}


def _command_defaults(commands: dict, signals: dict, mask: dict, cfg: EngineConfig, n: int) -> None:
    """Commands the bench has not sent: those of the bag reader for a bag without them."""
    from ..io.bag import _default_commands
    absent = {k: v for k, v in commands.items() if not np.isfinite(v).any()}
    for k in absent:
        commands.pop(k)
    if "n_ref_rpm" not in commands and not mask["shaft_speed"].any():
        commands["n_ref_rpm"] = np.full(n, cfg["design.speed_rpm"])
    _default_commands(commands, signals, mask, n, cfg)
