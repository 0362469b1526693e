"""The confined process's first code: run one student script against the stand-in rospy.

Started by :func:`turtlesim2d.runtime.runs.run_inprocess`, inside the box
(:mod:`turtlesim2d.runtime.sandbox`), as ``python -I boot.py CONFIG``. It puts the script's
folder and then this folder (the stand-ins) first on ``sys.path``, connects the stand-in's
world to the grading channel, runs the script as ``__main__`` in its scratch folder, and
at the end sends the script's own account of its run (its fate, its topics, its errors)
and exits with the script's exit status.

Nothing here is trusted: the script can change any of it. The grader takes the account as
the script's word, for the report; what it judges (the robot's path, the clock, the time
limit, the exit status of the process) it has itself.
"""

import json
import os
import sys
import threading
import time
import traceback
from pathlib import Path

#: Exit status when this process had to stop the script itself.
EXIT_KILLED = 137

#: Wall time a script may go on after the shutdown at the time limit (s).
WALL_GRACE_S = 5.0

#: Wall time the main thread may run script code with no rospy call before time moves (s).
STALL_MAIN_S = 0.1

#: Characters of a callback's traceback sent with the account.
TEXT_KEEP = 4000


class _Runner:
    """State of one run (a class so that the kill path can reach everything)."""

    def __init__(self, cfg):
        self.cfg = cfg
        self.script = Path(cfg["script"]).resolve()
        self.wall_start = time.monotonic()
        self.report_lock = threading.Lock()
        self.reported = False
        self.main_ident = threading.get_ident()
        self.limit_wall = None
        self.world = None

    # -- the account ---------------------------------------------------------------
    def _where(self):
        """Return the script's line the main thread is at (for a hung script)."""
        frame = sys._current_frames().get(self.main_ident)
        while frame is not None:
            if Path(frame.f_code.co_filename).resolve().parent == self.script.parent:
                code = frame.f_code
                return f"{Path(code.co_filename).name}, line {frame.f_lineno}, in {code.co_name}"
            frame = frame.f_back
        return None

    def main_in_script(self):
        """Return True if the main thread is executing a line of the script's own folder now."""
        frame = sys._current_frames().get(self.main_ident)
        return frame is not None and (
            Path(frame.f_code.co_filename).resolve().parent == self.script.parent
        )

    def report(self, status):
        """Send the script's account of its run (once)."""
        with self.report_lock:
            if self.reported:
                return
            self.reported = True
            account = dict(status)
            world = self.world
            if world is None or world.link is None:
                return
            account.update(
                initialized=world.initialized,
                shutdown_reason=world.shutdown_reason,
                limit_hit=world.limit_hit,
                published={k: list(v) for k, v in world.published.items()},
                lost=dict(world.lost),
                subscribed=dict(world.subscribed),
                callback_errors=world.callback_errors,
                callback_error_text=(world.callback_error_text or "")[:TEXT_KEEP] or None,
                dead_callbacks=world.dead_callbacks[:10],
                nudges=world.nudges,
                stall_steps=world.stall_steps,
                sleeps=world.sleeps,
                events=world.events,
            )
            account["wall_time"] = time.monotonic() - self.wall_start
            try:
                world.link.back()  # the simulator may be ahead: the run ends here
                world.link.info(account)
            except OSError:
                pass

    def kill(self, why):
        """Stop the script: say what it was doing, then end the process."""
        try:
            self.report({"status": "killed", "killed": why, "exit_code": None,
                         "hung_at": self._where()})
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(EXIT_KILLED)

    # -- the guard thread ------------------------------------------------------------
    def watchdog(self):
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
    def run(self):
        cfg = self.cfg
        script = self.script
        here = str(Path(__file__).resolve().parent)
        sys.path[:] = [str(script.parent), here] + [p for p in sys.path if p and p != here]
        import rospy  # the stand-in: this folder is on sys.path before site-packages
        from _turtlesim2d_link import Link
        from rospy import _sim

        if Path(rospy.__file__).resolve().parent.parent != Path(here):
            raise RuntimeError(f"rospy was found at {rospy.__file__}, not the stand-in")
        world = self.world = _sim.world
        world.connect(Link(cfg["fd"]))
        world.on_kill = self.kill
        guard = threading.Thread(target=self.watchdog, name="turtlesim2d-guard", daemon=True)
        guard.start()
        world.internal.add(guard.ident)

        real_sleep = time.sleep

        def sim_sleep(seconds):
            if threading.get_ident() in world.internal:
                real_sleep(seconds)
                return
            if seconds < 0:
                raise ValueError("sleep length must be non-negative")
            world.sleep_seconds(seconds, interruptible=False)

        time.sleep = sim_sleep
        sys.argv = [str(script), *cfg.get("args", [])]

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
        self.report(status)
        return status.get("exit_code")

    def _execute(self, script):
        import builtins
        import tokenize
        import types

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
            return {"status": "syntax_error", "exit_code": 1, "exception": _exc_info(exc, text)}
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
            interrupted = isinstance(exc, KeyboardInterrupt)
            return {
                "status": "exception",
                "exit_code": -2 if interrupted else 1,
                "exception": _exc_info(exc, text),
            }
        return {"status": "finished", "exit_code": 0}


def _exc_info(exc, text):
    return {
        "type": type(exc).__name__,
        "message": str(getattr(exc, "msg", None) or exc)[:2000],
        "errno": getattr(exc, "errno", None),
        "text": text[-TEXT_KEEP:],
    }


def main(argv=None):
    """Run the script described by the JSON ``argv[0]``; return its exit status."""
    args = sys.argv[1:] if argv is None else argv
    cfg = json.loads(args[0])
    runner = _Runner(cfg)
    try:
        code = runner.run()
    except BaseException as exc:
        text = traceback.format_exc()
        sys.stderr.write(text)
        runner.report({"status": "internal_error", "exit_code": None,
                       "exception": _exc_info(exc, text)})
        code = 3
    sys.stdout.flush()
    sys.stderr.flush()
    # Python's own convention for an uncaught KeyboardInterrupt is to die by SIGINT; the
    # namespace's init cannot, so it exits 130 and the account says -2.
    return 130 if code == -2 else (0 if code is None else int(code) & 0xFF)


if __name__ == "__main__":
    sys.exit(main())
