"""Process runtime of a node or tool: executors, the spin loop and ``main()``.

:func:`run_node` starts rclpy, checks the parameter files first (a user error is one
line and exit code 2), builds the node and spins it until SIGINT/SIGTERM.
:class:`LocalNode` is the small rclpy node a tool process (replay driver, bench probe,
test recorder) uses to take part in a graph.
"""
from __future__ import annotations

import gc
import os
import sys
from typing import Sequence

from ..errors import ConfigError, MgtTwinError
from .domain import localhost_environ
from .params import Param, check_params_file, node_namespace, params_files

EXECUTOR_ENV = "MGT_TWIN_EXECUTOR"


def make_executor(context=None, kind: str | None = None):
    """The executor the nodes spin in: rclpy's ``EventsExecutor`` when this rclpy has it.

    The EventsExecutor (``rclpy.experimental``, C++ event queue) dispatches a message
    without rebuilding a wait set, which is what bounds the lockstep speed.
    ``kind`` (or the environment variable ``MGT_TWIN_EXECUTOR``) = ``single`` forces
    the classic ``SingleThreadedExecutor``.
    """
    kind = kind or os.environ.get(EXECUTOR_ENV, "events")
    if kind == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            kind = "single"
        else:
            return EventsExecutor(context=context)
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor(context=context)


class LocalNode:
    """A plain rclpy node in a context of its own, on ``domain_id`` with localhost
    discovery, and the executor spinning it: what a tool process (replay driver, bench
    probe, test recorder) needs to take part in a graph.  ``close()`` ends both."""

    def __init__(self, name: str, domain_id: int):
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node
        localhost_environ(os.environ)                              # before the context starts
        self._rclpy = rclpy
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain_id)
        self.node = Node(name, context=self.ctx)
        self.ex = make_executor(context=self.ctx)
        self.ex.add_node(self.node)

    def close(self) -> None:
        try:
            self.node.destroy_node()
        finally:
            self._rclpy.shutdown(context=self.ctx)


def spin(ex, node=None, stop: list | None = None) -> None:
    """Spin until shutdown, ``node.done`` or a signal recorded in ``stop``.

    A loop of short ``spin_once`` calls: the EventsExecutor's own ``spin()`` of this rclpy
    never returns and fires no timer here, and the loop lets a SIGINT / SIGTERM handler
    (run between two calls) end the node cleanly between callbacks.
    """
    import rclpy
    ctx = getattr(ex, "context", None)
    while (rclpy.ok(context=ctx) if ctx is not None else rclpy.ok()) and not stop:
        ex.spin_once(timeout_sec=0.1)
        if node is not None and getattr(node, "done", False):
            break


def run_node(factory, node_name: str, specs: Sequence[Param], argv: Sequence[str] | None = None) -> int:
    """Start rclpy, build the node, spin until SIGINT/SIGTERM; user errors -> one line, exit 2."""
    argv = list(sys.argv if argv is None else argv)
    localhost_environ(os.environ, force_range=False)
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    node = None
    stop: list = []
    # our own SIGINT/SIGTERM handler instead of rclpy's: rclpy's shuts the context down at
    # once, under a running callback (whose next publish then fails); ours stops the spin
    # loop between callbacks and the node is destroyed cleanly
    old = {s: signal.signal(s, lambda signum, _f: stop.append(signum)) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        from ..model.contract import load_contract
        ns = node_namespace(argv, load_contract().namespace)
        for f in params_files(argv):
            check_params_file(f, node_name, specs, ns)
        try:
            rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # noqa: BLE001 - rcl's parser errors are one RCLError
            files = params_files(argv)
            raise ConfigError(files[0] if files else "--ros-args", "(arguments)",
                              "valid ROS arguments / parameter file", str(exc).split("\n")[0]) from None
        import mgt_twin.effects  # noqa: F401 - engine configs may name effects (read through the library)
        node = factory()
        # everything built so far (numba, numpy, rclpy, maps) lives for the whole run: keep it out
        # of the cyclic collector, so a full collection cannot pause a 10 ms tick for milliseconds
        gc.collect()
        gc.freeze()
        ex = make_executor()
        ex.add_node(node)
        spin(ex, node, stop)
    except MgtTwinError as exc:
        print(f"error: {exc}", file=sys.stderr, flush=True)
        return exc.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        if rclpy.ok():
            rclpy.shutdown()
        for s, h in old.items():
            signal.signal(s, h)
    return 0
