"""rospy's node state, shutdown and logging (``rospy.core`` and ``rospy.client``)."""

import os
import sys

from rospy import _sim
from rospy.exceptions import ROSException, ROSInitException, ROSInterruptException

__all__ = [
    "DEBUG",
    "ERROR",
    "FATAL",
    "INFO",
    "WARN",
    "delete_param",
    "get_caller_id",
    "get_master",
    "get_name",
    "get_namespace",
    "get_node_uri",
    "get_param",
    "get_param_cached",
    "get_param_names",
    "get_published_topics",
    "get_ros_root",
    "has_param",
    "init_node",
    "is_initialized",
    "is_shutdown",
    "is_shutdown_requested",
    "logdebug",
    "logdebug_once",
    "logdebug_throttle",
    "logdebug_throttle_identical",
    "logerr",
    "logerr_once",
    "logerr_throttle",
    "logerr_throttle_identical",
    "logfatal",
    "logfatal_once",
    "logfatal_throttle",
    "logfatal_throttle_identical",
    "loginfo",
    "loginfo_once",
    "loginfo_throttle",
    "loginfo_throttle_identical",
    "logout",
    "logwarn",
    "logwarn_once",
    "logwarn_throttle",
    "logwarn_throttle_identical",
    "myargv",
    "on_shutdown",
    "remap_name",
    "resolve_name",
    "search_param",
    "set_param",
    "signal_shutdown",
    "spin",
    "wait_for_message",
]

DEBUG, INFO, WARN, ERROR, FATAL = 1, 2, 4, 8, 16
_LEVEL_NAMES = {DEBUG: "DEBUG", INFO: "INFO", WARN: "WARN", ERROR: "ERROR", FATAL: "FATAL"}
_log_level = INFO


# -- node ------------------------------------------------------------------------------
def init_node(name, argv=None, anonymous=False, log_level=None, disable_rostime=False,
              disable_rosout=False, disable_signals=False, xmlrpc_port=0, tcpros_port=0):
    """Register the node (once per process, as in rospy)."""
    global _log_level
    world = _sim.world
    if world.initialized:
        raise ROSException("rospy.init_node() has already been called with different arguments: "
                           f"{world.node_name}")
    name = str(name)
    if not name or "/" in name.strip("/"):
        raise ValueError("node name must not contain a namespace")
    argv = sys.argv if argv is None else argv
    special = {}
    for arg in argv[1:]:
        if arg.startswith("__") and ":=" in arg:  # __name:=, __ns:=, __log:= ... (rosrun)
            key, _, value = arg.partition(":=")
            special[key] = value
    name = special.get("__name", name)
    if anonymous:
        name = f"{name}_{os.getpid()}_1000000000000"
    world.node_name = "/" + name.lstrip("/")
    world.initialized = True
    if log_level is not None:
        _log_level = log_level
    for arg in argv[1:]:
        if ":=" not in arg or arg.startswith("__"):
            continue
        key, _, value = arg.partition(":=")
        if key.startswith("_"):  # a private parameter, its value read as YAML
            world.params["~" + key[1:]] = _yaml_value(value)
        else:  # a remapping, as rospy resolves it
            world.remaps[_resolve(key)] = _resolve(value)


def _yaml_value(text):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


def is_initialized():
    """Return True once init_node() has been called."""
    return _sim.world.initialized


def get_name():
    """Return the node's name."""
    return _sim.world.node_name or "/unnamed"


get_caller_id = get_name


def get_namespace():
    """Return the node's namespace (always ``/``)."""
    return "/"


def get_node_uri():
    """Return a node URI (none exists in-process)."""
    return "http://127.0.0.1:0/"


def get_ros_root(required=False, env=None):
    """Return ROS_ROOT (not set in-process)."""
    return None


def get_master(env=os.environ):
    """Not available in-process."""
    raise ROSException("the in-process stand-in has no ROS master (use turtlesim2d grade --ros)")


def get_published_topics(namespace="/"):
    """Return the topics with a publisher: odom, /clock, /tf (the simulator), the script's."""
    world = _sim.world
    topics = [["/odom", "nav_msgs/Odometry"], ["/clock", "rosgraph_msgs/Clock"],
              ["/tf", "tf2_msgs/TFMessage"]]
    topics += [["/" + t, typ] for t, (typ, _) in world.published.items()]
    return [t for t in topics if t[0].startswith(namespace)]


def _resolve(name):
    name = str(name)
    if name.startswith("~"):
        return get_name() + "/" + name[1:]
    return "/" + name.lstrip("/")


def resolve_name(name, caller_id=None):
    """Resolve a name in the root namespace (``~name`` goes under the node), then remap it."""
    resolved = _resolve(name)
    return _sim.world.remaps.get(resolved, resolved)


def remap_name(name, caller_id=None, resolved=True):
    """Return ``name`` resolved and remapped (as rospy applies ``name:=other``)."""
    return resolve_name(name) if resolved else name


def myargv(argv=None):
    """Return ``argv`` without ROS remapping arguments (``name:=value``)."""
    argv = sys.argv if argv is None else argv
    return [a for a in argv if ":=" not in a]


# -- parameters ----------------------------------------------------------------------
class _Unspecified:
    pass


def _param_key(name):
    name = str(name)
    if name.startswith("~"):
        return name
    return "/" + name.lstrip("/")


def get_param(param_name, default=_Unspecified):
    """Return a parameter; only ``/use_sim_time`` exists unless the script set others."""
    world = _sim.world
    key = _param_key(param_name)
    if key == "/use_sim_time":
        return True
    if key in world.params:
        return world.params[key]
    if default is _Unspecified:
        raise KeyError(param_name)
    return default


get_param_cached = get_param


def set_param(param_name, param_value):
    """Set a parameter."""
    _sim.world.params[_param_key(param_name)] = param_value


def has_param(param_name):
    """Return True if the parameter exists."""
    key = _param_key(param_name)
    return key == "/use_sim_time" or key in _sim.world.params


def delete_param(param_name):
    """Delete a parameter (KeyError if it does not exist)."""
    del _sim.world.params[_param_key(param_name)]


def search_param(param_name):
    """Return the parameter's key if it exists, else None."""
    key = _param_key(param_name)
    return key if has_param(key) else None


def get_param_names():
    """Return the parameter names."""
    return ["/use_sim_time", *_sim.world.params]


# -- shutdown -------------------------------------------------------------------------
def is_shutdown():
    """Return True once rospy has shut down (at the time limit, or signal_shutdown())."""
    world = _sim.world
    world.touch()
    return world.shutdown_flag


def is_shutdown_requested():
    """Return True once shutdown has begun (hooks may still be running)."""
    world = _sim.world
    return world.in_shutdown or world.shutdown_flag


def signal_shutdown(reason):
    """Shut rospy down: run the on_shutdown hooks, then make is_shutdown() True."""
    _sim.world.signal_shutdown(reason)


def on_shutdown(h):
    """Register ``h()`` to run at shutdown."""
    _sim.world.add_shutdown_hook(h)


def spin():
    """Block until shutdown, delivering callbacks (simulated time runs meanwhile)."""
    world = _sim.world
    if not world.initialized:
        raise ROSInitException("client code must call rospy.init_node() first")
    try:
        world.sleep_until(_sim.INF)
    except KeyboardInterrupt:
        signal_shutdown("keyboard interrupt")


def wait_for_message(topic, topic_type, timeout=None):
    """Receive one message from ``topic`` (timeout in seconds of simulated time)."""
    from rospy.topics import Subscriber

    world = _sim.world
    box = []
    sub = Subscriber(topic, topic_type, box.append)
    try:
        if timeout is not None:
            if hasattr(timeout, "to_sec"):
                timeout = timeout.to_sec()
            wake = world.now_ns + round(float(timeout) * _sim.NS)
        else:
            wake = _sim.INF
        world.sleep_until(wake, predicate=lambda: bool(box))
        if not box and not world.shutdown_flag:
            raise ROSException(f"timeout exceeded while waiting for message on topic {topic}")
    finally:
        sub.unregister()
    if world.shutdown_flag:
        raise ROSInterruptException("rospy shutdown")
    return box[0]


# -- logging --------------------------------------------------------------------------
def _emit(level, msg, args):
    if level < _log_level:
        return
    if args:
        try:
            msg = msg % args
        except TypeError:
            msg = f"{msg} {args}"
    world = _sim.world
    stamp = world.ros_now_ns() / _sim.NS if world.link is not None else 0.0
    stream = sys.stdout if level <= INFO else sys.stderr
    print(f"[{_LEVEL_NAMES[level]}] [{stamp:.6f}]: {msg}", file=stream)


def logdebug(msg, *args, **kwargs):
    """Log at DEBUG (hidden unless init_node(log_level=rospy.DEBUG))."""
    _emit(DEBUG, msg, args)


def loginfo(msg, *args, **kwargs):
    """Log at INFO (stdout)."""
    _emit(INFO, msg, args)


def logwarn(msg, *args, **kwargs):
    """Log at WARN (stderr)."""
    _emit(WARN, msg, args)


def logerr(msg, *args, **kwargs):
    """Log at ERROR (stderr)."""
    _emit(ERROR, msg, args)


def logfatal(msg, *args, **kwargs):
    """Log at FATAL (stderr)."""
    _emit(FATAL, msg, args)


logout = loginfo
_throttle_last = {}
_once_seen = set()
_identical_last = {}


def _caller():
    f = sys._getframe(3)
    return (f.f_code.co_filename, f.f_lineno)


def _throttled(level, period, msg, args):
    key = _caller()
    now = _sim.world.ros_now_ns()
    last = _throttle_last.get(key)
    if last is None or now - last >= float(period) * _sim.NS:
        _throttle_last[key] = now
        _emit(level, msg, args)


def _once(level, msg, args):
    key = _caller()
    if key not in _once_seen:
        _once_seen.add(key)
        _emit(level, msg, args)


def _identical(level, period, msg, args):
    key = _caller()
    now = _sim.world.ros_now_ns()
    last = _identical_last.get(key)
    if last is None or last[1] != msg or now - last[0] >= float(period) * _sim.NS:
        _identical_last[key] = (now, msg)
        _emit(level, msg, args)


def logdebug_throttle(period, msg, *args, **kwargs):
    """Log at most once every ``period`` seconds."""
    _throttled(DEBUG, period, msg, args)


def loginfo_throttle(period, msg, *args, **kwargs):
    """Log at most once every ``period`` seconds."""
    _throttled(INFO, period, msg, args)


def logwarn_throttle(period, msg, *args, **kwargs):
    """Log at most once every ``period`` seconds."""
    _throttled(WARN, period, msg, args)


def logerr_throttle(period, msg, *args, **kwargs):
    """Log at most once every ``period`` seconds."""
    _throttled(ERROR, period, msg, args)


def logfatal_throttle(period, msg, *args, **kwargs):
    """Log at most once every ``period`` seconds."""
    _throttled(FATAL, period, msg, args)


def logdebug_once(msg, *args, **kwargs):
    """Log once."""
    _once(DEBUG, msg, args)


def loginfo_once(msg, *args, **kwargs):
    """Log once."""
    _once(INFO, msg, args)


def logwarn_once(msg, *args, **kwargs):
    """Log once."""
    _once(WARN, msg, args)


def logerr_once(msg, *args, **kwargs):
    """Log once."""
    _once(ERROR, msg, args)


def logfatal_once(msg, *args, **kwargs):
    """Log once."""
    _once(FATAL, msg, args)


def logdebug_throttle_identical(period, msg, *args, **kwargs):
    """Log unless the same message was logged less than ``period`` seconds ago."""
    _identical(DEBUG, period, msg, args)


def loginfo_throttle_identical(period, msg, *args, **kwargs):
    """Log unless the same message was logged less than ``period`` seconds ago."""
    _identical(INFO, period, msg, args)


def logwarn_throttle_identical(period, msg, *args, **kwargs):
    """Log unless the same message was logged less than ``period`` seconds ago."""
    _identical(WARN, period, msg, args)


def logerr_throttle_identical(period, msg, *args, **kwargs):
    """Log unless the same message was logged less than ``period`` seconds ago."""
    _identical(ERROR, period, msg, args)


def logfatal_throttle_identical(period, msg, *args, **kwargs):
    """Log unless the same message was logged less than ``period`` seconds ago."""
    _identical(FATAL, period, msg, args)
