"""The children of rigid bodies: their rigid placement and velocity, and their load on the body."""

from __future__ import annotations

from ...physics.compile import inline
from .neighbours import wrap_coordinate


@inline
def child_offset(c, body, ref, Q):
    """A child's offset from its body's centre in the lab frame, Q_B r0_c."""
    B = body[c]
    r0 = ref[0, c]
    r1 = ref[1, c]
    r2 = ref[2, c]
    return (
        Q[B, 0, 0] * r0 + Q[B, 0, 1] * r1 + Q[B, 0, 2] * r2,
        Q[B, 1, 0] * r0 + Q[B, 1, 1] * r1 + Q[B, 1, 2] * r2,
        Q[B, 2, 0] * r0 + Q[B, 2, 1] * r1 + Q[B, 2, 2] * r2,
    )


def child_velocity_particle(c, out, body, ref, Q, V, omega):
    """out_c = V_B + omega_B x r_c: a child moves with its body (nothing for a fluid particle)."""
    if body[c] < 0:
        return
    B = body[c]
    rx, ry, rz = child_offset(c, body, ref, Q)
    out[0, c] = V[0, B] + (omega[1, B] * rz - omega[2, B] * ry)
    out[1, c] = V[1, B] + (omega[2, B] * rx - omega[0, B] * rz)
    out[2, c] = V[2, B] + (omega[0, B] * ry - omega[1, B] * rx)


def child_place_particle(c, pos, vel, body, ref, Q, X, V, omega, dim, lo, length, periodic):
    """A child's position X_B + r_c (wrapped on periodic axes) and velocity from its body's."""
    if body[c] < 0:
        return
    B = body[c]
    r = child_offset(c, body, ref, Q)
    for d in range(3):
        x = X[d, B] + r[d]
        if d < dim and periodic[d]:
            x = wrap_coordinate(x, lo[d], length[d])
        pos[d, c] = x
    child_velocity_particle(c, vel, body, ref, Q, V, omega)


def child_load(c, body, ref, Q, m, acc, gx, gy, gz):
    """The force m_c (a_c - g) the fluid puts on a child and its torque r_c x f about the body's
    centre (the body force is the body's own, not the fluid's)."""
    rx, ry, rz = child_offset(c, body, ref, Q)
    fx = m[c] * (acc[0, c] - gx)
    fy = m[c] * (acc[1, c] - gy)
    fz = m[c] * (acc[2, c] - gz)
    return fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx
