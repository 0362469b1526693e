"""Stand-in for ``genpy``: the message base class and the ROS time primitives.

Same semantics as genpy 0.6 (ROS Noetic): integer seconds and nanoseconds in canonical
form, ``Time`` never negative, ``Time - Time`` is a ``Duration``, and messages with the
generated classes' constructor rules (all positional fields, or keywords with defaults).
"""

from __future__ import annotations

import numbers

__all__ = [
    "DeserializationError",
    "Duration",
    "Message",
    "MessageException",
    "SerializationError",
    "TVal",
    "Time",
]


class MessageException(Exception):
    """Base exception of message errors."""


class DeserializationError(MessageException):
    """A message could not be deserialized."""


class SerializationError(MessageException):
    """A message could not be serialized (a field holds a value of the wrong type)."""


def _canon(secs: int, nsecs: int) -> tuple[int, int]:
    over = nsecs // 1_000_000_000
    return secs + over, nsecs - over * 1_000_000_000


class TVal:
    """Base of :class:`Time` and :class:`Duration`: integer ``secs`` and ``nsecs``."""

    __slots__ = ["nsecs", "secs"]
    _slot_types = ("int32", "int32")

    def __init__(self, secs=0, nsecs=0):
        if not isinstance(secs, numbers.Integral):
            if nsecs != 0:
                raise ValueError("if secs is a float, nsecs cannot be set")
            float_secs = secs
            secs = int(float_secs)
            nsecs = int((float_secs - secs) * 1000000000)
        else:
            secs = int(secs)
            nsecs = int(nsecs)
        self.secs, self.nsecs = _canon(secs, nsecs)

    @classmethod
    def from_sec(cls, float_secs):
        """Build from seconds as a float."""
        secs = int(float_secs)
        nsecs = int((float_secs - secs) * 1000000000)
        return cls(secs, nsecs)

    def is_zero(self):
        """Return True if zero."""
        return self.secs == 0 and self.nsecs == 0

    def set(self, secs, nsecs):
        """Set the fields."""
        self.secs = secs
        self.nsecs = nsecs

    def canon(self):
        """Bring the fields to canonical form."""
        self.secs, self.nsecs = _canon(self.secs, self.nsecs)

    def to_sec(self):
        """Return the value in seconds (float)."""
        return float(self.secs) + float(self.nsecs) / 1e9

    def to_nsec(self):
        """Return the value in nanoseconds (int)."""
        return self.secs * 1000000000 + self.nsecs

    def __hash__(self):
        return hash((self.secs, self.nsecs))

    def __str__(self):
        return str(self.to_nsec())

    def __repr__(self):
        return f"genpy.TVal[{self.to_nsec()}]"

    def __bool__(self):
        return self.secs != 0 or self.nsecs != 0

    def _cmp(self, other):
        if not isinstance(other, TVal):
            raise TypeError("Cannot compare to non-TVal")
        a, b = self.to_nsec(), other.to_nsec()
        return (a > b) - (a < b)

    def __lt__(self, other):
        try:
            return self._cmp(other) < 0
        except TypeError:
            return NotImplemented

    def __le__(self, other):
        try:
            return self._cmp(other) <= 0
        except TypeError:
            return NotImplemented

    def __gt__(self, other):
        try:
            return self._cmp(other) > 0
        except TypeError:
            return NotImplemented

    def __ge__(self, other):
        try:
            return self._cmp(other) >= 0
        except TypeError:
            return NotImplemented

    def __ne__(self, other):
        return not self.__eq__(other)

    def __eq__(self, other):
        if not isinstance(other, TVal):
            return False
        return self.to_nsec() == other.to_nsec()


class Time(TVal):
    """A point in ROS time (never negative)."""

    __slots__ = []

    def __init__(self, secs=0, nsecs=0):
        super().__init__(secs, nsecs)
        if self.secs < 0:
            raise TypeError("time values must be positive")

    def __getstate__(self):
        return [self.secs, self.nsecs]

    def __setstate__(self, state):
        self.secs, self.nsecs = state

    def to_time(self):
        """Return the time in seconds (alias of ``to_sec``)."""
        return self.to_sec()

    def __hash__(self):
        return super().__hash__()

    def __repr__(self):
        return f"genpy.Time[{self.to_nsec()}]"

    def __add__(self, other):
        if not isinstance(other, Duration):
            return NotImplemented
        return self.__class__(self.secs + other.secs, self.nsecs + other.nsecs)

    __radd__ = __add__

    def __sub__(self, other):
        if isinstance(other, Time):
            return Duration(self.secs - other.secs, self.nsecs - other.nsecs)
        if isinstance(other, Duration):
            return self.__class__(self.secs - other.secs, self.nsecs - other.nsecs)
        return NotImplemented

    def _cmp(self, other):
        if not isinstance(other, Time):
            raise TypeError("cannot compare to non-Time")
        a, b = self.to_nsec(), other.to_nsec()
        return (a > b) - (a < b)

    def __eq__(self, other):
        if not isinstance(other, Time):
            return False
        return self.secs == other.secs and self.nsecs == other.nsecs


class Duration(TVal):
    """A span of ROS time (may be negative)."""

    __slots__ = []

    def __getstate__(self):
        return [self.secs, self.nsecs]

    def __setstate__(self, state):
        self.secs, self.nsecs = state

    def __hash__(self):
        return super().__hash__()

    def __repr__(self):
        return f"genpy.Duration[{self.to_nsec()}]"

    def __neg__(self):
        return self.__class__(-self.secs, -self.nsecs)

    def __abs__(self):
        return self if self.secs >= 0 else self.__neg__()

    def __add__(self, other):
        if isinstance(other, Duration):
            return self.__class__(self.secs + other.secs, self.nsecs + other.nsecs)
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other):
        if not isinstance(other, Duration):
            return NotImplemented
        return self.__class__(self.secs - other.secs, self.nsecs - other.nsecs)

    def __mul__(self, val):
        if isinstance(val, numbers.Integral):
            return self.__class__(self.secs * val, self.nsecs * val)
        if isinstance(val, numbers.Real):
            return self.__class__.from_sec(self.to_sec() * val)
        return NotImplemented

    __rmul__ = __mul__

    def __floordiv__(self, val):
        if isinstance(val, numbers.Real):
            return self.__class__.from_sec(self.to_sec() // val)
        if isinstance(val, Duration):
            return int(self.to_sec() // val.to_sec())
        return NotImplemented

    def __truediv__(self, val):
        if isinstance(val, numbers.Real):
            return self.__class__.from_sec(self.to_sec() / val)
        if isinstance(val, Duration):
            return self.to_sec() / val.to_sec()
        return NotImplemented

    def __mod__(self, val):
        if isinstance(val, Duration):
            return self.__class__.from_sec(self.to_sec() % val.to_sec())
        return NotImplemented

    def __divmod__(self, val):
        if isinstance(val, Duration):
            q, r = divmod(self.to_sec(), val.to_sec())
            return int(q), self.__class__.from_sec(r)
        return NotImplemented

    def _cmp(self, other):
        if not isinstance(other, Duration):
            raise TypeError("Cannot compare to non-Duration")
        a, b = self.to_nsec(), other.to_nsec()
        return (a > b) - (a < b)

    def __eq__(self, other):
        if not isinstance(other, Duration):
            return False
        return self.secs == other.secs and self.nsecs == other.nsecs


# -- messages ------------------------------------------------------------------------
_NUMERIC = {
    "float32", "float64", "int8", "int16", "int32", "int64", "uint8", "uint16", "uint32",
    "uint64", "byte", "char",
}


def _default(slot_type: str):
    """Default value of a field, as the generated classes assign it."""
    if slot_type.endswith("]"):
        base, _, size = slot_type[:-1].partition("[")
        if size:
            n = int(size)
            if base in ("float32", "float64"):
                return [0.0] * n
            if base in _NUMERIC or base == "bool":
                return [0] * n
            return [_default(base) for _ in range(n)]
        return []
    if slot_type in ("float32", "float64"):
        return 0.0
    if slot_type in _NUMERIC:
        return 0
    if slot_type == "bool":
        return False
    if slot_type == "string":
        return ""
    if slot_type == "time":
        return Time()
    if slot_type == "duration":
        return Duration()
    return _registry[slot_type]()


_registry: dict[str, type] = {}


def _strify(val, indent: str = "") -> str:
    """YAML-like text of a value, as ``genpy.message.strify_message`` writes it."""
    if isinstance(val, bool | int | float):
        return str(val)
    if isinstance(val, str):
        return repr(val) if val else "''"
    if isinstance(val, TVal):
        return f"\n{indent}secs: {val.secs}\n{indent}nsecs: {val.nsecs:9d}"
    if isinstance(val, list | tuple):
        if not val:
            return "[]"
        if isinstance(val[0], bool | int | float):
            return str(list(val))
        pref, indent = indent + "- ", indent + "  "
        return "\n" + "\n".join(pref + _strify(v, indent) for v in val)
    if isinstance(val, Message):
        ni = "  " + indent
        vals = "\n".join(
            f"{indent}{f}: {_strify(getattr(val, f, None), ni)}" for f in val.__slots__
        )
        return "\n" + vals if indent else vals
    return str(val)


class Message:
    """Base class of the message classes, with genpy's constructor rules."""

    __slots__ = []
    _type = ""
    _md5sum = "*"
    _has_header = False
    _slot_types: tuple[str, ...] | list[str] = ()
    _full_text = ""

    def __init__(self, *args, **kwds):
        if args and kwds:
            raise TypeError("Message constructor may only use args OR keywords, not both")
        slots = self.__slots__
        if args:
            if len(args) != len(slots):
                raise TypeError(
                    f"Invalid number of arguments, args should be {slots!s} args are{args!s}"
                )
            for k, v in zip(slots, args, strict=True):
                setattr(self, k, v)
        else:
            for k in kwds:
                if k not in slots:
                    raise AttributeError(f"{k} is not an attribute of {self.__class__.__name__}")
            for k in slots:
                setattr(self, k, kwds.get(k))
        for k, t in zip(slots, self._slot_types, strict=True):
            if getattr(self, k) is None:
                setattr(self, k, _default(t))

    def __getstate__(self):
        return [getattr(self, x) for x in self.__slots__]

    def __setstate__(self, state):
        for x, val in zip(self.__slots__, state, strict=False):
            setattr(self, x, val)

    def _get_types(self):
        return self._slot_types

    def __repr__(self):
        return _strify(self)

    __str__ = __repr__

    def __eq__(self, other):
        if not isinstance(other, self.__class__):
            return False
        for f in self.__slots__:
            v1, v2 = getattr(self, f, None), getattr(other, f, None)
            if isinstance(v1, list | tuple) and isinstance(v2, list | tuple):
                if tuple(v1) != tuple(v2):
                    return False
            elif not v1 == v2:
                return False
        return True

    def __ne__(self, other):
        return not self == other

    __hash__ = None


def make_message(module: str, name: str, fields: list[tuple[str, str]], header: bool = False):
    """Create a message class ``module/name`` with ``fields`` [(name, type), ...].

    Parameters
    ----------
    module : str
        Package of the message, e.g. ``"geometry_msgs"``.
    name : str
        Message name, e.g. ``"Twist"``.
    fields : list of (str, str)
        Field names and ROS types in .msg order (nested types as ``pkg/Name``).
    header : bool
        True if the message starts with a ``std_msgs/Header``.

    Returns
    -------
    type
        The class, registered for nested defaults.
    """
    cls = type(
        name,
        (Message,),
        {
            "__slots__": [f for f, _ in fields],
            "_slot_types": [t for _, t in fields],
            "_type": f"{module}/{name}",
            "_has_header": header,
            "__module__": f"{module}.msg",
            "__doc__": f"``{module}/{name}``: " + ", ".join(f"{t} {f}" for f, t in fields),
        },
    )
    _registry[f"{module}/{name}"] = cls
    return cls
