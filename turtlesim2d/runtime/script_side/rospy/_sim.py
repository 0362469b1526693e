"""The simulated world behind the rospy stand-in: one clock, the robot, the topics.

Everything a script does through rospy lands here. The clock is the simulator's (integer
nanoseconds); it moves only when the script waits for it (``Rate.sleep``, ``rospy.sleep``,
``spin``, ``wait_for_message``, ``time.sleep``), or, for a loop that never waits, by
:data:`NUDGE_NS` on each rospy call after :data:`BUSY_CALLS` calls in a row without a wait.
Subscriber callbacks run in the waiting thread, one odometry message at a time at its
stamp, as rospy's spinner thread would run them while the main thread sleeps. Each update
also carries the ``odom`` -> ``base_footprint`` transform, as Gazebo's diff-drive plugin
broadcasts it on ``/tf``: it reaches the buffers of the script's tf listeners and its
``/tf`` subscribers just before the odometry (the plugin's order), and costs nothing to a
script that has neither. With several script threads the clock moves only when every
thread waits; a thread that neither waits nor calls rospy for :data:`STALL_WALL` seconds of
wall time is stepped over (counted in ``stall_steps``: the only source of
non-determinism).

The robot is not here: the world holds the script's end of the grading channel
(:mod:`_turtlesim2d_link`), and each step of the clock is a request to the grader's
simulator, which answers with the odometry of the step. The runner
(``script_side/boot.py``) connects the world before the script starts.
"""

import math
import sys
import threading
import time
import traceback

from _turtlesim2d_link import channel

CMD_VEL_TOPICS = channel.CMD_VEL_TOPICS
RESET_TOPICS = channel.RESET_TOPICS
ODOM_TOPICS = channel.ODOM_TOPICS
normalize = channel.normalize_topic
#: The topic of the simulator's transforms (tf2_msgs/TFMessage), and tf's static one.
TF_TOPIC = "tf"
TF_TOPICS = ("tf", "tf_static")

NS = 1_000_000_000
INF = math.inf

#: rospy calls in a row without a wait before each further call moves the clock.
BUSY_CALLS = 20
#: How far the clock moves on such a call (ns).
NUDGE_NS = 1_000_000
#: Wall time a thread may run without waiting before the others are stepped over (s).
STALL_WALL = 0.05
#: Callback errors printed in full (later ones are only counted).
MAX_PRINTED_ERRORS = 5


class _Sub:
    __slots__ = ("alive", "callback", "callback_args", "data_class", "errors", "topic")

    def __init__(self, topic, data_class, callback, callback_args):
        self.topic = topic
        self.data_class = data_class
        self.callback = callback
        self.callback_args = callback_args
        self.alive = True
        self.errors = 0


class World:
    """The clock, the robot and the topic registry of one script run."""

    def __init__(self):
        self.lock = threading.RLock()
        self.cond = threading.Condition(self.lock)
        self.link = None  # the grading channel, once connected
        self.time_ns = 0
        self.next_update_ns = 0
        self.offset_ns = 0
        self.limit_ns = None
        self.grace_ns = 10 * NS
        self.initialized = False
        self.node_name = None
        self.in_shutdown = False
        self.shutdown_flag = False
        self.shutdown_reason = None
        self.client_hooks = []
        self.limit_hit = False
        self.on_kill = None  # callback of the runner: report and exit
        self.internal = set()  # idents of the runner's own threads
        self.sleepers = {}
        self.wake_rules = {}
        self.busy = {}
        self.delivering = None  # ident of the thread running callbacks
        self.pending = []
        self.subs = []
        self.timers = []
        self.params = {}
        self.remaps = {}  # resolved name -> resolved name (name:=other on the command line)
        self.seq = 0
        self.last_progress = 0.0
        # what the script did, for the report
        self.published = {}  # topic -> [type, count]
        self.subscribed = {}  # topic -> type
        self.lost = {}  # topic -> messages published before the publisher was connected
        self.latched = {}  # topic -> (data_class, msg): a latched publisher's last such message
        self.callback_errors = 0
        self.callback_error_text = None
        self.dead_callbacks = []
        self.nudges = 0
        self.stall_steps = 0
        self.sleeps = 0
        self.events = []
        self._odom_class = None
        self._time_class = None
        # the odom -> base_footprint transform: tf listeners' buffers and /tf subscribers
        self.tf_buffers = []  # weak references to tf2_ros Buffers a listener fills
        self.tf_subscribers = 0  # rospy Subscribers to /tf as tf2_msgs/TFMessage
        self._tf_classes = None

    # -- set-up by the runner -------------------------------------------------------
    def connect(self, link):
        """Attach the grading channel: the clock's start, the time limit and its grace."""
        self.link = link
        self.offset_ns = link.offset_ns
        self.limit_ns = link.limit_ns
        self.grace_ns = link.grace_ns
        self.time_ns = link.now_ns
        self.next_update_ns = link.next_ns

    @property
    def now_ns(self):
        """Simulated time since the script started (ns)."""
        return self.time_ns

    def ros_now_ns(self):
        """ROS time (ns): simulated time plus the clock's start offset."""
        return self.time_ns + self.offset_ns

    def note(self, text):
        """Record an event for the report (first few of each kind)."""
        if len(self.events) < 50:
            self.events.append(f"t={self.now_ns / NS:.2f} s: {text}")

    # -- time -------------------------------------------------------------------------
    def touch(self):
        """Count a rospy call; a loop that never waits moves the clock on by a nudge."""
        me = threading.get_ident()
        if self.delivering == me or me in self.internal:
            return
        self.last_progress = time.monotonic()
        with self.lock:
            n = self.busy.get(me, 0) + 1
            self.busy[me] = n
            if n > BUSY_CALLS or self.in_shutdown:
                self.nudges += 1
                self.sleep_until(self.now_ns + NUDGE_NS, interruptible=False, busy=True)

    def sleep_seconds(self, seconds, *, interruptible):
        """Wait ``seconds`` of simulated time (negative: no wait)."""
        try:
            seconds = float(seconds)
        except (TypeError, ValueError):
            raise TypeError(
                f"sleep length must be a number, not {type(seconds).__name__}"
            ) from None
        if not seconds > 0 or seconds == INF:
            if seconds == INF:
                return self.sleep_until(INF, interruptible=interruptible)
            return self.sleep_until(self.now_ns, interruptible=interruptible)
        return self.sleep_until(self.now_ns + round(seconds * NS), interruptible=interruptible)

    def sleep_until(self, wake_ns, *, interruptible=True, predicate=None, busy=False):
        """Block the calling thread until sim time ``wake_ns``, moving the clock meanwhile.

        Returns ``"time"``, ``"shutdown"`` (only if ``interruptible``) or ``"predicate"``.
        """
        me = threading.get_ident()
        with self.lock:
            if not busy:
                self.busy[me] = 0
                self.sleeps += 1
            prev = self.sleepers.get(me), self.wake_rules.get(me)
            self.sleepers[me] = wake_ns
            self.wake_rules[me] = (interruptible, predicate)
            self.cond.notify_all()
            try:
                while True:
                    if interruptible and self.shutdown_flag:
                        return "shutdown"
                    if predicate is not None and predicate():
                        return "predicate"
                    if self.now_ns >= wake_ns:
                        return "time"
                    running = self._others_running(me)
                    if running == "due":
                        # Another waiting thread is due: let it run before time moves on.
                        self.cond.wait(STALL_WALL)
                        continue
                    if running:
                        if self.cond.wait(STALL_WALL) or not self._others_running(me):
                            continue
                        self.stall_steps += 1
                    self._step()
                    self.cond.notify_all()
            finally:
                if prev[0] is None:
                    self.sleepers.pop(me, None)
                    self.wake_rules.pop(me, None)
                else:
                    self.sleepers[me], self.wake_rules[me] = prev

    def _others_running(self, me):
        """Return "due" if another waiting thread may go on, True if one runs, else False."""
        running = False
        for t in threading.enumerate():
            ident = t.ident
            if ident == me or ident in self.internal or ident is None or not t.is_alive():
                continue
            wake = self.sleepers.get(ident)
            if wake is None:
                running = True
                continue
            interruptible, predicate = self.wake_rules.get(ident, (False, None))
            if (
                self.now_ns >= wake
                or (interruptible and self.shutdown_flag)
                or (predicate is not None and predicate())
            ):
                return "due"
        return running

    def _step(self):
        """Move the clock to the next event: an odometry update, a timer, a wake-up, the limit."""
        if self.link is None:
            raise RuntimeError("the stand-in rospy's clock runs only under `turtlesim2d grade`")
        self.last_progress = time.monotonic()
        if self.latched:
            self._connect_latched()
        event = min(self.sleepers.values(), default=INF)
        for timer in self.timers:
            if timer.next_ns < event:
                event = timer.next_ns
        limit = self.limit_ns
        if limit is not None:
            if not self.limit_hit and limit < event:
                event = limit
            elif self.limit_hit and limit + self.grace_ns < event:
                event = limit + self.grace_ns
        if event != INF:
            event = max(int(event), self.time_ns)
        target = max(min(self.next_update_ns, event), self.time_ns)
        self.time_ns, self.next_update_ns, flags, records = self.link.step(int(target), event)
        for record in records:
            self._deliver(record)
        if self.timers:
            self._fire_timers()
        if flags & channel.FLAG_LIMIT and not self.limit_hit:
            self._time_limit()
        elif flags & channel.FLAG_KILL:
            self._kill("it was still running 10 s (simulated) after the shutdown at the limit")

    # -- the time limit ---------------------------------------------------------------
    def _time_limit(self):
        self.limit_hit = True
        self.note("time limit reached: shutting the script down as rospy does on SIGINT")
        if not self.initialized:
            # No rospy signal handler: SIGINT raises KeyboardInterrupt in the script.
            raise KeyboardInterrupt
        self.signal_shutdown("signal-2")

    def _kill(self, why):
        if self.on_kill is not None:
            self.on_kill(why)

    # -- shutdown ---------------------------------------------------------------------
    def signal_shutdown(self, reason):
        """Rospy's signal_shutdown: client hooks first (still not shut down), then the flag."""
        with self.lock:
            if self.shutdown_flag or self.in_shutdown:
                return
            self.in_shutdown = True
            self.shutdown_reason = reason
            hooks, self.client_hooks = self.client_hooks, []
            for h in hooks:
                try:
                    h()
                except Exception:
                    traceback.print_exc()
            self.shutdown_flag = True
            self.note(f"rospy shut down ({reason})")
            self.cond.notify_all()

    def add_shutdown_hook(self, h):
        """Register ``h`` (rospy.on_shutdown): run ``h()`` at shutdown (at once if past it)."""
        if not callable(h):
            raise TypeError(
                f"shutdown hook [{h}] must be a function or callable object: {type(h)}"
            )
        if self.shutdown_flag:
            h()
            return
        self.client_hooks.append(h)

    # -- topics -----------------------------------------------------------------------
    def subscribe(self, topic, data_class, callback, callback_args):
        """Register a subscriber: ``odom`` carries nav_msgs/Odometry, ``/tf`` the transforms.

        A tf2_msgs/TFMessage subscription to ``/tf`` or ``/tf_static`` is not listed among
        the script's topics (the report would call it a topic nothing publishes on).
        """
        sub = _Sub(normalize(topic), data_class, callback, callback_args)
        with self.lock:
            self.subs.append(sub)
            if data_class._type == "tf2_msgs/TFMessage" and sub.topic in TF_TOPICS:
                if sub.topic == TF_TOPIC:
                    self.tf_subscribers += 1
            else:
                self.subscribed.setdefault(sub.topic, data_class._type)
        return sub

    def unsubscribe(self, sub):
        """Remove a subscriber."""
        with self.lock:
            sub.alive = False
            if sub in self.subs:
                self.subs.remove(sub)
                if sub.topic == TF_TOPIC and sub.data_class._type == "tf2_msgs/TFMessage":
                    self.tf_subscribers -= 1

    def add_tf_buffer(self, ref):
        """Feed the tf2_ros Buffer behind weak reference ``ref`` from the next update on."""
        with self.lock:
            if all(r() is not ref() for r in self.tf_buffers):
                self.tf_buffers.append(ref)

    def remove_tf_buffer(self, ref):
        """Stop feeding the buffer behind ``ref`` (its listener unregistered)."""
        with self.lock:
            self.tf_buffers = [r for r in self.tf_buffers if r() is not None and r() is not ref()]

    def connections(self, topic, publisher):
        """Return the number of connections the simulator has on ``topic`` (0 or 1)."""
        t = normalize(topic)
        if publisher:
            return int(t in CMD_VEL_TOPICS or t in RESET_TOPICS)
        return int(t in ODOM_TOPICS or t == TF_TOPIC)

    def publish(self, topic, data_class, msg, *, connected=True, latch=False):
        """Take a message the script published: ``cmd_vel`` and ``reset`` reach the robot.

        A message published before its publisher was connected (``connected=False``) is
        lost, as in rospy; a latched publisher's last one is delivered as the clock moves.
        """
        self.touch()
        t = normalize(topic)
        with self.lock:
            if self.shutdown_flag:
                return
            entry = self.published.setdefault(t, [data_class._type, 0])
            entry[1] += 1
            if not connected:
                if latch:
                    self.latched[t] = (data_class, msg)
                elif t in CMD_VEL_TOPICS or t in RESET_TOPICS:
                    self.lost[t] = self.lost.get(t, 0) + 1
                return
            self._take(t, data_class, msg)

    def _take(self, t, data_class, msg):
        if t in CMD_VEL_TOPICS and data_class._type == "geometry_msgs/Twist":
            try:
                v, w = float(msg.linear.x), float(msg.angular.z)
                for name in ("x", "y", "z"):
                    float(getattr(msg.linear, name))
                    float(getattr(msg.angular, name))
            except (TypeError, ValueError, AttributeError) as exc:
                from rospy.exceptions import ROSSerializationException

                raise ROSSerializationException(
                    f"field linear/angular of geometry_msgs/Twist must be float64: {exc}"
                ) from None
            if not (math.isfinite(v) and math.isfinite(w)):
                self.note(f"cmd_vel with a non-finite value ({v}, {w}) ignored")
            # the grader keeps the count, the log and the non-finite ones (and ignores those)
            self.link.command(v, w)
        elif t in RESET_TOPICS and data_class._type == "std_msgs/Empty":
            self.link.reset()

    def _connect_latched(self):
        """Deliver the latched messages as the clock moves on (the publishers connect)."""
        latched, self.latched = self.latched, {}
        for t, (data_class, msg) in latched.items():
            try:
                self._take(t, data_class, msg)
            except Exception as exc:
                self.note(f"latched message on /{t} dropped: {exc}")

    # -- odometry to the script ----------------------------------------------------------
    def _make_odometry(self, record):
        if self._odom_class is None:
            from nav_msgs.msg import Odometry
            from rospy.rostime import Time

            self._odom_class, self._time_class = Odometry, Time
        self.seq += 1
        stamp, x, y, theta, v, omega = record
        return channel.fill_odometry(
            self._odom_class(), stamp, (x, y, theta), (v, omega), seq=self.seq,
            offset_ns=self.offset_ns, time_class=self._time_class,
        )

    def _deliver(self, record):
        if self.tf_buffers or self.tf_subscribers:
            self._deliver_tf(record)
        targets = [
            s for s in self.subs
            if s.alive and s.topic in ODOM_TOPICS and s.data_class._type == "nav_msgs/Odometry"
        ]
        if not targets:
            return
        self._dispatch(self._make_odometry(record), targets)

    def _deliver_tf(self, record):
        """Broadcast an update's ``odom`` -> ``base_footprint`` transform, as the plugin does.

        The pose is the odometry message's (the same numbers: x, y, 0 and the yaw as a
        quaternion computed as :func:`channel.fill_odometry` does), stamped with the update.
        """
        stamp_ns, x, y, theta = record[0], record[1], record[2], record[3]
        stamp = stamp_ns + self.offset_ns
        half = 0.5 * theta
        translation = (x, y, 0.0)
        rotation = (0.0, 0.0, math.sin(half), math.cos(half))
        if self.tf_buffers:
            dead = False
            for ref in self.tf_buffers:
                buffer = ref()
                if buffer is None:
                    dead = True
                else:
                    buffer._feed(stamp, "odom", "base_footprint", translation, rotation)
            if dead:
                self.tf_buffers = [r for r in self.tf_buffers if r() is not None]
        if not self.tf_subscribers:
            return
        targets = [
            s for s in self.subs
            if s.alive and s.topic == TF_TOPIC and s.data_class._type == "tf2_msgs/TFMessage"
        ]
        if not targets:
            return
        if self._tf_classes is None:
            from geometry_msgs.msg import TransformStamped
            from rospy.rostime import Time

            self._tf_classes = TransformStamped, Time
        transform_class, time_class = self._tf_classes
        t = transform_class()
        t.header.stamp = time_class(stamp // NS, stamp % NS)
        t.header.frame_id = "odom"
        t.child_frame_id = "base_footprint"
        tr, ro = t.transform.translation, t.transform.rotation
        tr.x, tr.y, tr.z = translation
        ro.x, ro.y, ro.z, ro.w = rotation
        self._dispatch(targets[0].data_class(transforms=[t]), targets)

    def _dispatch(self, msg, targets):
        """Run the callbacks of ``targets`` on ``msg`` (queued if callbacks are running)."""
        me = threading.get_ident()
        if self.delivering is not None:
            self.pending.append((msg, targets))
            return
        self.delivering = me
        try:
            queue = [(msg, targets)]
            while queue:
                m, subs = queue.pop(0)
                for s in subs:
                    if s.alive and s.callback is not None:
                        self._invoke(s, m)
                queue.extend(self.pending)
                self.pending.clear()
        finally:
            self.delivering = None

    def _invoke(self, sub, msg):
        try:
            if sub.callback_args is not None:
                sub.callback(msg, sub.callback_args)
            else:
                sub.callback(msg)
        except SystemExit:
            # rospy runs callbacks in a receive thread: sys.exit() there ends that thread
            # only, so no more messages reach this subscriber.
            sub.alive = False
            self.dead_callbacks.append(getattr(sub.callback, "__qualname__", str(sub.callback)))
            self.note(f"sys.exit() in the callback {sub.callback}: its thread ended, "
                      "it receives no more messages (as in rospy)")
        except Exception:
            sub.errors += 1
            self.callback_errors += 1
            text = traceback.format_exc()
            if self.callback_error_text is None:
                self.callback_error_text = text
            if not self.shutdown_flag and self.callback_errors <= MAX_PRINTED_ERRORS:
                sys.stderr.write(
                    f"[ERROR] [{self.ros_now_ns() / NS:.6f}]: bad callback: {sub.callback}\n{text}"
                )
                if self.callback_errors == MAX_PRINTED_ERRORS:
                    sys.stderr.write("[turtlesim2d] further callback errors are counted only\n")

    # -- timers -----------------------------------------------------------------------
    def add_timer(self, timer):
        """Register a rospy.Timer (fired in the thread that moves the clock)."""
        with self.lock:
            self.timers.append(timer)
            self.cond.notify_all()

    def remove_timer(self, timer):
        """Unregister a rospy.Timer."""
        with self.lock:
            if timer in self.timers:
                self.timers.remove(timer)

    def _fire_timers(self):
        now = self.now_ns
        for timer in list(self.timers):
            if timer.next_ns <= now:
                if self.delivering is not None:
                    continue
                self.delivering = threading.get_ident()
                try:
                    timer._fire(now)
                except Exception:
                    self.callback_errors += 1
                    text = traceback.format_exc()
                    if self.callback_error_text is None:
                        self.callback_error_text = text
                    if self.callback_errors <= MAX_PRINTED_ERRORS:
                        sys.stderr.write(
                            f"[ERROR]: Timer callback {timer._callback} raised\n{text}"
                        )
                finally:
                    self.delivering = None


#: The one world of this process.
world = World()
