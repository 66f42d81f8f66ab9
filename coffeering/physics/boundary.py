"""The heated wall's mirror images and the open top's bookkeeping (docs/model.md §4).

Heated wall.  A fluid particle a near the wall plane y = y_w (y: the wall-normal axis) meets
the image b' of every fluid particle b near it: the position R x_b, reflected through the
plane (R: y -> 2 y_w - y), with b's mass, density and smoothing length.  The pair separation is
x_a - R x_b = R (R x_a - x_b), so the backends find images by searching the ordinary cell list
around the reflected point R x_a and flipping the normal component of each separation.  The
images are the study's mirror particles (no-slip, impermeable, held at T_w):

  velocity    v_b' = -v_b in the strain rate (no slip: the wall plane is at rest);
  stress      S_b' = 2 s_b I - R S_b R: the same pressure, the viscous part reversed with the
              velocity (exact for the shear a no-slip wall carries, where only d v_t / d n is
              non-zero);
  temperature T_b' = 2 T_w - T_b, so the wall plane sits at T_w;
  cohesion    scaled by the wall-attraction factor w (wettability): w = 1 makes the wall a
              symmetry plane (a 90 degree contact angle), w > 1 wets, w < 1 repels.

  The energy rate of a wall pair uses the geometric image velocity R v_b, the velocity with
  which x_a - R x_b actually changes: with it the pressure of the images does no net work
  (the sum over the pairs (a, b') and (b, a') vanishes), as a wall at rest must; what is left
  (viscous friction) is booked as wall work.  A short repulsion (wall_repulsion) keeps every
  particle out of the wall.

Open top (Tafuni et al. 2018).  Above the plane lies a buffer layer of real particles whose
density, temperature and velocity are the fluid's at the plane (Shepard interpolation: zero
normal gradient); they move with that velocity and push on the fluid like any neighbour.  A
fluid particle that crosses the plane becomes a buffer particle (it has left the box), a buffer
particle that crosses inwards becomes fluid (it has entered), and buffer particles beyond the
layer are deleted.  Mirror images are no use here: an image approaches as its particle leaves,
so they compress the fluid at the plane and act as a wall.
"""

import math

from .params import IMG_WALL


def mirror_coordinate(y, y_plane):
    """R y = 2 y_p - y: the reflection of a normal coordinate through the plane y_p."""
    return 2.0 * y_plane - y


def mirror_tensor(S, axis):
    """R S R for a symmetric tensor (xx, yy, zz, xy, xz, yz) reflected through a plane normal
    to ``axis``: the components with exactly one index on the axis change sign."""
    if axis == 0:
        return (S[0], S[1], S[2], -S[3], -S[4], S[5])
    if axis == 1:
        return (S[0], S[1], S[2], -S[3], S[4], -S[5])
    return (S[0], S[1], S[2], S[3], -S[4], -S[5])


def image_stress(S, s_iso, axis, img):
    """Stress S = M/rho^2 of a wall image, 2 s I - R S R with s the isotropic (pressure) part of
    S (see the module doc); R S R for a plain mirror (img != IMG_WALL)."""
    R = mirror_tensor(S, axis)
    if img == IMG_WALL:
        t = 2.0 * s_iso
        return (t - R[0], t - R[1], t - R[2], -R[3], -R[4], -R[5])
    return R


def wall_repulsion(y, r0, D):
    """Acceleration away from the wall of a particle at height y above it (Monaghan 1994):

        a = (D / y) [(r0 / y)^12 - (r0 / y)^4]   for y < r0, else 0.

    The mirror images alone keep the fluid out only through the density they add, and where
    the wall attracts more than a symmetry plane (w > 1) a particle at the contact line is
    pulled through.  This short repulsion, zero at r0 (half the liquid spacing: where the first
    lattice layer sits) and rising steeply below it, makes the wall impermeable without
    touching the fluid above r0.  Its work is booked as wall work.
    """
    if y >= r0:
        return 0.0
    if y < 1e-3 * r0:
        y = 1e-3 * r0  # guard: finite at the plane (a particle there is already an error)
    q = r0 / y
    q4 = q * q * q * q
    return (D / y) * (q4 * q4 * q4 - q4)


def wall_image_temperature(T_wall, T_b):
    """T_b' = 2 T_w - T_b: the linear profile through the images puts the wall plane at T_w."""
    return 2.0 * T_wall - T_b


def removal_energy(m, e, v2, rho_lr, self_lr, alpha):
    """Energy a particle takes out of the box when it leaves (open top); the same expression
    with the particle's values is what one brings in when it enters.

    The cohesive energy of the box is -alpha sum_a m_a rho~_a (rho~ summed over the box's
    particles and their wall images), a pair potential that counts each pair once from each
    side.  Removing particle c lowers the box energy by its thermal and kinetic energy and by
    twice its share of the pair potential, less its self terms (which appear once):

        dE = m_c (e_c + |v_c|^2 / 2) - alpha m_c (2 rho~_c - s_c),

    with s_c the self and own-image terms of rho~_c (``self_lr``: m_c W(0, H) + w m_c
    W(|x_c - R x_c|, H)).  Exact for a fixed H (tests/test_open_top.py); several particles
    leaving at once need their mutual pairs counted once more (coffeering.boundaries).
    """
    return m * (e + 0.5 * v2) - alpha * m * (2.0 * rho_lr - self_lr)


def removal_energy_own(m, e, v2, rho_lr, sigma, alpha):
    """removal_energy where each particle's cohesive sum has its own range (the variational
    mode's rho~_a at H_a): the box's cohesive energy -alpha sum_a m_a rho~_a is then the pair
    potential of the symmetrised kernel (K_a(b) + K_b(a))/2, and removing particle c lowers it
    by its own sum and by what it gives the others,

        dE = m_c (e_c + |v_c|^2 / 2) - alpha m_c (rho~_c + sigma_c),
        sigma_c = sum_{b != c} m_b K_b(c)   (c in b's rho~, at b's range H_b).

    With one range for all, sigma_c = rho~_c - s_c and this is removal_energy.  The difference is
    not small: a sparse vapour particle at the top reaches the liquid with its range while the
    liquid's ranges do not reach it (in the latent-heat film sigma_c was rho~_c / 14)."""
    return m * (e + 0.5 * v2) - alpha * m * (rho_lr + sigma)


def noslip_factor(d_a, d_b, beta_max):
    """No-slip extrapolation across a rigid body's surface (Morris, Fox & Zhu 1997).

    A fluid particle a at distance d_a outside the surface sees a child b at depth d_b inside it
    with the velocity that continues a's velocity linearly through the surface to zero relative
    to the body, v_b' = v_w - (d_b / d_a)(v_a - v_w), so the pair's velocity difference is

        v_a - v_b' = beta (v_a - v_w),   beta = min(beta_max, 1 + d_b / d_a).

    The cap (beta_max, 1.5 in Morris et al.) keeps a particle that comes very close to the
    surface from seeing a diverging shear.  Because a's own velocity enters every one of its
    pairs with the children, a particle that slides along the surface feels the shear it makes
    (Adami's Shepard-averaged wall velocity does not: a first layer sliding against a slower
    second one is then a zero-energy mode of the two-step viscous operator)."""
    if d_a <= 0.0:
        return beta_max
    beta = 1.0 + d_b / d_a
    if beta > beta_max:
        return beta_max
    return beta


def wall_factor_patch(xi, radius, w_in, w_out, width):
    """A wettability patch (chemical pinning): the wall-attraction factor at distance xi from the
    patch's centre in the wall plane,

        w(xi) = w_out + (w_in - w_out) (1 + tanh((R_p - xi) / delta)) / 2,

    a smooth step of width delta (w_in inside, w_out outside), and dw/dxi.  Smooth so that the
    image cohesion stays a potential whose gradient (the pair's force, passes.image_pair_factor)
    is finite: the fluid's energy is then conserved across the step, which a sharp step would
    break by an impulse at every crossing.  Returns (w, dw/dxi)."""
    s = (radius - xi) / width
    if s > 20.0:
        return w_in, 0.0
    if s < -20.0:
        return w_out, 0.0
    t = math.tanh(s)
    return w_out + (w_in - w_out) * 0.5 * (1.0 + t), -(w_in - w_out) * 0.5 * (1.0 - t * t) / width
