"""Physical constants magfin uses, SI, and the few defaults the command line shows before it loads
anything heavy (kept here so that ``import magfin`` and ``magfin --help`` load no scipy)."""

#: Vacuum permeability mu_0 (N A^-2 = T m A^-1), CODATA 2022 (the value of
#: ``scipy.constants.mu_0``; tests/test_design.py checks they agree).
MU_0 = 1.25663706127e-6

#: Standard acceleration of gravity g_n (m s^-2), exact by definition (3rd CGPM, 1901; the value
#: of ``scipy.constants.g``, checked in tests/test_design.py). Kept here so that no module needs
#: ``scipy.constants``, whose import costs a cold process ~0.08 CPU-s.
STANDARD_GRAVITY = 9.80665

#: The reference amplitude (m) of the closed loop, which the paper does not state: 2 mm (57 % of
#: the paper design's saddle distance 3.48 mm), so that the farthest start, 1.25 A = 2.5 mm, stays
#: inside the well (:data:`magfin.control.reference.DEFAULT_AMPLITUDE`).
DEFAULT_AMPLITUDE = 2e-3
