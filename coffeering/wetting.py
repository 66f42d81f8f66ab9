"""The wall-attraction factor of a contact angle: the image cohesion's Young relation.

Contact-angle hysteresis by wettability (wall.contact_line: hysteresis, ``pinning:
wettability``) needs the factor w whose drop rests at a given angle: the receding angle's on the
wetted footprint, the advancing angle's on the dry wall.  The wall's attraction is the fluid's own
cohesion with its mirror images, scaled by w (docs/model.md §4), so its work of adhesion is w
times that of a mirror: at w = 1 the wall is a symmetry plane and the drop half a free one
(90 degrees), so a mirror's work of adhesion is gamma (Young–Dupré: W = gamma (1 + cos theta)), and
w's is w gamma.  Hence, in the mean-field, sharp-interface limit,

    cos theta_Y = w - 1,   w = 1 + cos theta_Y,

from w = 0 (no attraction, 180 degrees) to w = 2 (complete wetting).  What it leaves out: the
liquid's density near the wall also changes with w, and the wall's short repulsion.  Measured
against it (isothermal 2D drops at T = 0.6, D = 8; docs/user-guide.md, "Wettability"), the two
angle measures of this code bracket it: at w = 1.5 the fitted angle reads 43.5-47 degrees and the
cap angle 62-63 (the relation: 60), at w = 1.8 24 and 47 (37).  It holds at every temperature in
this limit (w scales the same cohesion that makes gamma).
"""

from __future__ import annotations

import math


def factor_for_angle(theta_deg: float) -> float:
    """The wall factor w = 1 + cos(theta) whose drop rests at theta_deg (degrees, 0 < theta < 180)."""
    if not (0.0 < theta_deg < 180.0):
        raise ValueError(f"{theta_deg:g} degrees is not a contact angle (0 < theta < 180)")
    return 1.0 + math.cos(math.radians(theta_deg))


def angle_for_factor(w: float) -> float:
    """The contact angle (degrees) of a wall factor w by the same relation (0 for w >= 2, 180 for w <= 0)."""
    return math.degrees(math.acos(min(1.0, max(-1.0, w - 1.0))))
