"""The in-process child: run one student script against the stand-in rospy and the simulator.

Started by :func:`turtlesim2d.runtime.inprocess.run_inprocess` as
``python child.py CONFIG.json`` with the kit on ``PYTHONPATH``. It puts the script's folder
and then :mod:`turtlesim2d.runtime.stubs` first on ``sys.path``, builds the simulator, runs
the script as ``__main__`` (cwd: a scratch folder), and writes ``result.json`` and
``truth.npz`` (the ground truth at every plugin update) into the output folder. It writes
them also when it has to stop the script: at the time limit (a snapshot), when the script
ignores the shutdown, and when the wall-clock guard fires.
"""

from __future__ import annotations

import json
import os
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any

__all__ = ["main"]

#: Exit status of the child when it had to stop the script itself.
EXIT_KILLED = 137

#: Wall time a script may go on after the shutdown at the time limit (s).
WALL_GRACE_S = 5.0

#: Wall time the main thread may run script code with no rospy call before time moves (s).
STALL_MAIN_S = 0.1


class _Runner:
    """State of one child run (a class so that the kill path can reach everything)."""

    def __init__(self, cfg: dict[str, Any]) -> None:
        self.cfg = cfg
        self.out = Path(cfg["out"])
        self.script = Path(cfg["script"]).resolve()
        self.wall_start = time.monotonic()
        self.report_lock = threading.Lock()
        self.reported = False
        self.main_ident = threading.get_ident()
        self.limit_wall: float | None = None
        self.world: Any = None
        self.sim: Any = None

    # -- reporting -----------------------------------------------------------------
    def _where(self) -> str | None:
        """Return the script's line the main thread is at (for a hung script)."""
        frame = sys._current_frames().get(self.main_ident)
        here = None
        while frame is not None:
            if Path(frame.f_code.co_filename).resolve().parent == self.script.parent:
                code = frame.f_code
                here = f"{Path(code.co_filename).name}, line {frame.f_lineno}, in {code.co_name}"
                break
            frame = frame.f_back
        return here

    def main_in_script(self) -> bool:
        """Return True if the main thread is executing a line of the script's own folder now."""
        frame = sys._current_frames().get(self.main_ident)
        return frame is not None and (
            Path(frame.f_code.co_filename).resolve().parent == self.script.parent
        )

    def write(self, status: dict[str, Any], *, final: bool) -> None:
        """Write result.json and truth.npz (atomically); ``final`` ones only once."""
        import numpy as np

        from turtlesim2d.runtime.common import COAST_S, NS

        with self.report_lock:
            if self.reported:
                return
            world, sim = self.world, self.sim
            info: dict[str, Any] = dict(status)
            if sim is not None:
                got = world.lock.acquire(timeout=1.0)
                try:
                    t_end = sim.time_ns
                    if final:
                        # What the robot does after the script: the held command (Gazebo) or
                        # the firmware's timeout (burger profile).
                        sim.advance_to(t_end + round(COAST_S * NS))
                    hist = sim.history()
                finally:
                    if got:
                        world.lock.release()
                info.update(
                    t_end=t_end / NS,
                    limit_hit=world.limit_hit,
                    shutdown_reason=world.shutdown_reason,
                    initialized=world.initialized,
                    last_command=list(world.last_command),
                    commands=world.commands,
                    resets=world.resets,
                    first_command_t=None
                    if world.first_command_ns is None
                    else world.first_command_ns / NS,
                    bad_commands=world.bad_commands,
                    published={k: list(v) for k, v in world.published.items()},
                    lost=dict(world.lost),
                    subscribed=dict(world.subscribed),
                    callback_errors=world.callback_errors,
                    callback_error_text=world.callback_error_text,
                    dead_callbacks=world.dead_callbacks,
                    nudges=world.nudges,
                    stall_steps=world.stall_steps,
                    sleeps=world.sleeps,
                    events=world.events,
                    coast_s=COAST_S if final else 0.0,
                )
                tmp = self.out / "truth.tmp.npz"
                np.savez(tmp, **hist)
                os.replace(tmp, self.out / "truth.npz")
            info["final"] = final
            info["wall_time"] = time.monotonic() - self.wall_start
            tmp = self.out / "result.tmp.json"
            tmp.write_text(json.dumps(info, indent=1, default=float))
            os.replace(tmp, self.out / "result.json")
            if final:
                self.reported = True

    def kill(self, why: str) -> None:
        """Stop the script: report what it was doing, then end the process."""
        try:
            self.write(
                {"status": "killed", "killed": why, "exit_code": None, "hung_at": self._where()},
                final=True,
            )
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(EXIT_KILLED)

    # -- the guard thread ------------------------------------------------------------
    def watchdog(self) -> None:
        world = self.world
        wall_limit = float(self.cfg["wall_limit"])
        tick = threading.Event()
        while not tick.wait(0.02):
            now = time.monotonic()
            if now - self.wall_start > wall_limit:
                self.kill(f"the wall-clock guard ({wall_limit:g} s) stopped it")
            if world.limit_hit:
                if self.limit_wall is None:
                    self.limit_wall = now
                elif now - self.limit_wall > WALL_GRACE_S:
                    self.kill(
                        f"it was still running {WALL_GRACE_S:g} s (wall clock) after the "
                        "shutdown at the time limit"
                    )
            if (
                world.initialized
                and self.main_ident not in world.sleepers
                and now - world.last_progress > STALL_MAIN_S
                and self.main_in_script()
            ):
                # The main thread spins in the script's own code without a rospy call (e.g.
                # `while self.pose is None: pass`): rospy's receive thread would deliver
                # odometry meanwhile, so move the clock one update on.
                if world.lock.acquire(timeout=0.05):
                    try:
                        world.stall_steps += 1
                        world._step()
                        world.cond.notify_all()
                    except BaseException as exc:
                        world.note(f"guard step failed: {exc!r}")
                    finally:
                        world.lock.release()

    # -- the run ------------------------------------------------------------------------
    def run(self) -> int:
        cfg = self.cfg
        script = self.script
        stubs = str(Path(__file__).resolve().parent / "stubs")
        here = str(Path(__file__).resolve().parent)
        sys.path[:] = [str(script.parent), stubs] + [
            p for p in sys.path if p and Path(p).resolve() != Path(here)
        ]
        import rospy  # the stand-in: stubs is first on sys.path
        from rospy import _sim

        from turtlesim2d.model import Burger
        from turtlesim2d.runtime.common import CLOCK_OFFSET_NS, GRACE_S, NS

        assert Path(rospy.__file__).resolve().parent.parent == Path(stubs), rospy.__file__
        world = self.world = _sim.world
        faults = cfg.get("faults")
        if faults:  # turtlesim2d.faults.Faults.to_dict(), e.g. seeded odometry noise
            from turtlesim2d.faults import Faults, FaultyBurger, SlipEpisode

            faults = dict(faults)
            if faults.get("slip"):
                faults["slip"] = SlipEpisode(**faults["slip"])
            self.sim = FaultyBurger(
                cfg["profile"], faults=Faults(**faults), **cfg.get("overrides", {})
            )
        else:
            self.sim = Burger(cfg["profile"], **cfg.get("overrides", {}))
        limit = cfg.get("time_limit")
        world.configure(
            self.sim,
            offset_ns=CLOCK_OFFSET_NS,
            limit_ns=None if limit is None else round(float(limit) * NS),
            grace_ns=round(GRACE_S * NS),
        )
        world.on_limit = lambda: self.write({"status": "running", "exit_code": None}, final=False)
        world.on_kill = self.kill
        guard = threading.Thread(target=self.watchdog, name="turtlesim2d-guard", daemon=True)
        guard.start()
        world.internal.add(guard.ident)

        real_sleep = time.sleep

        def sim_sleep(seconds: float) -> None:
            if threading.get_ident() in world.internal:
                real_sleep(seconds)
                return
            if seconds < 0:
                raise ValueError("sleep length must be non-negative")
            world.sleep_seconds(seconds, interruptible=False)

        time.sleep = sim_sleep
        os.environ.setdefault("MPLBACKEND", "Agg")
        os.chdir(cfg["workdir"])
        sys.argv = [str(script)]

        status = self._execute(script)
        # Python's exit: join the non-daemon threads, then rospy's atexit hook.
        try:
            world.sleep_until(
                _sim.INF,
                interruptible=False,
                predicate=lambda: not any(
                    t.is_alive() and not t.daemon and t.ident not in world.internal
                    for t in threading.enumerate()
                    if t.ident != self.main_ident
                ),
            )
            world.signal_shutdown("atexit")
        except BaseException as exc:
            world.note(f"shutdown hooks raised {exc!r}")
        time.sleep = real_sleep
        self.write(status, final=True)
        return 0

    def _execute(self, script: Path) -> dict[str, Any]:
        import builtins
        import tokenize
        import types

        from turtlesim2d.runtime.common import diagnose

        try:
            with tokenize.open(script) as fh:
                source = fh.read()
        except (OSError, SyntaxError, UnicodeDecodeError) as exc:
            return {"status": "unreadable", "exit_code": 1, "exception": _exc_info(exc, str(exc))}
        try:
            code = compile(source, str(script), "exec", dont_inherit=True)
        except (SyntaxError, ValueError) as exc:
            text = "".join(traceback.format_exception_only(type(exc), exc))
            sys.stderr.write(text)
            info = _exc_info(exc, text)
            info["diagnosis"] = diagnose(type(exc).__name__, str(getattr(exc, "msg", exc)), source)
            return {"status": "syntax_error", "exit_code": 1, "exception": info}
        module = types.ModuleType("__main__")
        module.__dict__.update(__file__=str(script), __builtins__=builtins, __cached__=None)
        sys.modules["__main__"] = module
        try:
            exec(code, module.__dict__)
        except SystemExit as exc:
            code_ = exc.code
            if code_ is None:
                return {"status": "finished", "exit_code": 0}
            if isinstance(code_, int):
                return {"status": "finished", "exit_code": code_}
            sys.stderr.write(f"{code_}\n")
            return {"status": "finished", "exit_code": 1}
        except BaseException as exc:
            tb = exc.__traceback__.tb_next if exc.__traceback__ is not None else None
            text = "Traceback (most recent call last):\n" + "".join(
                traceback.format_tb(tb)
            ) + "".join(traceback.format_exception_only(type(exc), exc))
            sys.stderr.write(text)
            info = _exc_info(exc, text)
            message = str(exc)
            info["diagnosis"] = diagnose(type(exc).__name__, message, source)
            interrupted = isinstance(exc, KeyboardInterrupt)
            return {
                "status": "exception",
                "exit_code": -2 if interrupted else 1,
                "exception": info,
            }
        return {"status": "finished", "exit_code": 0}


def _exc_info(exc: BaseException, text: str) -> dict[str, Any]:
    from turtlesim2d.runtime.common import traceback_tail

    return {
        "type": type(exc).__name__,
        "message": str(getattr(exc, "msg", None) or exc),
        "tail": traceback_tail(text),
    }


def main(argv: list[str] | None = None) -> int:
    """Run the script described by the config file ``argv[0]``.

    Parameters
    ----------
    argv : list of str, optional
        ``[CONFIG.json]``; ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        0 when a report was written (the script's own exit status is in it).
    """
    args = sys.argv[1:] if argv is None else argv
    cfg = json.loads(Path(args[0]).read_text())
    runner = _Runner(cfg)
    try:
        return runner.run()
    except BaseException as exc:
        text = traceback.format_exc()
        sys.stderr.write(text)
        runner.write(
            {"status": "internal_error", "exit_code": None, "exception": _exc_info(exc, text)},
            final=True,
        )
        return 3


if __name__ == "__main__":
    sys.exit(main())
