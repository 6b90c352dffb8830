"""The executor loop and ``main()`` of every executable: one or several nodes in one process.

``run_nodes`` : ``--help`` prints every parameter of the process's nodes (from their
specs) and exits; otherwise init, build the nodes, refuse undeclared ``-p`` names, tune
the process, spin, clean shutdown; errors as one clear line (exit 2), a bug as a
traceback (exit 1). SIGTERM ends the spin like Ctrl-C.
"""
from __future__ import annotations

import sys
import time
import traceback
from typing import Callable, Optional, Sequence

import rclpy
from rclpy.node import Node

from rabbit_description.errors import RabbitError
from rabbit_runtime.params import check_overrides
from rabbit_runtime.process import tune_process
from rabbit_runtime.settings import NodeSpec, describe_spec


# What rcl says when the context was shut down under a call (a publish: "context is invalid"; the
# SingleThreadedExecutor building its next wait set: "the given context is not valid"). Only after a
# shutdown (rclpy.ok() false) do they mean a clean end.
SHUTDOWN_MESSAGES = ("context is invalid", "context is not valid")


def spin_nodes(nodes: Sequence[Node], *, context=None, executor_kind: str = "single") -> None:
    """Spin nodes until shutdown with the executor and spin pattern measured best (docs/PERFORMANCE.md,
    "What was changed for the hot path, and what each change measured", item 9).

    ``events``: rclpy's EventsExecutor driven by a spin_once loop (its spin() hung in
    these wheels: the same item); ``single``: SingleThreadedExecutor.spin(). A node
    with a true ``drives_executor`` attribute (the real-time sim bridge) runs its own loop
    instead: ``node.drive(executor, context)`` until shutdown, the others' callbacks included.
    """
    if executor_kind == "events":
        from rclpy.experimental import EventsExecutor
        executor = EventsExecutor(context=context)
    else:
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
    for n in nodes:
        executor.add_node(n)
    try:
        ctx = context or rclpy.get_default_context()
        driver = next((n for n in nodes if getattr(n, "drives_executor", False)), None)
        if driver is not None:
            driver.drive(executor, ctx)
        elif executor_kind == "events":
            while ctx.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            executor.spin()
    finally:
        executor.shutdown(timeout_sec=1.0)


def serve_until(executor, deadline: float, margin_s: float, clock=time.monotonic, *, poll_from: float = 0.0,
                poll_until: float = 0.0, answered: Callable[[], bool] = lambda: True) -> None:
    """Run ``executor``'s callbacks until ``deadline`` (on ``clock`` [s]): blocking waits up to
    ``margin_s`` before it, then non-blocking polls. From ``poll_from`` to ``poll_until``, while
    ``answered()`` is false, it polls too (the bridge waiting for the command of its sample: a poll
    takes it as it comes, a blocking wait costs a wake-up; before the window it blocks, as an answer
    does not come that early). The real-time bridge's wait for its next tick, and the real-time
    floor's (graph/floor.py), so the floor measures the bridge's pattern."""
    while True:
        now = clock()
        remaining = deadline - now
        if remaining <= 0.0:
            return
        to_margin = remaining - margin_s if remaining > margin_s else 0.0
        if now < poll_until and not answered():
            if now >= poll_from:
                executor.spin_once(timeout_sec=0.0)
            else:   # block until the window opens (or the margin, if that is first)
                executor.spin_once(timeout_sec=min(poll_from - now, to_margin))
            continue
        executor.spin_once(timeout_sec=to_margin)


def share_time_source(nodes: Sequence[Node]) -> int:
    """Composed nodes on sim time: one /clock subscription drives every node's clock.

    rclpy gives each node its own TimeSource, hence its own /clock subscription: four
    composed nodes deserialise every /clock message four times (667 Hz in lockstep). Here
    the first node's TimeSource drives the others' clocks and theirs drop their
    subscriptions; every node's clock reads exactly what it read before. Only nodes whose
    use_sim_time equals the first node's are joined. Returns how many subscriptions were saved.
    """
    if len(nodes) < 2:
        return 0
    first = nodes[0]
    shared = getattr(first, "_time_source", None)
    sim = first.get_parameter("use_sim_time").value
    saved = 0
    for n in nodes[1:]:
        own = getattr(n, "_time_source", None)
        if shared is None or own is None or n.get_parameter("use_sim_time").value != sim or not sim:
            continue
        own.detach_node()            # its /clock subscription goes
        shared.attach_clock(n.get_clock())
        saved += 1
    return saved


def tune_node(node) -> None:
    """Apply a RabbitNode's ``cpu_affinity`` and ``realtime_priority`` (NodeCommonConfig) to its process,
    and log what the OS granted. Every executable whose spec declares them calls it once it is built
    (run_nodes does; a node with its own loop, such as the recorder, calls it itself)."""
    common = node.common
    outcome = tune_process(cpu_affinity=tuple(common.cpu_affinity or ()), realtime_priority=common.realtime_priority)
    node.get_logger().info("process: " + "; ".join(f"{k} {v}" for k, v in outcome.items()))


def wants_help(argv: Sequence[str]) -> bool:
    """``--help`` / ``-h`` before ``--ros-args`` (ros2 run passes everything after the executable)."""
    args = list(argv[1:])
    if "--ros-args" in args:
        args = args[:args.index("--ros-args")]
    return "--help" in args or "-h" in args


def run_nodes(factory: Callable[[], Sequence[Node]], args: Optional[Sequence[str]] = None, *,
              name: str = "rabbit", specs: Sequence[NodeSpec] = ()) -> int:
    """``main()`` of an executable holding one or several nodes (composed: one process, one executor)."""
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    argv = list(sys.argv if args is None else args)
    if specs and wants_help(argv):
        print("\n\n".join(describe_spec(s) for s in specs))
        return 0
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.ALL)
    nodes: Sequence[Node] = []
    try:
        nodes = factory()
        check_overrides(nodes)
        lean = [n for n in nodes if getattr(n, "lean_clock", False)]
        if lean:   # sim time from the samples' stamps: no /clock subscription per cycle (lean.SampleClock)
            from rabbit_runtime.lean import follow_samples
            follow_samples(lean, lean[0].cycles.period_ns)
        executor_kind = "single"
        if nodes and hasattr(nodes[0], "common"):
            executor_kind = nodes[0].common.executor
            tune_node(nodes[0])
        spin_nodes(nodes, executor_kind=executor_kind)
        return 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    except RabbitError as exc:
        print(f"[{nodes[0].get_name() if len(nodes) == 1 else name}] error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - a bug: show it, exit non-zero
        if not rclpy.ok() and any(m in str(exc) for m in SHUTDOWN_MESSAGES):
            return 0  # cut short by the shutdown itself (SIGTERM mid-publish, or between two waits)
        traceback.print_exc()
        return 1
    finally:
        for node in nodes:
            write = getattr(node, "write_publication_counts", None)
            if write is not None:
                try:
                    write()
                except OSError as exc:
                    print(f"[{node.get_name()}] could not write its publication counts: {exc}", file=sys.stderr)
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        rclpy.try_shutdown()


def run_node(factory: Callable[..., Node], args: Optional[Sequence[str]] = None) -> int:
    """``main()`` of a node executable (``factory`` a RabbitNode class: its SPEC gives ``--help``)."""
    spec = getattr(factory, "SPEC", None)
    return run_nodes(lambda: [factory()], args, specs=(spec,) if spec is not None else ())


def run_main(name: str, spec: NodeSpec, factory: Callable[[], Node], body: Callable[[Node], None],
             args: Optional[Sequence[str]] = None, *,
             explain: Optional[Callable[[Exception], Optional[str]]] = None) -> int:
    """``main()`` of a node that runs its own body instead of the graph's spin (the replayer's play,
    the live view's spin): ``--help`` from ``spec``; SIGTERM shuts rclpy down (the body returns);
    Ctrl-C exit 0; a RabbitError -- or an exception ``explain`` gives a line for -- one line, exit 2;
    an exception after shutdown (cut short mid-publish) exit 0; a bug a traceback, exit 1."""
    import signal
    argv = list(sys.argv if args is None else args)
    if wants_help(argv):
        print(describe_spec(spec))
        return 0
    rclpy.init(args=argv)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    node = None
    try:
        node = factory()
        if hasattr(node, "common"):
            tune_node(node)
        body(node)
        return 0
    except KeyboardInterrupt:
        return 0
    except RabbitError as exc:
        print(f"[{name}] error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - a bug: show it, exit non-zero
        if not rclpy.ok():   # shut down (SIGTERM) in the middle of the body
            return 0
        why = explain(exc) if explain is not None else None
        if why:
            print(f"[{name}] error: {why}", file=sys.stderr)
            return 2
        traceback.print_exc()
        return 1
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        rclpy.try_shutdown()
