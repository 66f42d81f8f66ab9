"""Case files: YAML checked by pydantic models (the only schema; docs/architecture.md).

Every field has a description, a unit and a default.  Units are the dimensionless units of
docs/model.md §2 (length 2.81 nm, time 1 ns, mass 1.247e-23 kg, temperature 562 K); "1" marks a
pure number.  Unknown keys, wrong types and out-of-range values are rejected.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import ConfigError

#: 9.81 m/s^2 in units of 2.81 m / (1e-9 s)^2 ... = L*/t*^2 = 2.81e9 m/s^2
STANDARD_GRAVITY = 9.81 / 2.81e9


def F(default: Any, description: str, unit: str, **kw) -> Any:
    """A field with its description and unit (also in the JSON schema as ``unit``)."""
    return Field(default, description=f"{description} [{unit}]", json_schema_extra={"unit": unit}, **kw)


class Model(BaseModel):
    # strict: a bool, a string or a number never turns into another (true is not 1.0, "1" is not 1);
    # finite: NaN and infinities are refused in every float field
    model_config = ConfigDict(extra="forbid", validate_default=True, strict=True, allow_inf_nan=False)


# ------------------------------------------------------------------------------------------
class Fluid(Model):
    """The van der Waals fluid and its transport coefficients (docs/model.md §2)."""

    alpha: float = F(74379.1386, "vdW attraction alpha-bar", "p*·(1/rho*)^2", gt=0)
    beta: float = F(0.583371015, "vdW co-volume beta-bar", "1/rho*", gt=0)
    kbar: float = F(32846.97509, "gas constant k-bar", "e*/T* per unit mass", gt=0)
    cv: float | None = F(
        None,
        "heat capacity at constant volume per unit mass; null: d/2 kbar (mean-field monatomic fluid)",
        "e*/T* per unit mass",
        gt=0,
    )
    eta_liquid: float = F(101.0, "shear viscosity of the liquid", "eta* = 4.44e-6 Pa·s", gt=0)
    eta_vapour: float = F(10.0, "shear viscosity of the vapour", "eta* = 4.44e-6 Pa·s", gt=0)
    kappa_liquid: float = F(10425020.05, "thermal conductivity of the liquid", "kappa* = 6.235e-8 W/(m·K)", gt=0)
    kappa_vapour: float = F(104250.2005, "thermal conductivity of the vapour", "kappa* = 6.235e-8 W/(m·K)", gt=0)
    korteweg: float = F(
        0.0,
        "Korteweg coefficient K of the gradient tensor M_C (0: cohesion alone gives the surface tension)",
        "p*·L*^2/rho*^2",
        ge=0,
    )
    transport_rho_liquid: float | None = F(
        None,
        "density at which the liquid viscosity and conductivity "
        "apply (linear blend below, clipped); null: the binodal liquid "
        "density at the initial temperature",
        "rho* = 562 kg/m^3",
        gt=0,
    )
    transport_rho_vapour: float | None = F(
        None,
        "density at which the vapour viscosity and conductivity "
        "apply; null: the binodal vapour density at the initial "
        "temperature",
        "rho* = 562 kg/m^3",
        gt=0,
    )


class VapourRatio(Model):
    ratio: float = F(0.008, "vapour density as a fraction of the liquid density", "1", gt=0, lt=1)


class Initial(Model):
    """The initial state (docs/model.md §6)."""

    temperature: float = F(0.6, "initial temperature of liquid and vapour", "T* = 562 K", gt=0)
    rho_liquid: float | Literal["binodal"] = F(
        1.3875,
        "initial liquid density, or 'binodal' for the Maxwell liquid density at the initial temperature",
        "rho* = 562 kg/m^3",
    )
    vapour_density: float | Literal["binodal"] | VapourRatio = F(
        "binodal",
        "initial vapour density: a number, {ratio: r} (a fraction of rho_liquid), or 'binodal'",
        "rho* = 562 kg/m^3",
    )

    velocity: list[float] | None = F(
        None,
        "uniform initial velocity of the fluid (one entry per dimension); null: at rest",
        "v* = 2.81 m/s",
        min_length=2,
        max_length=3,
    )
    relax_steps: int = F(
        1000,
        "before t = 0: this many isothermal steps at the initial temperature with "
        "damped velocities, so the lattice's sharp interfaces settle before the energy "
        "equation starts (otherwise vapour beside the liquid is launched at sonic speed "
        "and cools adiabatically)",
        "1",
        ge=0,
    )
    relax_damping: float = F(0.02, "velocity damping per relaxation step (v <- (1 - d) v)", "1", ge=0, lt=1)
    disorder: float = F(
        0.0,
        "displace each liquid particle from its lattice point by a uniform random offset in "
        "+-disorder on every axis, before the relaxation: the particles start disordered, as a "
        "liquid is, instead of on a lattice (a lattice at rest keeps anisotropic stresses: "
        "docs/validation.md, surface_tension); 0: on the lattice",
        "dx",
        ge=0,
        le=0.25,
    )
    disorder_seed: int = F(0, "seed of the disorder's random offsets (the same offsets every run)", "1", ge=0)

    @model_validator(mode="after")
    def _positive(self):
        if isinstance(self.rho_liquid, float) and self.rho_liquid <= 0:
            raise ValueError("rho_liquid must be positive")
        if isinstance(self.vapour_density, float) and self.vapour_density <= 0:
            raise ValueError("vapour_density must be positive")
        return self


class Thermal(Model):
    isothermal: bool = F(
        False, "hold every particle at a fixed temperature (coexistence studies); energy is then not conserved", "1"
    )
    temperature: float | None = F(None, "the held temperature; null: the initial temperature", "T* = 562 K", gt=0)


class Body(Model):
    gravity: float | Literal["standard"] = F(
        "standard",
        "gravitational acceleration along -y (2D) or -z (3D); 'standard' is 9.81 m/s^2 "
        f"= {STANDARD_GRAVITY:.4g} in these units, negligible at this scale",
        "L*/t*^2 = 2.81e9 m/s^2",
    )

    acceleration: list[float] | None = F(
        None,
        "a uniform body acceleration vector (one entry per dimension) "
        "used instead of gravity, e.g. to drive a periodic flow",
        "L*/t*^2",
        min_length=2,
        max_length=3,
    )

    def value(self) -> float:
        return STANDARD_GRAVITY if self.gravity == "standard" else float(self.gravity)


class LongRange(Model):
    """Range H of the long-range cohesive kernel (docs/model.md §3: a modelling choice that moves
    the coexistence point; the coexistence validation decides the default)."""

    mode: Literal["adaptive", "fixed", "hybrid", "variational"] = F(
        "variational",
        "variational (the default): each particle's own H_a = factor·h_a, h the gather smoothing length, "
        "with the force the exact gradient of the cohesive energy, so the vapour has its own cohesion, "
        "films reach the binodal within 10 % and drops on a heated wall evaporate (needs factor >= 1 and "
        "fluid.korteweg = 0; 2.5-5 times the cost of fixed, and the vapour reaches 4 h_v, so periodic "
        "boxes must be wider than 8 h_v); fixed: H = length (a molecular range: an exact pair potential, "
        "the cheapest, but its sparse vapour keeps whatever density it starts with); adaptive: H_ab = "
        "factor·h_ab (the study's H = 2h; energy drifts); hybrid: H_ab = max(length, h_ab) (a free "
        "drop's vapour goes unstable). See `coffeering validate coexistence` and docs/validation.md",
        "1",
    )
    factor: float = F(
        2.0,
        "H / h in the adaptive mode (H_a / h_a in the variational one); also the default length "
        "of the fixed and hybrid modes, factor·h of the initial liquid",
        "1",
        gt=0,
    )
    grad_h: bool = F(
        False,
        "adaptive mode: include the grad-h term that makes the cohesive force the gradient "
        "of the cohesive energy where h varies (see physics.pairs.cohesion_grad_h)",
        "1",
    )
    length: float | None = F(
        None, "H for the fixed and hybrid modes; null: factor·h of the initial liquid (2 h_l)", "L* = 2.81 nm", gt=0
    )


#: wall-attraction factors of the named wettability presets: chosen from the contact-angle curve
#: of `coffeering validate contact_angle` (docs/user-guide.md, "Wettability"); w = 1 is a neutral wall (90 degrees)
WETTABILITY_PRESETS = {"hydrophilic": 1.5, "neutral": 1.0, "hydrophobic": 0.6}


class ContactLine(Model):
    """How the drop's contact line moves on the wall (docs/user-guide.md, "Contact line").  ``free``:
    as the fluid's forces move it (no hysteresis).  ``hysteresis``: contact-angle hysteresis between
    ``receding_angle`` and ``advancing_angle``, by one of two mechanisms (``pinning``).
    ``wettability`` (default): a wetted wall is more wetting than a dry one — the wall the liquid has
    covered (out to the outermost wall-layer liquid particle the line has reached, measured every
    ``check_every`` steps: Simulation._wet_edge) takes the
    wall factor whose drop rests at the receding angle, the dry wall beyond the factor of the
    advancing angle, with a smooth step between (the wettability patch's); the line then sits on the
    step while its angle lies between the two (Gibbs' criterion), advances over dry wall above the
    advancing angle and recedes over wetted wall below the receding one.  A force, not a
    constraint: the image cohesion of the two factors (the energy the moving step gives the fluid is
    booked as wall work).  ``hold``: a kinematic condition — while the measured angle (fit or cap:
    ``angle``) is at or above the receding angle the liquid particles of the three lowest rows
    (height below 3 dx, sim.HOLD_ROWS) within ``band`` spacings inside the held radius, and any beyond
    it, are kept at rest (the kinetic energy it takes is booked as wall work); the held radius
    follows the liquid's edge only inward between the angles, outward too above the advancing angle;
    below the receding angle the line is released, and pins again where it is once the angle is back
    up."""

    model: Literal["free", "hysteresis"] = F(
        "free",
        "free: the line moves as the fluid's forces move it; "
        "hysteresis: held while the angle is at or above receding_angle, "
        "advancing only above advancing_angle",
        "1",
    )
    receding_angle: float | None = F(
        None, "below this contact angle a pinned line recedes (hysteresis)", "degree", gt=0, lt=180
    )
    advancing_angle: float | None = F(
        None, "above this contact angle a pinned line advances (hysteresis)", "degree", gt=0, lt=180
    )
    angle: Literal["fit", "cap"] = F(
        "fit",
        "the angle the check compares: fit, the circle or sphere fitted to the interface above "
        "2 dx (the droplet measures' contact_angle); cap, the cap that holds the liquid's volume on "
        "the contact radius (cap_angle; reads true where a flat drop leaves the fit only its apex)",
        "1",
    )
    pinning: Literal["wettability", "hold"] = F(
        "wettability",
        "how the line is held. wettability: the wall the liquid has covered takes the factor whose drop "
        "rests at receding_angle, the dry wall the factor of advancing_angle (w = 1 + cos(angle), the image "
        "cohesion's Young relation: coffeering.wetting), with a smooth step at the outermost liquid "
        "the line has reached, so the line sits on the step between the two angles (Gibbs' criterion) "
        "and recedes over wetted wall; "
        "hold: the line's liquid in the lowest three rows is kept at rest while the angle is at or above "
        "receding_angle",
        "1",
    )
    check_every: int = F(
        10,
        "steps between the contact-angle and contact-radius measurements (hold: that decide pinned or not; "
        "wettability: that move the wetted edge out)",
        "1",
        ge=1,
    )
    band: float = F(1.0, "hold: width of the held ring of wall-layer liquid, inside the contact radius", "dx", gt=0)

    @property
    def by_wettability(self) -> bool:
        """Hysteresis by wettability: the wall's factor is then a patch the run moves."""
        return self.model == "hysteresis" and self.pinning == "wettability"

    def factors(self) -> tuple[float, float]:
        """pinning wettability: the wetted and the dry wall's factors (receding, advancing)."""
        from .wetting import factor_for_angle

        return factor_for_angle(self.receding_angle), factor_for_angle(self.advancing_angle)

    @model_validator(mode="after")
    def _angles(self):
        if self.model == "hysteresis":
            if self.receding_angle is None or self.advancing_angle is None:
                raise ValueError("model hysteresis needs receding_angle and advancing_angle (degrees)")
            if self.receding_angle > self.advancing_angle:
                raise ValueError(
                    f"receding_angle ({self.receding_angle:g}) is above advancing_angle ({self.advancing_angle:g})"
                )
        return self


class WallPattern(Model):
    """A wettability patch (chemical pinning): the wall-attraction factor is ``inside`` within
    ``radius`` of the drop's axis and ``outside`` beyond, with a smooth step of ``width``
    between (physics.boundary.wall_factor_patch); it replaces ``wettability`` everywhere."""

    radius: float = F(..., "radius of the patch about the drop's axis, in the wall plane", "L* = 2.81 nm", gt=0)
    inside: float | Literal["hydrophilic", "neutral", "hydrophobic"] = F(
        ..., "wall-attraction factor inside the patch (a number >= 0 or a preset, as wettability)", "1"
    )
    outside: float | Literal["hydrophilic", "neutral", "hydrophobic"] = F(
        ..., "wall-attraction factor outside the patch", "1"
    )
    width: float | None = F(
        None,
        "width delta of the tanh step between the two factors; null: half the liquid's lattice spacing",
        "L* = 2.81 nm",
        gt=0,
    )

    @model_validator(mode="after")
    def _check(self):
        for k in ("inside", "outside"):
            v = getattr(self, k)
            if isinstance(v, float) and not (0 <= v < float("inf")):
                raise ValueError(f"{k} must be a finite factor >= 0")
        if not math.isfinite(self.radius):
            raise ValueError("radius must be finite")
        return self

    def factors(self) -> tuple[float, float]:
        f = lambda w: WETTABILITY_PRESETS[w] if isinstance(w, str) else float(w)  # noqa: E731
        return f(self.inside), f(self.outside)


class Wall(Model):
    """The heated no-slip wall at the bottom (y = 0 in 2D, z = 0 in 3D; docs/model.md §4)."""

    superheat: float = F(
        0.1, "wall superheat dT: the wall is held at T_w = T_l + dT (T_l the initial temperature)", "T* = 562 K"
    )
    wettability: float | Literal["hydrophilic", "neutral", "hydrophobic"] = F(
        "hydrophilic",
        "wall-attraction factor w scaling the cohesion between the fluid and its wall images "
        "(1: a 90 degree wall, above 1 wets, below 1 repels), or a preset: "
        + ", ".join(f"{k} = {v:g}" for k, v in WETTABILITY_PRESETS.items()),
        "1",
    )

    repulsion: float = F(
        0.01,
        "strength of the wall's short repulsion below half a liquid spacing "
        "(physics.boundary.wall_repulsion), in units of the liquid's squared sound speed",
        "1",
        ge=0,
    )
    pattern: WallPattern | None = F(
        None,
        "a wettability patch about the drop's axis ({radius, inside, outside, width}); null: wettability everywhere",
        "1",
    )
    contact_line: ContactLine = Field(
        default_factory=ContactLine,
        description="how the contact line moves: free, or pinned by contact-angle hysteresis",
    )

    def factor(self) -> float:
        w = self.wettability
        return WETTABILITY_PRESETS[w] if isinstance(w, str) else float(w)

    @model_validator(mode="after")
    def _check(self):
        if isinstance(self.wettability, float) and self.wettability < 0:
            raise ValueError("wettability must be >= 0")
        return self


class OpenTop(Model):
    """The open top of the box (docs/model.md §4): a buffer layer of zero-gradient particles above the
    plane (Tafuni et al. 2018); outflow and inflow."""

    buffer_factor: float = F(
        2.2,
        "thickness of the buffer layer in initial vapour smoothing lengths (it must "
        "cover the reach of the fluid particles below the plane: 2 h)",
        "1",
        ge=1.0,
    )
    pressure: Literal["fixed", "zero_gradient"] = F(
        "zero_gradient",
        "fixed: a pressure outlet, the buffer holds the initial vapour pressure (its density from that "
        "pressure at the temperature it extrapolates), so the box's pressure stays near the vapour pressure while "
        "the drop fills it with vapour; zero_gradient: the buffer copies the fluid's density too (docs/model.md §4's "
        "zero normal gradient; the box pressure then rises with the vapour the drop makes)",
        "1",
    )
    target_pressure: float | None = F(
        None,
        "the outlet pressure of the fixed mode; null: the initial vapour's pressure p(rho_v, T_l)",
        "p* = 4438 Pa",
        gt=0,
    )
    inflow: bool = F(
        True,
        "refill the buffer's outer edge where it thins while the buffer moves inwards (the "
        "box's pressure dropped): without it inflow empties the buffer",
        "1",
    )
    inflow_gap: float = F(
        1.5, "an edge point with no buffer particle within this many buffer spacings receives one", "1", gt=0.5
    )


class PointParticlesConfig(Model):
    """Point particles (nano-particles, one-way coupled by Schiller–Naumann drag; docs/model.md §5),
    placed at random (seeded) inside the initial drop."""

    count: int = F(0, "number of point particles (0: none)", "1", ge=0)
    diameter: float = F(0.25, "particle diameter D_p", "L* = 2.81 nm", gt=0)
    density: float = F(
        1050.0 / 562.0, "particle material density (default polystyrene, 1050 kg/m^3)", "rho* = 562 kg/m^3", gt=0
    )
    seed: int = F(0, "random seed of the placement (the same seed gives the same run)", "1", ge=0)
    confine: bool = F(
        True,
        "the liquid's surface holds a particle that is in the liquid: one that finds itself "
        "in the vapour is put back on the surface (rho = the phases' mid density), and one whose "
        "liquid has gone within release_height of the wall is left there, deposited "
        "(coffeering's capture model, docs/model.md §5; false: drag alone, as in the study)",
        "1",
    )
    release_height: float | None = F(
        None,
        "height above the wall below which a particle the liquid leaves is "
        "deposited; null: the liquid's smoothing length",
        "L* = 2.81 nm",
        gt=0,
    )
    brownian: bool = F(
        True,
        "Brownian motion: the drag relaxation's exact Ornstein–Uhlenbeck update with the "
        "thermal velocity variance k_B T / m_p of the fluid's temperature at the particle, so the "
        "particle diffuses with the Stokes–Einstein D = k_B T / (3 pi mu D_p) (counter-based random "
        "numbers from seed, particle id and step: reproducible, and a resumed run is bit-identical)",
        "1",
    )
    adhesion_distance: float = F(
        0.1,
        "a suspended particle whose gap to the wall (height minus radius) falls to "
        "this deposits: the last molecular layer of liquid (0.1 = 0.28 nm, about one water "
        "molecule) cannot lift it off against its van der Waals attraction to the wall",
        "L* = 2.81 nm",
        ge=0,
    )
    wall_contact: Literal["stick", "reflect"] = F(
        "stick",
        "what the wall does to a particle that reaches it. stick: one whose gap falls to "
        "adhesion_distance deposits (an attractive particle–wall interaction; Bhardwaj et al. 2010, Langmuir "
        "26:7833, found such particles coat the footprint evenly). reflect: the wall repels it (the double layers "
        "of like-charged particles and wall, e.g. polystyrene or titania at high pH on glass): it bounces off, "
        "stays suspended and is carried on, and only the wedge or the drying liquid deposits it (the coffee ring's "
        "case in the same study)",
        "1",
    )
    wedge: bool = F(
        True,
        "with confine: a particle the liquid holds within its diameter of the wall, where the liquid "
        "is thinner than that diameter (the summation density one diameter above the wall is below the "
        "phases' mid density: the wedge at the contact line), is jammed against the wall and deposits there",
        "1",
    )


class RigidGroup(Model):
    """Rigid particles (micro-particles, two-way coupled; docs/model.md §5): discs (2D) or spheres (3D)
    made of child particles on the fluid lattice."""

    count: int = F(1, "number of bodies of this group", "1", ge=1)
    diameter: float = F(1.0, "body diameter D_r", "L* = 2.81 nm", gt=0)
    density: float = F(1050.0 / 562.0, "material density (default polystyrene, 1050 kg/m^3)", "rho* = 562 kg/m^3", gt=0)
    fixed: bool = F(False, "held in place (flow past a body); its force is still recorded", "1")
    wall_friction: float | None = F(
        None,
        "static friction coefficient mu_s of a body resting on the wall: it stays while the tangential "
        "force on it is at most mu_s times its load onto the wall, and slides past that; null: a body "
        "that reaches the wall adheres for good",
        "1",
        ge=0,
    )
    positions: list[list[float]] | None = F(
        None, "centres, one per body; null: at random (seeded) inside the drop, not overlapping", "L* = 2.81 nm"
    )

    @model_validator(mode="after")
    def _n(self):
        if self.positions is not None and len(self.positions) != self.count:
            raise ValueError(f"{len(self.positions)} positions for count = {self.count}")
        return self


class Particles(Model):
    points: PointParticlesConfig = Field(default_factory=PointParticlesConfig)
    rigid: list[RigidGroup] = F([], "groups of rigid bodies", "1")
    seed: int = F(0, "random seed of the rigid bodies' placement", "1", ge=0)


class Numerics(Model):
    """Discretisation and time stepping (docs/model.md §3, §7)."""

    smoothing_factor: float = F(1.8, "eps_k in h = eps_k (m/rho)^(1/d)", "1", gt=0.5, le=4)
    long_range: LongRange = Field(default_factory=LongRange, description="long-range cohesion range")
    h_iterations: int = F(
        1, "density/smoothing-length passes per step (1: h from the previous density)", "1", ge=1, le=10
    )
    initial_h_iterations: int = F(5, "density/smoothing-length passes before the first step", "1", ge=1, le=50)
    conduction_eps: float = F(
        0.01,
        "eps in the Cleary–Monaghan denominator r^2 + eps h^2 (and in the Korteweg Laplacian's r^2 + eps H^2)",
        "1",
        gt=0,
        le=1,
    )
    laplacian_norm: bool = F(
        True,
        "scale the viscous and conduction pair sums by the factor that makes them exact "
        "in the bulk of the liquid's lattice at rest (cases.lattice.laplacian_norm: 1.084 in "
        "2D, 1.040 in 3D at smoothing_factor 1.8); false: the bare sums, which act with "
        "that much less viscosity and conductivity than the fluid states",
        "1",
    )
    cfl: float = F(0.25, "acoustic limit dt <= cfl·h/(c + |v|)", "1", gt=0, le=1)
    viscous_safety: float = F(
        0.125,
        "viscous limit dt <= C·rho h^2/eta, and its friction form dt <= C·K/gamma (gamma a "
        "particle's or a free rigid body's sum of pair friction rates, K its bulk value times "
        "rho h^2/eta: the two agree in the bulk; beside a body gamma carries the no-slip factor)",
        "1",
        gt=0,
        le=1,
    )
    friction_safety: float = F(
        0.5,
        "the fluid's friction stability limit dt <= C/(xi·gamma_f), gamma_f a particle's sum of "
        "its pair friction rates with fluid particles, xi·gamma_f the rate of the fastest "
        "friction mode of the fluid's lattice (xi = 0.845 in 2D, 0.581 in 3D, "
        "cases.lattice.friction_mode_ratio): the step damps such a mode stably only while its "
        "rate times dt < 1.  It binds in a sparse hot vapour (a box the liquid has left), where "
        "the viscous limit's friction form alone let the mode grow",
        "1",
        gt=0,
        le=1,
    )
    thermal_safety: float = F(0.1, "thermal limit dt <= C·rho c_v h^2/kappa", "1", gt=0, le=1)
    force_safety: float = F(0.25, "force limit dt <= C·sqrt(h/|a|)", "1", gt=0, le=1)
    cooling_safety: float = F(
        0.2,
        "cooling limit dt <= C·e/|de/dt| while a particle cools (e = c_v T): keeps T "
        "positive while an evaporating particle expands (physics.pairs.step_limit)",
        "1",
        gt=0,
        le=1,
    )
    noslip_beta_max: float = F(
        8.0,
        "cap of the no-slip extrapolation factor 1 + d_child/d_fluid into rigid bodies "
        "(Morris, Fox & Zhu 1997, who capped it at 1.5; 8 leaves the linear extrapolation "
        "whole for a fluid particle dx/2 or more from the surface: with 1.5 the drag of the "
        "2D validation disc at D/dx = 10 was 2.4 % lower than with 8)",
        "1",
        ge=1,
        le=20,
    )
    dt_max: float | None = F(None, "upper bound of the step; null: none", "t* = 1 ns", gt=0)
    dt_min: float = F(1e-9, "a step below this stops the run with an error", "t* = 1 ns", gt=0)
    backend: Literal["auto", "cpu", "cuda"] = F(
        "auto", "compute backend; auto: cuda when a usable GPU is present, else the CPU", "1"
    )
    precision: Literal["float64", "float32"] = F(
        "float64",
        "floating-point precision of the particle arrays and the "
        "pair passes (float32: the GPU's fast path; the books and the "
        "reductions stay in float64)",
        "1",
    )
    gpu_strategy: Literal["gather", "tiles"] = F(
        "gather",
        "cuda, the pair passes: one thread per particle "
        "gathering over its neighbours (gather), or a block per cell "
        "staging its stencil's particles through shared memory "
        "(tiles)",
        "1",
    )
    threads: int | None = F(None, "CPU threads; null: all cores (numba's default)", "1", ge=1)


class Output(Model):
    every_steps: int | None = F(None, "write a snapshot every this many steps", "1", ge=1)
    every_time: float | None = F(
        None,
        "write a snapshot every this much physical time; with neither set, 20 snapshots over the run",
        "t* = 1 ns",
        gt=0,
    )
    totals_every: int = F(10, "append the totals time series every this many steps", "1", ge=1)
    xdmf: bool = F(True, "write an XDMF file beside the HDF5 for ParaView", "1")
    checkpoint_every_steps: int | None = F(
        None,
        "write a checkpoint (RUN.ckpt.h5, the whole state, replaced "
        "atomically) every this many steps; with neither checkpoint field "
        "set, one with every snapshot",
        "1",
        ge=1,
    )
    checkpoint_every_time: float | None = F(None, "write a checkpoint every this much physical time", "t* = 1 ns", gt=0)


class Run(Model):
    steps: int | None = F(None, "number of steps (with t_end: whichever comes first)", "1", ge=0)
    t_end: float | None = F(None, "physical end time", "t* = 1 ns", ge=0)
    stop_liquid_fraction: float | None = F(
        None,
        "cases with a wall: stop when the drop's liquid volume falls "
        "below this fraction of its initial value (the end of evaporation; "
        "checked at every totals row)",
        "1",
        gt=0,
        lt=1,
    )

    @model_validator(mode="after")
    def _one(self):
        if self.steps is None and self.t_end is None:
            self.steps = 1000
        return self


# ---- case geometries (one model per registered builder) ----------------------------------
class SlabCase(Model):
    """A flat liquid film in its vapour, periodic on every side; the film is normal to the last axis."""

    kind: Literal["slab"] = "slab"
    dx: float = F(0.25, "liquid lattice spacing", "L* = 2.81 nm", gt=0)
    box: list[float] = F(
        [24.0, 48.0],
        "box lengths, one per dimension (snapped to the liquid lattice)",
        "L* = 2.81 nm",
        min_length=2,
        max_length=3,
    )
    thickness: float = F(12.0, "liquid film thickness", "L* = 2.81 nm", gt=0)

    @model_validator(mode="after")
    def _fits(self):
        if any(b <= 0 for b in self.box):
            raise ValueError("box lengths must be positive")
        if self.thickness >= self.box[-1]:
            raise ValueError("the film must be thinner than the box along its normal")
        return self


class DropCase(Model):
    """A free drop (disc or sphere) at the centre of a periodic vapour box."""

    kind: Literal["drop"] = "drop"
    dx: float = F(0.25, "liquid lattice spacing", "L* = 2.81 nm", gt=0)
    diameter: float = F(8.0, "drop diameter D", "L* = 2.81 nm", gt=0)
    box_factor: float = F(7.5, "box side as a multiple of D", "1", gt=1)


class DropletOnWallCase(Model):
    """A sessile drop on the heated wall, periodic sides, open top (docs/model.md §6)."""

    kind: Literal["droplet_on_wall"] = "droplet_on_wall"
    dx: float = F(0.25, "liquid lattice spacing", "L* = 2.81 nm", gt=0)
    diameter: float = F(8.0, "drop diameter D (of the sphere or disc the drop is cut from)", "L* = 2.81 nm", gt=0)
    box_factor: float = F(7.5, "box side along the wall as a multiple of D", "1", gt=1)
    height_factor: float = F(7.5, "box height (wall to open top) as a multiple of D", "1", gt=0.5)
    initial_contact_angle: float = F(
        90.0,
        "contact angle of the initial cap: 90 a hemisphere, 180 a full disc or sphere touching the wall",
        "degree",
        gt=10,
        le=180,
    )


class FilmOnWallCase(Model):
    """A flat liquid film covering the heated wall, periodic sides, open top: the evaporating film
    (no contact line; `coffeering validate latent_heat`)."""

    kind: Literal["film_on_wall"] = "film_on_wall"
    dx: float = F(0.25, "liquid lattice spacing", "L* = 2.81 nm", gt=0)
    width: float = F(
        24.0,
        "box length along the wall, on each axis along it (snapped to the lattice; at least twice the "
        "vapour's interaction reach, about 2 x 9.6 at the default vapour)",
        "L* = 2.81 nm",
        gt=0,
    )
    height: float = F(24.0, "box height, wall to open top (snapped to the lattice)", "L* = 2.81 nm", gt=0)
    thickness: float = F(3.0, "liquid film thickness (snapped to the lattice)", "L* = 2.81 nm", gt=0)

    @model_validator(mode="after")
    def _fits(self):
        if self.thickness >= 0.5 * self.height:
            raise ValueError(
                f"thickness ({self.thickness:g}) must be below half the height ({self.height:g}): the vapour needs room"
            )
        return self


class PeriodicBoxCase(Model):
    """A periodic box filled with one fluid on a lattice (flows past fixed bodies)."""

    kind: Literal["periodic_box"] = "periodic_box"
    dx: float = F(0.25, "lattice spacing", "L* = 2.81 nm", gt=0)
    box: list[float] = F(
        [10.0, 10.0],
        "box lengths, one per dimension (snapped to the lattice)",
        "L* = 2.81 nm",
        min_length=2,
        max_length=3,
    )


CaseGeometry = Annotated[
    Union[SlabCase, DropCase, DropletOnWallCase, FilmOnWallCase, PeriodicBoxCase], Field(discriminator="kind")
]


class Case(Model):
    """A coffeering case."""

    name: str = F("case", "a label for the run", "1")
    dim: Literal[2, 3] = F(2, "dimension", "1")
    case: CaseGeometry = Field(
        default_factory=DropCase, description="the case builder and its geometry (kind: drop when omitted)"
    )
    fluid: Fluid = Field(default_factory=Fluid)
    initial: Initial = Field(default_factory=Initial)
    thermal: Thermal = Field(default_factory=Thermal)
    body: Body = Field(default_factory=Body)
    wall: Wall = Field(default_factory=Wall, description="the heated wall (cases with a wall)")
    top: OpenTop = Field(default_factory=OpenTop, description="the open top (cases with one)")
    particles: Particles = Field(default_factory=Particles, description="suspended particles")
    numerics: Numerics = Field(default_factory=Numerics)
    output: Output = Field(default_factory=Output)
    run: Run = Field(default_factory=Run)

    @field_validator("name")
    @classmethod
    def _slug_name(cls, v: str) -> str:
        from .io.paths import check_slug

        try:
            return check_slug(v, "name")
        except ConfigError as exc:  # as a field error: the loader names the file
            raise ValueError(str(exc).removeprefix("name ")) from None

    @model_validator(mode="before")
    @classmethod
    def _default_kind(cls, data):
        if isinstance(data, dict) and isinstance(data.get("case"), dict) and "kind" not in data["case"]:
            data = {**data, "case": {"kind": "drop", **data["case"]}}
        return data

    @model_validator(mode="after")
    def _consistent(self):
        if isinstance(self.case, (SlabCase, PeriodicBoxCase)) and len(self.case.box) != self.dim:
            raise ValueError(f"case.box has {len(self.case.box)} lengths for dim = {self.dim}")
        f = self.vdw()
        if isinstance(self.initial.rho_liquid, float) and self.initial.rho_liquid * f.beta >= 1.0:
            raise ValueError(
                f"initial.rho_liquid {self.initial.rho_liquid:g} is not below the close-packing "
                f"density 1/beta = {1.0 / f.beta:.5g}"
            )
        tl, tv = self.fluid.transport_rho_liquid, self.fluid.transport_rho_vapour
        if tl is not None and tv is not None and not tv < tl:
            raise ValueError(f"fluid.transport_rho_vapour {tv:g} must be below fluid.transport_rho_liquid {tl:g}")
        if self.body.acceleration is not None and len(self.body.acceleration) != self.dim:
            raise ValueError(f"body.acceleration has {len(self.body.acceleration)} entries for dim = {self.dim}")
        cl = self.wall.contact_line
        # both make the wall's factor a patch (physics.boundary.wall_factor_patch)
        patched = (
            "wall.pattern"
            if self.wall.pattern is not None
            else ("wall.contact_line pinning wettability" if cl.by_wettability else None)
        )
        if patched is not None and self.fluid.korteweg > 0:
            raise ValueError(
                f"{patched} needs fluid.korteweg = 0 (the patch's edge force is the mean-field "
                "cohesion's, not the Korteweg stress's)"
            )
        lr = self.numerics.long_range
        if lr.mode == "variational" and (lr.factor < 1.0 or self.fluid.korteweg > 0):
            raise ValueError(
                f"numerics.long_range.mode variational needs factor >= 1 (got {lr.factor:g}: the range "
                f"must cover the short one) and fluid.korteweg = 0 (got {self.fluid.korteweg:g})"
            )
        if self.wall.pattern is not None and not isinstance(self.case, DropletOnWallCase):
            raise ValueError("wall.pattern is centred on the drop's axis: it needs case.kind droplet_on_wall")
        if cl.model != "free" and not isinstance(self.case, DropletOnWallCase):
            raise ValueError("wall.contact_line.model hysteresis needs a drop on the wall (case.kind droplet_on_wall)")
        if cl.by_wettability and self.wall.pattern is not None:
            raise ValueError(
                "wall.contact_line pinning wettability sets the wall's factor itself: remove wall.pattern "
                "(or use pinning: hold)"
            )
        if self.particles.points.count > 0 and not isinstance(self.case, DropletOnWallCase):
            raise ValueError("particles.points: point particles need a drop on a wall (case.kind droplet_on_wall)")
        T_w = self.initial.temperature + self.wall.superheat
        if T_w <= 0:
            raise ValueError(
                f"wall.superheat {self.wall.superheat:g}: the wall would be at T_w = T + superheat = "
                f"{T_w:g}, not above absolute zero"
            )
        if self.initial.velocity is not None:
            if not isinstance(self.case, PeriodicBoxCase):
                raise ValueError(
                    f"initial.velocity is used by case.kind periodic_box only (a {self.case.kind} "
                    f"starts at rest); remove it"
                )
            if len(self.initial.velocity) != self.dim:
                raise ValueError(f"initial.velocity has {len(self.initial.velocity)} entries for dim = {self.dim}")
        if self.initial.temperature >= f.T_c and not isinstance(self.case, PeriodicBoxCase):
            raise ValueError(
                f"initial.temperature {self.initial.temperature:g} is not below the critical temperature "
                f"{f.T_c:.5g} of this fluid: no liquid-vapour case exists there"
            )
        return self

    # ---- derived ---------------------------------------------------------------------
    def cv(self) -> float:
        return self.fluid.cv if self.fluid.cv is not None else 0.5 * self.dim * self.fluid.kbar

    def vdw(self):
        from .thermo import VdWFluid

        return VdWFluid(self.fluid.alpha, self.fluid.beta, self.fluid.kbar, self.cv())


# ------------------------------------------------------------------------------------------
def _format_loc(loc) -> str:
    parts = [str(p) for p in loc]
    # drop pydantic's union-branch tags (e.g. 'float', 'literal['binodal']', 'drop')
    out = []
    for p in parts:
        if (
            p in ("float", "int", "bool", "str", "VapourRatio", "drop", "slab", "periodic_box")
            or p in ("droplet_on_wall", "film_on_wall")
            or p.startswith("literal[")
            or p.startswith("function-")
        ):
            continue
        out.append(p)
    return ".".join(out) if out else "(top level)"


def _validation_message(err: ValidationError) -> str:
    seen = []
    for e in err.errors():
        loc = _format_loc(e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] in ("model_type", "model_attributes_type", "dict_type"):
            msg = "should be a mapping of keys to values (a section)"  # not pydantic's class names
        text = f"{loc}: {msg}" if loc != "(top level)" else msg
        if e["type"] == "extra_forbidden":
            text = f"{loc}: unknown key"
        if text not in seen:
            seen.append(text)
    if len(seen) > 3:
        seen = seen[:3] + [f"(+{len(seen) - 3} more)"]
    return "; ".join(seen)


def _known_path(model: type[BaseModel], keys: list[str]) -> bool:
    """Whether a dotted path names a field of the models (through unions of models)."""
    import typing

    def models_of(ann) -> list:
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            return [ann]
        out = []
        for a in typing.get_args(ann):
            out += models_of(a)
        return out

    current = [model]
    for i, k in enumerate(keys):
        nxt = []
        found = False
        for m in current:
            if k in m.model_fields:
                found = True
                nxt += models_of(m.model_fields[k].annotation)
        if not found:
            return False
        current = nxt
        if not current and i < len(keys) - 1:
            return False
    return True


def apply_override(data: dict, assignment: str) -> None:
    """Apply ``a.b=VALUE`` (VALUE read as YAML) to a raw case dictionary."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment}: expected KEY=VALUE, e.g. numerics.cfl=0.2")
    key, _, raw = assignment.partition("=")
    keys = [k for k in key.strip().split(".") if k]
    if not keys or not _known_path(Case, keys):
        raise ConfigError(f"--set {assignment}: no field '{key.strip()}' in the case schema (see `coffeering schema`)")
    try:
        value = yaml_value(raw)
    except yaml.YAMLError:
        value = raw
    d = data
    for k in keys[:-1]:
        if not isinstance(d.get(k), dict):
            d[k] = {}
        d = d[k]
    d[keys[-1]] = value


class _StrictLoader(yaml.SafeLoader):
    """YAML's safe loader that refuses a key given twice in one mapping (plain YAML keeps the
    last silently)."""


def _mapping_without_repeats(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            hash(key)
        except TypeError:
            continue  # the base constructor reports it
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"key '{key}' given twice (lines {seen[key] + 1} and {key_node.start_mark.line + 1})",
                key_node.start_mark,
            )
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping_without_repeats)
# YAML 1.1 reads 1e-3 (no dot, or no sign in the exponent) as a string; a number is meant
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def yaml_value(text: str) -> Any:
    """One YAML value as a case file would read it (a --set's right-hand side)."""
    return yaml.load(text, Loader=_StrictLoader)


def read_yaml_file(p: Path, what: str) -> Any:
    """A YAML file's data (duplicate keys refused); every failure is a one-line ConfigError naming
    the file: missing, a directory, unreadable, malformed, empty."""
    label = str(p)
    if p.is_dir():
        raise ConfigError(f"{label}: is a directory, not a {what}")
    if not p.is_file():
        raise ConfigError(f"{label}: no such file")
    try:
        text = p.read_text()
        data = yaml.load(text, Loader=_StrictLoader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or "not valid YAML"
        raise ConfigError(f"{label}: malformed YAML{where}: {problem}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{label}: cannot read: {exc}") from None
    if data is None:
        raise ConfigError(f"{label}: the {what} is empty")
    if not isinstance(data, dict):
        raise ConfigError(f"{label}: a {what} must be a mapping of keys to values")
    return data


def load_case(path: str | Path | None, overrides: list[str] | None = None) -> Case:
    """Read, override and validate a case file; every failure is a one-line ConfigError."""
    data: dict = {}
    label = "(defaults)"
    if path is not None:
        p = Path(path)
        label = str(p)
        data = read_yaml_file(p, "case file")
    for o in overrides or []:
        try:
            apply_override(data, o)
        except ConfigError as exc:
            raise ConfigError(f"{label}: {exc}") from None
    try:
        case = Case.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{label}: {_validation_message(exc)}") from None
    unused = unused_sections(case)
    if unused:
        raise ConfigError(f"{label}: {unused}")
    return case


def unused_sections(case: Case) -> str | None:
    """Why a case file sets what its kind does not use (the wall and the open top exist only for
    droplet_on_wall and film_on_wall: a value set there would be silently ignored), or None.  Checked
    for case files and --set, not for cases built in code (unit tests pair a wall's parameters with a
    bare box)."""
    if isinstance(case.case, (DropletOnWallCase, FilmOnWallCase)):
        return None
    for label, section, default in (("wall", case.wall, Wall()), ("top", case.top, OpenTop())):
        if section != default:
            changed = [k for k in type(section).model_fields if getattr(section, k) != getattr(default, k)]
            return (
                f"{label}.{changed[0]}: case.kind {case.case.kind} has no {label} (only droplet_on_wall and "
                f"film_on_wall have one); remove the {label} section"
            )
    return None


def case_from_yaml(text: str, label: str) -> Case:
    """A case from resolved YAML (a run file's or a checkpoint's ``case`` attribute)."""
    try:
        return Case.model_validate(yaml.safe_load(text) or {})
    except (yaml.YAMLError, ValidationError) as exc:
        raise ConfigError(f"{label}: the stored case is not valid: {exc}") from None


def case_to_yaml(case: Case) -> str:
    return yaml.safe_dump(case.model_dump(mode="json"), sort_keys=False)


def schema() -> dict:
    return Case.model_json_schema()
