"""Angle wrapping: the fix for the odometry heading's jump at +-pi (seed 4.5 iv).

The odometry yaw lives in [-pi, pi). When the robot turns counter-clockwise past the negative
x axis it jumps from +pi to -pi; a heading error computed as a plain difference then jumps by
2 pi and a PD controller spins the robot the long way round. Wrapping the *error* into
[-pi, pi) makes the controller always turn the short way.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
import numpy.typing as npt

__all__ = ["angle_difference", "wrap_angle"]

_TWO_PI = 2.0 * math.pi


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: npt.ArrayLike) -> np.ndarray: ...


def wrap_angle(angle: float | npt.ArrayLike) -> float | np.ndarray:
    """Wrap an angle into the half-open interval [-pi, pi).

    Uses the IEEE remainder, which is exact: ``wrap_angle(math.pi)`` is ``-math.pi``, an odd
    multiple of pi maps to -pi and an even one to 0, and no input returns +pi.

    Parameters
    ----------
    angle : float or array_like
        Angle(s) in radians.

    Returns
    -------
    float or numpy.ndarray
        The wrapped angle(s), of the same kind as the input.

    Raises
    ------
    ValueError
        If an angle is NaN or infinite: such a heading has no direction, and passing it on
        would make the controller command NaN.

    Examples
    --------
    >>> wrap_angle(math.pi)
    -3.141592653589793
    >>> wrap_angle(3 * math.pi / 2)
    -1.5707963267948966
    >>> wrap_angle(-math.pi / 2)
    -1.5707963267948966
    >>> wrap_angle([0.0, 2 * math.pi, 7.0])
    array([0.        , 0.        , 0.71681469])
    """
    if isinstance(angle, (float, int)):  # a tuple: cheaper than a union on this hot path
        a = float(angle)
        if not math.isfinite(a):
            raise ValueError(
                f"cannot wrap a non-finite angle ({a}): check the odometry or setpoint"
            )
        r = math.remainder(a, _TWO_PI)
        return r - _TWO_PI if r >= math.pi else r
    a = np.asarray(angle, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError(
            "cannot wrap non-finite angles (NaN or inf): check the odometry or setpoint"
        )
    # np.remainder is a floor modulo; with the correction it agrees with the scalar path.
    r = np.remainder(a + math.pi, _TWO_PI) - math.pi
    r = np.where(r >= math.pi, r - _TWO_PI, r)
    return r + 0.0  # no negative zeros


def angle_difference(target: float, current: float) -> float:
    """Return the signed shortest rotation from ``current`` to ``target``, in [-pi, pi).

    Parameters
    ----------
    target, current : float
        Headings (rad).

    Returns
    -------
    float
        ``wrap_angle(target - current)`` (rad); positive means turn counter-clockwise.

    Examples
    --------
    >>> round(angle_difference(-3.0, 3.0), 6)
    0.283185
    """
    return wrap_angle(target - current)
