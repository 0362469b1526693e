"""The seed's discrete PD ``Controller`` (section 4.5 ix), completed, and its heading variant.

The seed's update law, with the sample time merged into ``Kd`` (4.5 viii)::

    u[k] = Kp e[k] + Kd (e[k] - e[k-1]),    e[k] = set_point - current_value

:class:`Controller` keeps the seed's API exactly (``Controller(P, D, set_point)``, ``update``,
``setPoint``, ``setPD``, the attributes ``Kp``, ``Kd``, ``set_point``, ``previous_error``), so
a student's class and this one are interchangeable. :class:`HeadingController` is the same
law with the error wrapped into [-pi, pi), which is what makes it work on a heading.
"""

from __future__ import annotations

import math

from turtlesim2d.angles import wrap_angle
from turtlesim2d.errors import InputError

__all__ = ["Controller", "HeadingController", "wrap_angle"]


def _finite(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, not {value!r}") from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be finite, not {number}")
    return number


class Controller:
    """Discrete PD controller with the per-tick derivative of the assignment.

    Parameters
    ----------
    P : float, optional
        Proportional gain ``Kp``.
    D : float, optional
        Derivative gain ``Kd`` per tick (the sample time is merged into it).
    set_point : float, optional
        Reference value.

    Examples
    --------
    >>> pd = Controller(P=2.0, D=0.5, set_point=1.0)
    >>> pd.update(0.0)   # e = 1: 2*1 + 0.5*(1 - 0)
    2.5
    >>> pd.update(0.5)   # e = 0.5: 2*0.5 + 0.5*(0.5 - 1)
    0.75
    """

    def __init__(self, P: float = 0.0, D: float = 0.0, set_point: float = 0) -> None:
        self.Kp = _finite("gain P", P)
        self.Kd = _finite("gain D", D)
        self.set_point = _finite("set_point", set_point)
        self.previous_error = 0.0

    def error(self, current_value: float) -> float:
        """Return the error ``set_point - current_value``.

        Parameters
        ----------
        current_value : float
            The measured value.

        Returns
        -------
        float
            The control error.
        """
        return self.set_point - current_value

    def update(self, current_value: float) -> float:
        """Compute the control output for a new measurement.

        Parameters
        ----------
        current_value : float
            The measured value.

        Returns
        -------
        float
            ``Kp e + Kd (e - e_prev)``; the error is remembered for the next call.
        """
        error = self.error(current_value)
        P_term = self.Kp * error
        D_term = self.Kd * (error - self.previous_error)
        self.previous_error = error
        return P_term + D_term

    def setPoint(self, set_point: float) -> None:
        """Set a new reference and forget the previous error, as the seed does.

        Parameters
        ----------
        set_point : float
            The new reference.
        """
        self.set_point = _finite("set_point", set_point)
        self.previous_error = 0

    def setPD(self, P: float = 0.0, D: float = 0.0) -> None:
        """Set new gains.

        Parameters
        ----------
        P : float, optional
            Proportional gain.
        D : float, optional
            Derivative gain per tick.
        """
        self.Kp = _finite("gain P", P)
        self.Kd = _finite("gain D", D)


class HeadingController(Controller):
    """The seed's PD on a heading: the error is wrapped into [-pi, pi).

    Without the wrap, a robot heading at +3.1 rad asked for -3.1 rad sees an error of
    -6.2 rad and turns almost a full circle the wrong way (seed 4.5 iv).

    Parameters
    ----------
    P : float, optional
        Proportional gain ``Kp`` (rad/s per rad).
    D : float, optional
        Derivative gain ``Kd`` per tick.
    set_point : float, optional
        Desired heading (rad).

    Examples
    --------
    >>> pd = HeadingController(P=1.0, D=0.0, set_point=-3.1)
    >>> round(pd.update(3.1), 4)   # turn +0.0832 rad (left), not -6.2 rad
    0.0832
    """

    def error(self, current_value: float) -> float:
        """Return the wrapped heading error ``wrap_angle(set_point - current_value)``.

        Parameters
        ----------
        current_value : float
            The measured heading (rad).

        Returns
        -------
        float
            The error in [-pi, pi) (rad).
        """
        return wrap_angle(self.set_point - current_value)
