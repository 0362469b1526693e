"""``rospy.msg``: AnyMsg and the publish() argument rule."""

import genpy

__all__ = ["AnyMsg", "args_kwds_to_message"]


class AnyMsg(genpy.Message):
    """Message class matching any type."""

    _md5sum = "*"
    _type = "*"
    __slots__ = []


def args_kwds_to_message(data_class, args, kwds):
    """Return the message that ``publish(*args, **kwds)`` sends, as rospy builds it."""
    if args and kwds:
        raise TypeError("publish() can be called with arguments or keywords, but not both.")
    if kwds:
        return data_class(**kwds)
    if len(args) == 1:
        arg = args[0]
        if hasattr(arg, "_md5sum") and (
            getattr(arg, "_type", None) == data_class._type or isinstance(arg, AnyMsg)
        ):
            return arg
        if isinstance(arg, genpy.Message):
            if len(data_class._slot_types) == 0:
                raise TypeError(f"expected [] but got [{arg._type}]")
            if arg._type != data_class._slot_types[0]:
                raise TypeError(f"expected [{data_class._slot_types[0]}] but got [{arg._type}]")
            return data_class(arg)
        return data_class(*args)
    return data_class(*args)
