"""Track irregularity spectra as data: the published PSDs, :data:`SPECTRA` and :func:`get_spectrum`.

Also the one place the rows of :attr:`~vtenv.physics.track.irregularity.Irregularity.table` and
their component names are named, and the unit conventions (:func:`cyclic_from_angular`,
:data:`MM2`, :data:`CM2`, the band taper :func:`band_weight`). The conventions themselves (frame,
combinations, the one-sided cyclic PSD) are stated in :mod:`vtenv.physics.track.irregularity`,
which generates the realisations and re-exports every public name defined here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# --- rows of ``Irregularity.table`` (the one place they are named) ---------------------------
IRR_VERTICAL_LEFT = 0  # m, zL, left rail vertical, > 0 up
IRR_VERTICAL_RIGHT = 1  # m, zR, right rail vertical, > 0 up
IRR_LATERAL_LEFT = 2  # m, yL, left rail lateral, > 0 to the left
IRR_LATERAL_RIGHT = 3  # m, yR, right rail lateral, > 0 to the left
IRR_VERTICAL = 4  # m, vertical profile (zL + zR) / 2
IRR_ALIGNMENT = 5  # m, alignment (yL + yR) / 2
IRR_CROSS_LEVEL = 6  # m, cross level zL - zR
IRR_GAUGE = 7  # m, gauge yL - yR, > 0 wider
IRR_COMPONENTS = 8
# their s-derivatives (m/m): row IRR_COMPONENTS + component
IRR_D_VERTICAL_LEFT = IRR_COMPONENTS + IRR_VERTICAL_LEFT
IRR_D_VERTICAL_RIGHT = IRR_COMPONENTS + IRR_VERTICAL_RIGHT
IRR_D_LATERAL_LEFT = IRR_COMPONENTS + IRR_LATERAL_LEFT
IRR_D_LATERAL_RIGHT = IRR_COMPONENTS + IRR_LATERAL_RIGHT
IRR_D_VERTICAL = IRR_COMPONENTS + IRR_VERTICAL
IRR_D_ALIGNMENT = IRR_COMPONENTS + IRR_ALIGNMENT
IRR_D_CROSS_LEVEL = IRR_COMPONENTS + IRR_CROSS_LEVEL
IRR_D_GAUGE = IRR_COMPONENTS + IRR_GAUGE
IRR_SIZE = 2 * IRR_COMPONENTS

#: Component names in row order (also the keys of :meth:`Spectrum.psd` and the CSV columns).
COMPONENT_NAMES = (
    "vertical_left",
    "vertical_right",
    "lateral_left",
    "lateral_right",
    "vertical",
    "alignment",
    "cross_level",
    "gauge",
)
RAIL_NAMES = COMPONENT_NAMES[:4]
COMBINATION_NAMES = COMPONENT_NAMES[4:]

MM2 = 1.0e-6  # mm^2 -> m^2
CM2 = 1.0e-4  # cm^2 -> m^2
TWO_PI = 2.0 * math.pi
#: Frequency ratio of each cos^2 taper outside the band (wavelengths lambda_min / 1.25 ..
#: 1.25 lambda_max carry some power; full power inside the band).
TAPER_RATIO = 1.25


# --- unit conventions, written once -----------------------------------------------------------
def cyclic_from_angular(psd_angular, f):
    """One-sided ``G(f)`` (m^2/(cycle/m)) from one-sided ``S(Omega)`` (m^2/(rad/m)).

    ``Omega = 2 pi f`` and ``S dOmega = G df`` give ``G(f) = 2 pi S(2 pi f)``: the variance over
    any band is the same in both conventions. ``psd_angular`` is a callable of Omega (rad/m).
    """
    f = np.asarray(f, dtype=float)
    return TWO_PI * psd_angular(TWO_PI * f)


def angular_from_cyclic(psd_cyclic, omega):
    """Inverse of :func:`cyclic_from_angular`: ``S(Omega) = G(Omega / 2 pi) / (2 pi)``."""
    omega = np.asarray(omega, dtype=float)
    return psd_cyclic(omega / TWO_PI) / TWO_PI


def band_weight(f, band: tuple[float, float]):
    """Taper applied to the PSD: 1 for wavelengths inside ``band = (lambda_min, lambda_max)`` (m).

    Outside it a cos^2 ramp in log f falls to 0 over a frequency factor :data:`TAPER_RATIO`.
    """
    f = np.asarray(f, dtype=float)
    f_lo, f_hi = 1.0 / band[1], 1.0 / band[0]
    w = np.zeros_like(f)
    w[(f >= f_lo) & (f <= f_hi)] = 1.0
    lr = math.log(TAPER_RATIO)
    lo = (f > f_lo / TAPER_RATIO) & (f < f_lo)
    w[lo] = np.cos(0.5 * math.pi * np.log(f_lo / f[lo]) / lr) ** 2
    hi = (f > f_hi) & (f < f_hi * TAPER_RATIO)
    w[hi] = np.cos(0.5 * math.pi * np.log(f[hi] / f_hi) / lr) ** 2
    return w


# --- spectra as data --------------------------------------------------------------------------
class _RailSpectrumMixin:
    """PSDs of every output from the primary ones, for spectra given per rail (basis "rails")."""

    basis = "rails"
    generated = RAIL_NAMES

    def _coherence(self, f, left: str, right: str):
        raise NotImplementedError

    def psd(self, component: str, f):
        """One-sided PSD (m^2/(cycle/m)) of output ``component`` of :func:`generate` at f (1/m)."""
        f = np.asarray(f, dtype=float)
        if component in RAIL_NAMES:
            return self._rail_psd(component, f)
        vertical = component in ("vertical", "cross_level")
        left, right = ("vertical_left", "vertical_right") if vertical else RAIL_NAMES[2:]
        sl, sr = self._rail_psd(left, f), self._rail_psd(right, f)
        cross = self._coherence(f, left, right) * np.sqrt(sl * sr)
        if component in ("vertical", "alignment"):
            return 0.25 * (sl + sr + 2.0 * cross)
        if component in ("cross_level", "gauge"):
            return sl + sr - 2.0 * cross
        raise ValueError(f"{self.name}: component {component!r}; expected one of {COMPONENT_NAMES}")

    def depends(self, component: str) -> tuple[str, ...]:
        """Phase sets (component keys) that ``component``'s realisation uses."""
        if component in ("vertical_right", "lateral_right"):
            return (RAIL_NAMES[0 if component == "vertical_right" else 2], component)
        return (component,)

    def primary(self, component: str, f, phasors: dict):
        """Complex line amplitudes of a generated component, ``E|.|^2 = psd(component, f)``."""
        g = np.sqrt(self._rail_psd(component, f))
        if component in ("vertical_left", "lateral_left"):
            return g * phasors[component]
        left = RAIL_NAMES[0 if component == "vertical_right" else 2]
        rho = self._coherence(f, left, component)
        return g * (rho * phasors[left] + np.sqrt(1.0 - rho * rho) * phasors[component])


class _CombinationSpectrumMixin:
    """Spectra given for vertical, alignment, cross level and gauge (independent of each other)."""

    basis = "combinations"
    generated = COMBINATION_NAMES

    def psd(self, component: str, f):
        """One-sided PSD (m^2/(cycle/m)) of output ``component`` of :func:`generate` at f (1/m)."""
        f = np.asarray(f, dtype=float)
        if component in COMBINATION_NAMES:
            return self._combination_psd(component, f)
        if component in ("vertical_left", "vertical_right"):
            return self._combination_psd("vertical", f) + 0.25 * self._combination_psd(
                "cross_level", f
            )
        if component in ("lateral_left", "lateral_right"):
            return self._combination_psd("alignment", f) + 0.25 * self._combination_psd("gauge", f)
        raise ValueError(f"{self.name}: component {component!r}; expected one of {COMPONENT_NAMES}")

    def depends(self, component: str) -> tuple[str, ...]:
        return (component,)

    def primary(self, component: str, f, phasors: dict):
        return np.sqrt(self._combination_psd(component, f)) * phasors[component]


@dataclass(frozen=True)
class ChineseTrunkLineSpectrum(_RailSpectrumMixin):
    """Chinese trunk-line spectrum, rational form, per rail (plus cross level).

    ``S(f) = A (f^2 + B f + C) / (f^4 + D f^3 + E f^2 + F f + G)``, f in cycles/m, S in
    mm^2/(1/m), one-sided; converted to m^2/(cycle/m) by :data:`MM2`.

    | parameter | unit | default | source |
    |---|---|---|---|
    | vertical_left, vertical_right | (A..G) | md table 1 rows 1-2 | CARS 1999 via Zhai |
    | lateral_left, lateral_right | (A..G) | md rows 3-4 ("alignment") | CARS 1999 via Zhai |
    | cross_level | (A..G) | md row 5 | CARS 1999 via Zhai |
    | lateral_coherence | - | 1.0 | our choice, see below |
    | default_band | m | (1, 50) | the md's "usual validity" |

    Generation (basis "rails"): the four rails are generated from their OWN spectra. Left and
    right vertical are correlated with the real coherence
    ``rho = (S_zL + S_zR - S_c) / (2 sqrt(S_zL S_zR))`` (0.25 .. 0.97 over the band) so that
    ``zL - zR`` reproduces the published cross-level row too; all three vertical rows hold
    (a rho outside [-1, 1], which the published rows never need, would be clipped, and
    :meth:`psd` reports the cross level actually generated).
    No gauge row is published: the lateral rails get coherence ``lateral_coherence`` (default 1,
    in phase), which keeps both alignment rows and gives the SMALLEST gauge irregularity they
    allow, ``S_g = (sqrt(S_yL) - sqrt(S_yR))^2`` (0.28 mm rms over 1-50 m, like the TB/T 3352
    gauge level); 0 makes the rails independent (``S_g = S_yL + S_yR``, 3.3 mm rms, far above
    measured gauge variation).
    """

    name: str = "chinese_trunk_line"
    source: str = (
        "Chinese trunk-line spectrum (China Academy of Railway Sciences, 1999; as tabulated in "
        "Zhai, Vehicle-Track Coupled Dynamics)"
    )
    vertical_left: tuple[float, ...] = (1.1029, -1.4709, 0.5941, 0.8480, 3.8016, -0.2500, 0.0112)
    vertical_right: tuple[float, ...] = (0.8581, -1.4607, 0.5848, 0.0407, 2.8428, -0.1989, 0.0094)
    lateral_left: tuple[float, ...] = (0.2244, -1.5746, 0.6683, -2.1466, 1.7665, -0.1506, 0.0052)
    lateral_right: tuple[float, ...] = (0.3743, -1.5894, 0.7265, 0.4353, 0.9101, -0.0270, 0.0031)
    cross_level: tuple[float, ...] = (0.1214, -2.1603, 2.0214, 4.5089, 2.2227, -0.0396, 0.0073)
    lateral_coherence: float = 1.0
    default_band: tuple[float, float] = (1.0, 50.0)

    def __post_init__(self):
        if not -1.0 <= self.lateral_coherence <= 1.0:
            raise ValueError(
                f"{self.name}: lateral_coherence = {self.lateral_coherence!r}; expected -1 .. 1"
            )

    def published_psd(self, row: str, f):
        """A published row (``RAIL_NAMES`` or ``"cross_level"``) in m^2/(cycle/m)."""
        a, b, c, d, e, ff, g = getattr(self, row)
        f = np.asarray(f, dtype=float)
        num = f * f + b * f + c
        den = f**4 + d * f**3 + e * f * f + ff * f + g
        return MM2 * a * num / den

    def _rail_psd(self, component, f):
        return self.published_psd(component, f)

    def _coherence(self, f, left, right):
        if left == "lateral_left":
            return np.full_like(f, self.lateral_coherence)
        sl, sr = self.published_psd(left, f), self.published_psd(right, f)
        rho = (sl + sr - self.published_psd("cross_level", f)) / (2.0 * np.sqrt(sl * sr))
        return np.clip(rho, -1.0, 1.0)


@dataclass(frozen=True)
class PowerLaw:
    """Piecewise power law ``S = A_i / f^n_i`` (mm^2/(1/m)), bands split at the breakpoints (1/m).

    | parameter | unit | default | source |
    |---|---|---|---|
    | breakpoints | 1/m | - | TB/T 3352-2014 (md table 2) |
    | coefficients | mm^2/(1/m) (1/m)^n | - | TB/T 3352-2014 (md table 2) |
    | exponents | - | - | TB/T 3352-2014 (md table 2) |
    """

    breakpoints: tuple[float, ...]
    coefficients: tuple[float, ...]
    exponents: tuple[float, ...]

    def __post_init__(self):
        nb = len(self.breakpoints)
        if len(self.coefficients) != nb + 1 or len(self.exponents) != nb + 1:
            raise ValueError(
                f"PowerLaw: {nb} breakpoints need {nb + 1} coefficients and exponents, got "
                f"{len(self.coefficients)} and {len(self.exponents)}"
            )

    def __call__(self, f):
        """S in m^2/(cycle/m) at f (1/m, > 0)."""
        f = np.asarray(f, dtype=float)
        band = np.searchsorted(np.asarray(self.breakpoints), f, side="right")
        a = np.asarray(self.coefficients)[band]
        n = np.asarray(self.exponents)[band]
        return MM2 * a / f**n


@dataclass(frozen=True)
class ChineseHighSpeedSpectrum(_CombinationSpectrumMixin):
    """Chinese high-speed ballastless-track spectrum TB/T 3352-2014, piecewise power law.

    | parameter | unit | default | source |
    |---|---|---|---|
    | vertical, alignment, cross_level, gauge | :class:`PowerLaw` | md table 2 | TB/T 3352-2014 |
    | default_band | m | (2, 200) | TB/T 3352-2014's wavelength range |

    Basis "combinations": the four combinations are independent; rails are derived.
    """

    name: str = "chinese_high_speed"
    source: str = "Chinese high-speed ballastless-track spectrum (TB/T 3352-2014)"
    vertical: PowerLaw = PowerLaw(
        (0.0187, 0.0474, 0.1533),
        (1.0544e-5, 3.5588e-3, 1.9784e-2, 3.9488e-4),
        (3.3891, 1.9271, 1.3643, 3.4516),
    )
    alignment: PowerLaw = PowerLaw(
        (0.045, 0.1234), (3.9513e-3, 1.1047e-2, 7.5633e-4), (1.867, 1.5354, 2.8171)
    )
    cross_level: PowerLaw = PowerLaw(
        (0.0258, 0.1163), (3.6148e-3, 4.3685e-2, 4.5867e-3), (1.7278, 1.0461, 2.0939)
    )
    gauge: PowerLaw = PowerLaw(
        (0.109, 0.2938), (5.4978e-2, 5.0701e-3, 1.8778e-4), (0.8282, 1.9037, 4.5948)
    )
    default_band: tuple[float, float] = (2.0, 200.0)

    def _combination_psd(self, component, f):
        return getattr(self, component)(f)


@dataclass(frozen=True)
class GermanSpectrum(_CombinationSpectrumMixin):
    """German spectra (ORE B176), low or high disturbance, in Omega (rad/m), S in m^2/(rad/m).

    ``S_v = A_v Oc^2 / ((O^2 + Or^2)(O^2 + Oc^2))``, ``S_a`` the same with ``A_a``,
    ``S_g = A_g Oc^2 O^2 / ((O^2 + Or^2)(O^2 + Oc^2)(O^2 + Os^2))``, and cross level as an
    ANGLE ``S_c = (A_v / b^2) Oc^2 O^2 / (...)`` in rad^2/(rad/m), turned into the height
    difference ``zL - zR = 2 b angle`` by the factor ``(2 b)^2``. All one-sided, converted to
    m^2/(cycle/m) by :func:`cyclic_from_angular`.

    | parameter | unit | default | source |
    |---|---|---|---|
    | A_v, A_a, A_g | m rad | low: 4.032e-7, 2.119e-7, 5.32e-8 | ORE B176 (md table 3) |
    | omega_c, omega_r, omega_s | rad/m | 0.8246, 0.0206, 0.4380 | ORE B176 (md table 3) |
    | b | m | 0.75 | half the distance between rail contact points (md) |
    | default_band | m | (1, 120) | project default (no band in the md) |
    """

    name: str = "german_low"
    source: str = "German spectra (ORE B176), low disturbance"
    A_v: float = 4.032e-7
    A_a: float = 2.119e-7
    A_g: float = 5.32e-8
    omega_c: float = 0.8246
    omega_r: float = 0.0206
    omega_s: float = 0.4380
    b: float = 0.75
    default_band: tuple[float, float] = (1.0, 120.0)

    def angular_psd(self, component: str, omega):
        """The source's one-sided S(Omega) in m^2/(rad/m) (cross level as a height difference)."""
        o2 = np.asarray(omega, dtype=float) ** 2
        oc2, or2, os2 = self.omega_c**2, self.omega_r**2, self.omega_s**2
        base = oc2 / ((o2 + or2) * (o2 + oc2))
        if component == "vertical":
            return self.A_v * base
        if component == "alignment":
            return self.A_a * base
        if component == "cross_level":
            angle = (self.A_v / self.b**2) * base * o2 / (o2 + os2)
            return (2.0 * self.b) ** 2 * angle
        if component == "gauge":
            return self.A_g * base * o2 / (o2 + os2)
        raise ValueError(f"{self.name}: component {component!r}; expected {COMBINATION_NAMES}")

    def _combination_psd(self, component, f):
        return cyclic_from_angular(lambda o: self.angular_psd(component, o), f)


@dataclass(frozen=True)
class FRASpectrum(_CombinationSpectrumMixin):
    """US FRA track classes 1..6 (Garg & Dukkipati 1984), Omega in rad/m, S in cm^2/(rad/m).

    ``S_v = k A_v Oc^2 / (O^2 (O^2 + Oc^2))``, ``S_a`` the same with ``A_a``, and cross level =
    gauge ``= 4 k A_v Oc^2 / ((O^2 + Oc^2)(O^2 + Os^2))``; one-sided, converted by :data:`CM2`
    and :func:`cyclic_from_angular`.

    | parameter | unit | default | source |
    |---|---|---|---|
    | track_class | - | 4 | FRA class (md table 4) |
    | A_v, A_a | cm^2 rad/m | 0.5376, 0.3027 | md table 4 |
    | omega_s | rad/m | 1.1312 | md table 4 |
    | omega_c | rad/m | 0.8245 | md section 4 |
    | k | - | 0.25 | md section 4 |
    | default_band | m | (1.524, 304.8) | 5-1000 ft, the FRA spectra's stated range |
    """

    name: str = "fra_class_4"
    source: str = "US FRA track class 4 (as commonly cited, e.g. Garg & Dukkipati 1984)"
    track_class: int = 4
    A_v: float = 0.5376
    A_a: float = 0.3027
    omega_s: float = 1.1312
    omega_c: float = 0.8245
    k: float = 0.25
    default_band: tuple[float, float] = (1.524, 304.8)

    def angular_psd(self, component: str, omega):
        """The source's one-sided S(Omega), converted to m^2/(rad/m)."""
        o2 = np.asarray(omega, dtype=float) ** 2
        oc2 = self.omega_c**2
        if component in ("vertical", "alignment"):
            a = self.A_v if component == "vertical" else self.A_a
            return CM2 * self.k * a * oc2 / (o2 * (o2 + oc2))
        if component in ("cross_level", "gauge"):
            return CM2 * 4.0 * self.k * self.A_v * oc2 / ((o2 + oc2) * (o2 + self.omega_s**2))
        raise ValueError(f"{self.name}: component {component!r}; expected {COMBINATION_NAMES}")

    def _combination_psd(self, component, f):
        return cyclic_from_angular(lambda o: self.angular_psd(component, o), f)


# FRA classes (md table 4): class -> (A_v, A_a, Omega_s)
_FRA_TABLE = {
    1: (1.2107, 3.3634, 0.6046),
    2: (1.0181, 1.2107, 0.9308),
    3: (0.6816, 0.4128, 0.8520),
    4: (0.5376, 0.3027, 1.1312),
    5: (0.2095, 0.0762, 0.8209),
    6: (0.0339, 0.0339, 0.4380),
}
FRA = {
    c: FRASpectrum(
        name=f"fra_class_{c}",
        source=f"US FRA track class {c} (as commonly cited, e.g. Garg & Dukkipati 1984)",
        track_class=c,
        A_v=av,
        A_a=aa,
        omega_s=os_,
    )
    for c, (av, aa, os_) in _FRA_TABLE.items()
}
TRUNK_LINE = ChineseTrunkLineSpectrum()
HIGH_SPEED = ChineseHighSpeedSpectrum()
GERMAN_LOW = GermanSpectrum()
GERMAN_HIGH = GermanSpectrum(
    name="german_high",
    source="German spectra (ORE B176), high disturbance",
    A_v=1.080e-6,
    A_a=6.125e-7,
    A_g=1.032e-7,
)
#: Every built-in spectrum by name.
SPECTRA = {s.name: s for s in (TRUNK_LINE, HIGH_SPEED, GERMAN_LOW, GERMAN_HIGH, *FRA.values())}


def get_spectrum(spectrum):
    """A spectrum object from itself or its name (case-insensitive, ``-`` or ``_``)."""
    if not isinstance(spectrum, str):
        if not all(hasattr(spectrum, a) for a in ("psd", "primary", "generated", "basis")):
            raise TypeError(f"{spectrum!r} is not a spectrum or a spectrum name")
        return spectrum
    key = spectrum.strip().lower().replace("-", "_")
    if key not in SPECTRA:
        raise ValueError(f"unknown spectrum {spectrum!r}; expected one of {sorted(SPECTRA)}")
    return SPECTRA[key]
