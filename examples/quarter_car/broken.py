"""A deliberately wrong multibody model: the sprung mass 2 % heavy.

Everything is the real `quarter_car.mbs` model except that the sprung body gets
1.02 m_s: the kind of slip (a wrong unit, a forgotten payload) a verification ladder
must catch. Its `parameters` are the real ones, so it looks right from outside; only
its output is off (here by about 1 % of the RMS at the nominal point, far above the two
correct models' agreement).

    >>> from quarter_car.broken import heavy_body
    >>> heavy_body.masses({"m_s": 400.0, "m_u": 45.0})
    (408.0, 45.0)
"""

from __future__ import annotations

from .mbs import QuarterCarMBS

MASS_ERROR = 1.02  # the sprung mass the body gets, relative to the parameter's


class HeavyBody(QuarterCarMBS):
    """`QuarterCarMBS` with the sprung mass MASS_ERROR times too heavy (a planted bug).

    Parameters
    ----------
    As `quarter_car.mbs.QuarterCarMBS` (h, t_end, dt, rms_t_start, gravity).

    Example
    -------
    >>> HeavyBody().masses({"m_s": 400.0, "m_u": 45.0})
    (408.0, 45.0)
    """

    def masses(self, p: dict) -> tuple[float, float]:
        """(MASS_ERROR * m_s, m_u) in kg: the planted error.

        Parameters
        ----------
        p : dict
            All parameters.

        Returns
        -------
        (float, float)
            The (wrong) sprung mass and the unsprung mass.

        Example
        -------
        See the class.
        """
        return MASS_ERROR * p["m_s"], p["m_u"]


heavy_body = HeavyBody()
