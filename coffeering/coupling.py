"""The rigid bodies' coupling to the fluid inside a step (docs/model.md §5), as one object the
step calls at fixed points: after each half kick, after the drift, after the prediction, after
the rates (the children's force and torque reduced onto their bodies) and in the books.  A case
without bodies gets :class:`NoBodies`, whose every hook does nothing, so the step has no
branches on whether bodies exist.  While the initial state relaxes the bodies stay put (their
children are still moved with them)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .state import State


class NoBodies:
    """No rigid bodies: every hook is a no-op."""

    bodies = None

    def after_kick(self, st: State, dt: float, g, relaxing: bool, final: bool = False) -> None:
        pass

    def after_drift(self, st: State, dt: float, relaxing: bool) -> None:
        pass

    def after_predict(self, st: State, dt: float, g, relaxing: bool) -> None:
        pass

    def after_rates(self, st: State, g) -> None:
        pass

    def add_totals(self, out: dict) -> dict:
        return out

    def book(self, budget, dt_half: float, g, p_solid: float) -> None:
        pass

    def step_limit(self, fric: float) -> float:
        return float("inf")


class RigidCoupling(NoBodies):
    """Rigid bodies (coffeering.rigid.Bodies) moved by their children's forces, the children
    placed and moved rigidly with them by the backend."""

    def __init__(self, bodies, backend, domain, dx: float):
        self.bodies, self.backend, self.domain, self.dx = bodies, backend, domain, dx
        #: the kinetic energy the contacts of this step took, booked by the step's last book call
        self.contact_taken = 0.0

    def after_kick(self, st, dt, g, relaxing, final=False):
        """A half kick of the bodies with the force of the last rates (and, at the step's end,
        their contacts with the wall and each other), then the children's velocities.  The
        contact rules are not forces: a body stopped on the wall and an inelastic collision take
        kinetic energy no pair term carries, which is booked as ``contact_work`` (the step's last
        book call follows this one, so nothing is pending between steps or across a checkpoint)."""
        if not relaxing:
            self.bodies.kick(dt, g)
            if final:
                ke = self.bodies.kinetic_energy()
                self.bodies.contacts(self.domain, self.dx, g)
                self.contact_taken += self.bodies.kinetic_energy() - ke
        self.backend.bodies_velocity(st, self.bodies)

    def after_drift(self, st, dt, relaxing):
        if not relaxing:
            self.bodies.drift(dt, self.domain)
        self.backend.bodies_place(st, self.bodies)

    def after_predict(self, st, dt, g, relaxing):
        """The children's predicted velocities, from the bodies' predicted ones."""
        if relaxing:
            self.backend.bodies_velocity(st, self.bodies, "predicted")
        else:
            Vp, Wp = self.bodies.predicted(dt, g)
            self.backend.bodies_velocity(st, self.bodies, "predicted", Vp, Wp)

    def after_rates(self, st: State, g):
        self.backend.bodies_reduce(st, self.bodies, g)

    def step_limit(self, fric):
        """The bodies' friction limit (rigid.RigidBodies.step_limit)."""
        return self.bodies.step_limit(fric)

    def add_totals(self, out):
        ke = self.bodies.kinetic_energy()
        out["momentum"] = out["momentum"] + self.bodies.momentum()
        out["kinetic_energy"] += ke
        out["total_energy"] += ke
        return out

    def book(self, budget, dt_half, g, p_solid):
        """The body force's work on the bodies' material mass (M g . V of the bodies that move)
        and the children's pressure work on the fluid."""
        if g.any():
            bd = self.bodies
            move = ~bd.frozen()
            budget.body_work += dt_half * float(np.sum((bd.mass * (g @ bd.V))[move]))
        budget.solid_work += dt_half * p_solid
        budget.contact_work += self.contact_taken
        self.contact_taken = 0.0
