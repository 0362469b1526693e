"""The grader's end of the channel: the robot, the clock and the ground-truth recorder.

:class:`Simulation` owns the simulated Burger of one graded run and answers the script's
requests (:mod:`turtlesim2d.runtime.channel`) in lock-step: the clock moves only when the
script asks, never backwards, never past the time limit without saying so, never past the
limit's grace at all. Every command is checked before the robot takes it. The robot's path
is recorded here, in the grader's own process, at every plugin update: it is what the
verdict judges, and nothing the script's process can write reaches it.
"""

from __future__ import annotations

import json
import math
import os
import socket
import struct
import threading
import time
from typing import Any

from turtlesim2d.runtime import channel
from turtlesim2d.runtime.common import CLOCK_OFFSET_NS, COAST_S, GRACE_S, NS

__all__ = ["Simulation"]

#: The script's own account is kept up to this size (bytes of JSON).
INFO_KEEP = 256 * 1024


class Simulation:
    """One graded run's robot and clock, served over the channel.

    Parameters
    ----------
    robot : turtlesim2d.model.Burger
        The simulated robot (a :class:`~turtlesim2d.faults.FaultyBurger` for faults); it
        records the ground truth.
    time_limit : float or None
        Simulated seconds after which the script is shut down (None: no limit).
    grace : float
        Simulated seconds it may run on after the limit before the run ends.
    offset_ns : int
        ROS time of simulated time 0 (ns).

    Attributes
    ----------
    resets : int
        /reset messages the robot took.
    command_log : list of (int, float, float)
        Every command taken: (ns, v, omega); ``commands``, ``last_command`` and
        ``first_command_ns`` are read from it.
    bad_commands : list
        Non-finite commands, ignored: (t s, v, omega), the first five.
    limit_hit : bool
        The clock reached the time limit.
    killed : str or None
        Why the run was ended by the simulator (the grace after the limit ran out).
    violation : str or None
        How the script broke the protocol, if it did.
    account : dict
        The script's own account of its run (its ``b"I"`` frames), for the report only.
    """

    def __init__(
        self,
        robot: Any,
        *,
        time_limit: float | None,
        grace: float = GRACE_S,
        offset_ns: int = CLOCK_OFFSET_NS,
    ) -> None:
        self.robot = robot
        self.offset_ns = int(offset_ns)
        self.limit_ns = None if time_limit is None else round(float(time_limit) * NS)
        self.grace_ns = round(float(grace) * NS)
        self.resets = 0
        self.bad_commands: list[tuple[float, float, float]] = []
        self.limit_hit = False
        self.killed: str | None = None
        self.violation: str | None = None
        self.account: dict[str, Any] = {}
        self.command_log: list[tuple[int, float, float]] = []
        self.requests = 0
        self._batch: tuple[Any, ...] | None = None  # the state where a run ahead began
        self._batch_target = (0, 0)
        self._batch_size = 0
        self.deadline = math.inf
        self.timed_out_wall = False
        self._limit_armed = False
        self._serving = False

    @property
    def commands(self) -> int:
        """/cmd_vel messages the robot took."""
        return len(self.command_log)

    @property
    def last_command(self) -> tuple[float, float]:
        """The last command taken (v, omega), (0, 0) before the first."""
        return self.command_log[-1][1:] if self.command_log else (0.0, 0.0)

    @property
    def first_command_ns(self) -> int | None:
        """When the first command came (ns), or None."""
        return self.command_log[0][0] if self.command_log else None

    @property
    def now_ns(self) -> int:
        """The simulated time (ns)."""
        return int(self.robot.time_ns)

    def start_frame(self) -> bytes:
        """Return the frame that opens the channel: the clock's start and the limit."""
        limit = -1 if self.limit_ns is None else self.limit_ns
        return channel.frame(b"S", channel.START.pack(
            self.offset_ns, limit, self.grace_ns, self.now_ns, int(self.robot.next_update_ns)))

    # -- one request -----------------------------------------------------------------
    def handle(self, kind: bytes, payload: bytes) -> bytes | None:
        """Answer one frame from the script; return the reply frame, if it needs one.

        Parameters
        ----------
        kind : bytes
            The frame's kind (one byte, see :mod:`turtlesim2d.runtime.channel`).
        payload : bytes
            Its fields.

        Returns
        -------
        bytes or None
            The answer (a b"T" frame to b"A" and b"P"), or None.

        Raises
        ------
        channel.ChannelError
            If the frame is not one the protocol has (the run is then ended).
        """
        self.requests += 1
        if kind != b"B":
            # Any frame but a step back means the script took the whole run ahead.
            self._batch = None
        try:
            if kind == b"A":
                (target,) = channel.ADVANCE.unpack(payload)
                return self._advance(target, ahead=0)
            if kind == b"P":
                target, most = channel.AHEAD.unpack(payload)
                return self._advance(target, ahead=max(1, min(most, channel.AHEAD_MOST)))
            if kind == b"B":
                (k,) = channel.BACK.unpack(payload)
                self._back(k)
                return None
            if kind == b"C":
                v, w = channel.COMMAND.unpack(payload)
                self._command(v, w)
                return None
            if kind == b"R" and not payload:
                self.robot.reset()
                self.resets += 1
                return None
            if kind == b"I":
                self._take_account(payload)
                return None
        except struct.error as exc:
            raise channel.ChannelError(f"a malformed {kind!r} frame ({exc})") from None
        raise channel.ChannelError(f"a frame of unknown kind {kind!r}")

    def _advance(self, target: int, *, ahead: int) -> bytes:
        """Run to ``target``; or, ``ahead`` > 0, through at most that many updates toward it."""
        if self.killed is not None:
            raise channel.ChannelError("a request after the run was ended")
        self._batch = self._snapshot() if ahead else None
        flags = 0
        target = max(int(target), self.now_ns)  # the clock never moves backwards
        if self.limit_ns is not None:
            if not self.limit_hit and target >= self.limit_ns:
                target, flags = self.limit_ns, channel.FLAG_LIMIT
            elif self.limit_hit and target >= self.limit_ns + self.grace_ns:
                target, flags = self.limit_ns + self.grace_ns, channel.FLAG_KILL
        robot = self.robot
        records = []
        if ahead:  # one update at a time: the same arcs as one call, and as a step back
            while robot.next_update_ns <= target and len(records) < ahead:
                records += robot.advance_to(robot.next_update_ns)
            if robot.next_update_ns <= target:  # stopped at the most updates: not at target
                flags = 0
                target = robot.time_ns
            self._batch_target = (target, flags)
        records += robot.advance_to(target)
        self._arrive(flags)
        self._batch_size = len(records)
        body = bytearray(channel.TICK.pack(self.now_ns, int(self.robot.next_update_ns), flags,
                                           len(records)))
        pack = channel.ODOM.pack
        for o in records:
            body += pack(o.stamp_ns, o.x, o.y, o.theta, o.v, o.omega)
        return channel.frame(b"T", bytes(body))

    def _arrive(self, flags: int) -> None:
        """Mark the limit, or its grace, reached: the clock is at the request's target."""
        if flags & channel.FLAG_LIMIT:
            self.limit_hit = True
        elif flags & channel.FLAG_KILL:
            self.killed = (f"it was still running {self.grace_ns / NS:g} s (simulated) "
                           "after the shutdown at the limit")

    def _snapshot(self) -> tuple[Any, ...]:
        return (self.robot.snapshot(), self.limit_hit, self.killed, self.resets,
                len(self.command_log))

    def _back(self, k: int) -> None:
        """Go back to the state after update ``k`` of the last b"P" (it may, once).

        The state at the run ahead's start is restored and its first ``k`` updates are run
        again, one by one as then: the same calls, the same bits.
        """
        batch, self._batch = self._batch, None
        target, flags = self._batch_target
        if batch is None or not 0 <= k <= self._batch_size:
            raise channel.ChannelError(f"a step back to update {k} of no run ahead")
        state, self.limit_hit, self.killed, self.resets, logged = batch
        del self.command_log[logged:]
        robot = self.robot
        robot.restore(state)
        for _ in range(k):
            robot.advance_to(robot.next_update_ns)
        if robot.time_ns == target:
            self._arrive(flags)

    def _command(self, v: float, w: float) -> None:
        if not (math.isfinite(v) and math.isfinite(w)):
            if len(self.bad_commands) < 5:
                self.bad_commands.append((self.now_ns / NS, v, w))
            return
        self.robot.command(v, w)
        self.command_log.append((self.now_ns, v, w))

    def _take_account(self, payload: bytes) -> None:
        if len(payload) > INFO_KEEP:
            self.account["truncated"] = True
            return
        try:
            data = json.loads(payload)
        except ValueError:
            self.account["unreadable"] = True
            return
        if isinstance(data, dict):
            self.account.update(data)

    # -- serving a whole run ------------------------------------------------------------
    def serve(self, sock: socket.socket, *, deadline: float) -> str:
        """Answer the script until its end; return how the run ended.

        The reads block (the run's hot path is one request and one answer per clock step);
        a watcher thread shuts the socket down when the deadline passes, which ends them.
        The script's end of the channel closes when its last process has ended (the box
        ends them all), so the end of the stream is the end of the run.

        Parameters
        ----------
        sock : socket.socket
            The grader's end of the channel.
        deadline : float
            ``time.monotonic()`` after which the run is over whatever the script does (and
            at most :data:`WALL_AFTER_LIMIT` seconds after the clock reached the limit).

        Returns
        -------
        str
            ``"closed"`` (the channel closed: the script's processes have ended),
            ``"killed"`` (the grace after the time limit ran out: :attr:`killed`),
            ``"violation"`` (it broke the protocol: :attr:`violation`) or ``"wall"`` (the
            deadline passed).
        """
        self.deadline = deadline
        watcher = threading.Thread(target=self._watch, args=(sock,), daemon=True,
                                   name="turtlesim2d-deadline")
        self._serving = True
        watcher.start()
        try:
            how = self._serve(sock.fileno())
        except channel.ChannelError as exc:
            self.violation, how = str(exc), "violation"
        except OSError:  # the watcher shut the socket down under a blocked write
            how = "wall"
        finally:
            self._serving = False
        if how == "closed" and self.timed_out_wall:
            how = "wall"
        return "killed" if self.killed is not None and how != "violation" else how

    def _watch(self, sock: socket.socket) -> None:
        while self._serving:
            left = self.deadline - time.monotonic()
            if left <= 0:
                self.timed_out_wall = True
                try:
                    sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
                return
            time.sleep(min(left, 0.05))

    def _serve(self, fd: int) -> str:
        reader = channel.Reader(fd)  # the one parser of the script's frames, with its checks
        while (got := reader.next()) is not None:
            kind, payload = got
            if self.killed is not None and kind != b"I":
                return "killed"  # after the end, only the script's account is taken
            reply = self.handle(kind, payload)
            if reply is not None:
                os.write(fd, reply)  # small; blocks only on a script that never reads
            if self.limit_hit and not self._limit_armed:
                self._limit_armed = True
                self.deadline = min(self.deadline, time.monotonic() + WALL_AFTER_LIMIT)
            if self.killed is not None:  # let it say where it was, briefly
                self.deadline = min(self.deadline, time.monotonic() + 1.0)
        return "closed"

    def finish(self, coast_s: float = COAST_S) -> tuple[int, dict[str, Any]]:
        """End the run: the end of the graded window, then the coast; return both.

        Parameters
        ----------
        coast_s : float
            Simulated seconds the robot is run on after the script's end, holding its last
            command (does it stop?).

        Returns
        -------
        tuple
            ``(t_end_ns, history)``: the script's last moment and the robot's ground truth
            at every plugin update (:meth:`turtlesim2d.model.Burger.history`).
        """
        if self._batch is not None:
            # It ended while the simulator was ahead, without coming back (a signal, or
            # os._exit): its last certain moment is where that run ahead began.
            self._back(0)
        t_end = self.now_ns
        self.robot.advance_to(t_end + round(coast_s * NS))
        return t_end, self.robot.history()


#: Wall seconds a script may go on after the clock reached the time limit.
WALL_AFTER_LIMIT = 7.0
