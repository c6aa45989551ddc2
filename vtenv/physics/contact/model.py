"""Contact model parameters: which normal and creep models, friction and material.

The frozen :class:`ContactModel` is validated on construction and turned into the kernels'
``contact_params`` array (slots named in :mod:`~vtenv.physics.contact.layout`) by
:meth:`ContactModel.params`. Derived quantities (combined modulus, shear modulus, the paper's G
for a wheel radius) are computed here, never stored as defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vtenv.physics.contact import layout as L
from vtenv.physics.contact.creep import CREEP_MODELS, FASTSIM_NX_DEFAULT, FASTSIM_NY_DEFAULT
from vtenv.physics.contact.normal import NORMAL_MODELS, TREAD_CODES, paper_G_coefficient


@dataclass(frozen=True)
class ContactModel:
    """Wheel-rail contact model.

    | parameter | unit | default | source |
    |---|---|---|---|
    | normal | - | "hertz" | "hertz" (exact Hertz from local curvatures) or "paper_g" (eq 1) |
    | creep | - | "kalker_she" | "kalker_she", "kalker_linear" (no saturation), "fastsim" |
    | friction | - | 0.3 | dry rail, usual value in vehicle dynamics (Iwnicki, Handbook 2006) |
    | young | Pa | 2.1e11 | wheel and rail steel (model.md section 3) |
    | poisson | - | 0.28 | steel (model.md section 3: 0.28-0.3) |
    | tread | - | "lm" | tread type of the paper's G law: "lm" (worn type) or "conical" (TB) |
    | fastsim_grid | - | (24, 24) | FASTSIM elements along x and y |
    | relaxation | - | True | creep forces lag their steady value, tau = l a / V (wheel.py) |
    | relaxation_length | - | 1.0 | l, in semi-axes a (Knothe & Gross-Thebing 1986: of order a) |

    The shear modulus is derived, G = E / (2 (1 + nu)) (82 GPa for the defaults; model.md quotes
    ~80 GPa).
    """

    normal: str = "hertz"
    creep: str = "kalker_she"
    friction: float = 0.3
    young: float = 2.1e11
    poisson: float = 0.28
    tread: str = "lm"
    fastsim_grid: tuple[int, int] = (FASTSIM_NX_DEFAULT, FASTSIM_NY_DEFAULT)
    relaxation: bool = True
    relaxation_length: float = 1.0

    def __post_init__(self):
        choices = (("normal", NORMAL_MODELS), ("creep", CREEP_MODELS), ("tread", TREAD_CODES))
        for name, valid in choices:
            value = getattr(self, name)
            if value not in valid:
                raise ValueError(
                    f"contact model {name} = {value!r}: expected one of {sorted(valid)}"
                )
        if not (math.isfinite(self.friction) and 0.0 < self.friction <= 1.0):
            raise ValueError(f"friction = {self.friction!r}: expected 0 < mu <= 1")
        if not (math.isfinite(self.young) and self.young > 0.0):
            raise ValueError(f"young = {self.young!r} Pa: expected a positive modulus")
        if not (math.isfinite(self.poisson) and 0.0 <= self.poisson < 0.5):
            raise ValueError(f"poisson = {self.poisson!r}: expected 0 <= nu < 0.5")
        if not isinstance(self.relaxation, bool):
            raise ValueError(f"relaxation = {self.relaxation!r}: expected true or false")
        length = self.relaxation_length
        if not (isinstance(length, int | float) and math.isfinite(length) and 0.0 < length <= 20):
            raise ValueError(f"relaxation_length = {length!r}: expected 0 < l <= 20 (semi-axes a)")
        grid = tuple(self.fastsim_grid)
        if len(grid) != 2 or not all(isinstance(n, int | np.integer) and n >= 2 for n in grid):
            raise ValueError(f"fastsim_grid = {self.fastsim_grid!r}: expected two integers >= 2")

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)), Pa."""
        return self.young / (2.0 * (1.0 + self.poisson))

    @property
    def combined_modulus(self) -> float:
        """E* = 1 / ((1 - nu^2)/E + (1 - nu^2)/E) for wheel and rail of the same steel, Pa."""
        return self.young / (2.0 * (1.0 - self.poisson**2))

    def params(self, wheel_radius: float) -> np.ndarray:
        """The kernels' ``contact_params`` array for wheels of nominal radius ``wheel_radius``."""
        if not (math.isfinite(wheel_radius) and wheel_radius > 0.0):
            raise ValueError(f"wheel_radius = {wheel_radius!r} m: expected a positive radius")
        params = np.zeros(L.CP_SIZE)
        params[L.CP_NORMAL_MODEL] = NORMAL_MODELS[self.normal]
        params[L.CP_CREEP_MODEL] = CREEP_MODELS[self.creep]
        params[L.CP_FRICTION] = self.friction
        params[L.CP_COMBINED_MODULUS] = self.combined_modulus
        params[L.CP_SHEAR_MODULUS] = self.shear_modulus
        params[L.CP_POISSON] = self.poisson
        params[L.CP_PAPER_G] = paper_G_coefficient(wheel_radius, TREAD_CODES[self.tread])
        params[L.CP_FASTSIM_NX] = self.fastsim_grid[0]
        params[L.CP_FASTSIM_NY] = self.fastsim_grid[1]
        params[L.CP_RELAXATION] = 1.0 if self.relaxation else 0.0
        params[L.CP_RELAXATION_LENGTH] = self.relaxation_length
        params.flags.writeable = False
        return params
