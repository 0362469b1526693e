"""The kit's exception for bad input.

Every check of user input raises :class:`InputError` with a message that names the problem
and says what to do; the command line turns it into a one-line message and exit status 2.
"""

from __future__ import annotations


class InputError(ValueError):
    """Input the kit cannot use: a bad gain, file, waypoint list or option.

    The message names the problem and what to do about it.
    """
