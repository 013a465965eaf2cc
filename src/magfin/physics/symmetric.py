"""The symmetric design of the paper: two equal magnets at -x0 and +x0 (paper section 3)."""

from __future__ import annotations

from magfin.core.errors import check_finite
from magfin.physics.model import Model


def symmetric_model(c: float, k: float, x0: float, *, alpha: float = 4.0, gamma: float = 0.0,
                    bias: float = 0.0) -> Model:
    """Two equal magnets of constant ``c`` (N m^alpha kg^-1) at ``-x0`` and ``+x0`` (m).

    Parameters
    ----------
    c : float, N m^alpha kg^-1
        Constant of each magnet per unit mass; > 0 attracts.
    k : float, s^-2
        Stiffness per unit mass; > 0.
    x0 : float, m
        Distance of each magnet from the fin's rest position; > 0.
    alpha : float
        Exponent of the dipole force law (dimensionless, 4 in the paper); > 1.
    gamma : float, s^-1
        Damping per unit mass; >= 0.
    bias : float, N m^alpha kg^-1
        Constant solenoid term b = c_s I (see :class:`~magfin.physics.model.Model`).

    Returns
    -------
    Model

    Examples
    --------
    >>> m = symmetric_model(c=1e-7, k=400.0, x0=0.01)
    >>> m.positions, m.is_symmetric
    ((-0.01, 0.01), True)
    """
    x0 = check_finite("x0", x0, positive=True, unit="m")
    return Model(k=k, c=(c, c), positions=(-x0, x0), alpha=alpha, gamma=gamma, bias=bias)
