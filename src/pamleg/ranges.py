"""The ranges of values pamleg accepts from a user, where its arithmetic is meaningful.

Each range is generous for any real PAM-driven leg and well inside the range
of IEEE doubles over which the formulas keep their precision: a value outside
it is refused up front with the range in the message (``docs/cli.md`` lists
them), rather than computed into an overflow, a NaN or rounding noise.

Every constant is a :class:`Range`; :meth:`Range.check` returns the value or
raises :class:`ValueError` with one line saying the range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ANGLE_DEG", "JOINT_STIFFNESS", "PRESSURE_MPA", "Range", "SCHEDULE_ANGLE_DEG",
           "SEMI_AXIS", "TORQUE_WEIGHT", "RATIO", "POSTURE_DEG"]


@dataclass(frozen=True)
class Range:
    """A closed interval ``[lo, hi]`` in `unit`, with why it ends where it does.

    Attributes
    ----------
    lo, hi : float
    unit : str
        Printed after the numbers (``''`` for dimensionless).
    why : str
        One phrase for the documentation.
    """

    lo: float
    hi: float
    unit: str
    why: str

    def text(self) -> str:
        """The range as printed in messages, e.g. ``'[0.0001, 10] m'``.

        Returns
        -------
        str
        """
        unit = f" {self.unit}" if self.unit else ""
        return f"[{self.lo:g}, {self.hi:g}]{unit}"

    def check(self, value: float) -> float:
        """`value` if it is finite and inside the range.

        Parameters
        ----------
        value : float

        Returns
        -------
        float

        Raises
        ------
        ValueError
            With the range in the message.
        """
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"must be finite, got {value!r}")
        if not self.lo <= value <= self.hi:
            raise ValueError(f"must be within {self.text()}, got {value:g}")
        return value


#: Semi-axes a, b of the Eq. (20) ellipse: foot stiffness 1e-2 .. 1e8 N/m per unit scale.
SEMI_AXIS = Range(1e-4, 10.0, "m", "0.1 mm to 10 m: principal foot stiffness 1/a^2 from "
                  "1e-2 to 1e8 N/m, far beyond any leg, and no overflow in a^-2 products")
#: The ellipse angle theta_e of Eq. (17)/(20); the ellipse repeats every 180 deg.
ANGLE_DEG = Range(-360.0, 360.0, "deg", "one turn either way; beyond it cos/sin of the "
                  "angle lose the digits that set the ellipse")
#: The angle column of a schedule CSV.
SCHEDULE_ANGLE_DEG = ANGLE_DEG
#: Joint stiffness given on the command line.
JOINT_STIFFNESS = Range(1e-6, 1e6, "N m/rad", "below 1e-6 N m/rad the foot ellipse's axes "
                        "exceed 1 km and come from rounding; above 1e6 no PAM leg is that stiff")
#: Muscle pressures given on the command line (states flag those outside 0..p_max).
PRESSURE_MPA = Range(-10.0, 10.0, "MPa", "ten times a DMSP's p_max either way; a pressure "
                     "outside 0..p_max is evaluated and flagged by its state")
#: Any posture, even with --ignore-limits.
POSTURE_DEG = Range(-360.0, 360.0, "deg", "one turn either way")
#: Weight of foot force against foot stiffness in the torque plan.
TORQUE_WEIGHT = Range(1e-6, 1e6, "1/m", "twelve decades around 1")
#: Largest a/b of a realisable-set grid.
RATIO = Range(1.0, 100.0, "", "a/b from 1 (a circle) to 100")
