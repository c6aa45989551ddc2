"""Random track irregularity from published PSDs, measured geometry, and the kernel's lookup.

Conventions (fixed here, tested in ``tests/physics/test_irregularity.py``):

* Frame: track X forward, Y to the LEFT, Z UP (``vtenv/physics/contact/layout.py``). Per rail:
  ``zL, zR`` vertical (> 0 rail higher), ``yL, yR`` lateral (> 0 rail displaced to the LEFT).
* Combinations: vertical profile ``(zL + zR) / 2``, cross level ``zL - zR`` (> 0 left rail
  higher, the sense of the design superelevation), alignment ``(yL + yR) / 2`` (> 0 centre line
  to the left), gauge ``yL - yR`` (> 0 WIDER gauge: the left rail further left and/or the right
  rail further right). Hence ``zL = v + c/2, zR = v - c/2, yL = a + g/2, yR = a - g/2``.
* PSDs: ONE internal convention, the one-sided PSD ``G(f)`` in m^2/(cycle/m) against the spatial
  frequency ``f`` in cycles/m, with ``variance = integral_0^inf G(f) df``. Sources in rad/m are
  converted once by :func:`cyclic_from_angular` (``G(f) = 2 pi S(2 pi f)``, same variance over
  the same band); mm^2 and cm^2 by :data:`MM2` and :data:`CM2`.

Generation (:func:`generate`): inverse real FFT of a Hermitian spectrum with uniformly random
phases and deterministic amplitudes ``sqrt(2 G(f_k) df)`` (the random-phase method; the
realisation is periodic over its own length). Band limiting is a SMOOTH taper: full power for
wavelengths inside the band, a cos^2 ramp in log-frequency over a factor :data:`TAPER_RATIO` on
each side, zero beyond, so no hard-edge ringing. Rates ``d/ds`` are the exact derivatives of the
trigonometric series (spectral, ``2 pi i f``). Each spectral component draws its phases from its
own child ``SeedSequence(seed, spawn_key=(IRR_index,))``, so adding or dropping a component never
changes the others.

The kernel reads the rows of :attr:`Irregularity.table` with :func:`irregularity_at`; beyond
either end of the table every row is CLAMPED to its end value (no periodic wrap, no zero step):
:func:`generate` always returns at least ``length_m``, and the simulator calls
:meth:`Irregularity.check_covers` for its run before starting.

The spectra (:data:`SPECTRA`), the row names ``IRR_*`` and ``COMPONENT_NAMES`` and the unit
conversions are defined in :mod:`vtenv.physics.track.irregularity_spectra` and re-exported here.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.fft import next_fast_len

from vtenv._jit import njit
from vtenv.physics.grid import grid_interval
from vtenv.physics.track.irregularity_spectra import (
    CM2,
    COMBINATION_NAMES,
    COMPONENT_NAMES,
    FRA,
    GERMAN_HIGH,
    GERMAN_LOW,
    HIGH_SPEED,
    IRR_ALIGNMENT,
    IRR_COMPONENTS,
    IRR_CROSS_LEVEL,
    IRR_D_ALIGNMENT,
    IRR_D_CROSS_LEVEL,
    IRR_D_GAUGE,
    IRR_D_LATERAL_LEFT,
    IRR_D_LATERAL_RIGHT,
    IRR_D_VERTICAL,
    IRR_D_VERTICAL_LEFT,
    IRR_D_VERTICAL_RIGHT,
    IRR_GAUGE,
    IRR_LATERAL_LEFT,
    IRR_LATERAL_RIGHT,
    IRR_SIZE,
    IRR_VERTICAL,
    IRR_VERTICAL_LEFT,
    IRR_VERTICAL_RIGHT,
    MM2,
    RAIL_NAMES,
    SPECTRA,
    TAPER_RATIO,
    TRUNK_LINE,
    TWO_PI,
    ChineseHighSpeedSpectrum,
    ChineseTrunkLineSpectrum,
    FRASpectrum,
    GermanSpectrum,
    PowerLaw,
    angular_from_cyclic,
    band_weight,
    cyclic_from_angular,
    get_spectrum,
)

__all__ = [
    "CM2",
    "COMBINATION_NAMES",
    "COMPONENT_NAMES",
    "FRA",
    "GERMAN_HIGH",
    "GERMAN_LOW",
    "HIGH_SPEED",
    "IRR_ALIGNMENT",
    "IRR_COMPONENTS",
    "IRR_CROSS_LEVEL",
    "IRR_D_ALIGNMENT",
    "IRR_D_CROSS_LEVEL",
    "IRR_D_GAUGE",
    "IRR_D_LATERAL_LEFT",
    "IRR_D_LATERAL_RIGHT",
    "IRR_D_VERTICAL",
    "IRR_D_VERTICAL_LEFT",
    "IRR_D_VERTICAL_RIGHT",
    "IRR_GAUGE",
    "IRR_LATERAL_LEFT",
    "IRR_LATERAL_RIGHT",
    "IRR_SIZE",
    "IRR_VERTICAL",
    "IRR_VERTICAL_LEFT",
    "IRR_VERTICAL_RIGHT",
    "MM2",
    "RAIL_NAMES",
    "SPECTRA",
    "TAPER_RATIO",
    "TRUNK_LINE",
    "ChineseHighSpeedSpectrum",
    "ChineseTrunkLineSpectrum",
    "FRASpectrum",
    "GermanSpectrum",
    "Irregularity",
    "PowerLaw",
    "angular_from_cyclic",
    "band_weight",
    "cyclic_from_angular",
    "generate",
    "get_spectrum",
    "irregularity_at",
    "fade_in",
    "dipped_joint",
    "read_csv",
]


# --- realisations -----------------------------------------------------------------------------
def _rows(index: int, doc: str):
    return property(lambda self: self.table[index], doc=doc)


@dataclass(frozen=True, eq=False)
class Irregularity:
    """A track irregularity on a uniform grid: every component and its s-derivative.

    | parameter | unit | default | meaning / source |
    |---|---|---|---|
    | s | m | - | ``s0 + i step``, at least 2 points |
    | table | m, m/m | - | ``(IRR_SIZE, n)``: rows ``IRR_*`` (values) and ``IRR_D_*`` (d/ds) |
    | spectrum | - | - | spectrum name, or ``"measured:<file>"`` |
    | band | m | - | (lambda_min, lambda_max) of a generated one, else None |
    | seed | - | - | the SeedSequence entropy it was drawn with (reproduces it), else None |

    Named views: ``vertical_left`` (zL), ``vertical_right`` (zR), ``lateral_left`` (yL),
    ``lateral_right`` (yR), ``vertical``, ``alignment``, ``cross_level``, ``gauge`` and
    ``d_<name>``. A positive ``gauge`` is a wider gauge (``yL - yR`` with Y to the left).
    """

    s: np.ndarray
    table: np.ndarray
    spectrum: str
    band: tuple[float, float] | None = None
    seed: int | None = None
    s0: float = field(init=False)
    step: float = field(init=False)

    def __post_init__(self):
        s = np.ascontiguousarray(self.s, dtype=float)
        table = np.ascontiguousarray(self.table, dtype=float)
        if s.ndim != 1 or s.size < 2 or table.shape != (IRR_SIZE, s.size):
            raise ValueError(
                f"Irregularity: s {s.shape} and table {table.shape}; expected n >= 2 and "
                f"({IRR_SIZE}, n)"
            )
        step = (s[-1] - s[0]) / (s.size - 1)
        if not step > 0.0 or np.max(np.abs(np.diff(s) - step)) > 1e-9 * max(1.0, abs(s[-1])):
            raise ValueError("Irregularity: s must be a uniform increasing grid")
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "table", table)
        object.__setattr__(self, "s0", float(s[0]))
        object.__setattr__(self, "step", float(step))

    vertical_left = _rows(IRR_VERTICAL_LEFT, "zL (m), left rail vertical, > 0 up")
    vertical_right = _rows(IRR_VERTICAL_RIGHT, "zR (m), right rail vertical, > 0 up")
    lateral_left = _rows(IRR_LATERAL_LEFT, "yL (m), left rail lateral, > 0 to the left")
    lateral_right = _rows(IRR_LATERAL_RIGHT, "yR (m), right rail lateral, > 0 to the left")
    vertical = _rows(IRR_VERTICAL, "vertical profile (zL + zR) / 2 (m)")
    alignment = _rows(IRR_ALIGNMENT, "alignment (yL + yR) / 2 (m)")
    cross_level = _rows(IRR_CROSS_LEVEL, "cross level zL - zR (m), > 0 left rail higher")
    gauge = _rows(IRR_GAUGE, "gauge yL - yR (m), > 0 wider")
    d_vertical_left = _rows(IRR_D_VERTICAL_LEFT, "d zL / ds (m/m)")
    d_vertical_right = _rows(IRR_D_VERTICAL_RIGHT, "d zR / ds (m/m)")
    d_lateral_left = _rows(IRR_D_LATERAL_LEFT, "d yL / ds (m/m)")
    d_lateral_right = _rows(IRR_D_LATERAL_RIGHT, "d yR / ds (m/m)")
    d_vertical = _rows(IRR_D_VERTICAL, "d vertical / ds (m/m)")
    d_alignment = _rows(IRR_D_ALIGNMENT, "d alignment / ds (m/m)")
    d_cross_level = _rows(IRR_D_CROSS_LEVEL, "d cross level / ds (m/m)")
    d_gauge = _rows(IRR_D_GAUGE, "d gauge / ds (m/m)")

    def component(self, name: str) -> np.ndarray:
        """A row by name (``COMPONENT_NAMES``, or ``d_`` + one of them)."""
        rate = name.startswith("d_")
        base = name[2:] if rate else name
        if base not in COMPONENT_NAMES:
            raise ValueError(f"unknown component {name!r}; expected one of {COMPONENT_NAMES}")
        return self.table[COMPONENT_NAMES.index(base) + (IRR_COMPONENTS if rate else 0)]

    def kernel_args(self) -> tuple:
        """``(s0, ds, table)`` for :func:`irregularity_at`."""
        return self.s0, self.step, self.table

    def check_covers(self, s_min: float, s_max: float) -> None:
        """Raise if ``[s_min, s_max]`` (m, the run) is not inside the table (no clamped values)."""
        if s_min < self.s[0] or s_max > self.s[-1]:
            raise ValueError(
                f"irregularity {self.spectrum!r} covers s = {self.s[0]:g} .. {self.s[-1]:g} m; "
                f"the run needs {s_min:g} .. {s_max:g} m (generate a longer one)"
            )


def _assemble(s, basis: str, values: np.ndarray, rates: np.ndarray, **meta) -> Irregularity:
    """Irregularity from (4, n) values and rates of the basis ``"rails"`` (RAIL_NAMES order) or
    ``"combinations"`` (COMBINATION_NAMES order); the other four are derived exactly as stated in
    the module docstring (so a generated component never depends on the others' round-off)."""
    table = np.empty((IRR_SIZE, s.size))
    for off, r in ((0, values), (IRR_COMPONENTS, rates)):
        if basis == "rails":
            zl, zr, yl, yr = r
            v, a, c, g = 0.5 * (zl + zr), 0.5 * (yl + yr), zl - zr, yl - yr
        else:
            v, a, c, g = r
            zl, zr, yl, yr = v + 0.5 * c, v - 0.5 * c, a + 0.5 * g, a - 0.5 * g
        for index, x in enumerate((zl, zr, yl, yr, v, a, c, g)):
            table[off + index] = x
    return Irregularity(s=s, table=table, **meta)


def generate(
    spectrum,
    length_m: float,
    step_m: float = 0.25,
    wavelength_band: tuple[float, float] | None = None,
    seed: int | None = None,
    components: Sequence[str] | None = None,
) -> Irregularity:
    """A random realisation of ``spectrum`` (object or name, see :data:`SPECTRA`).

    | parameter | unit | default | meaning |
    |---|---|---|---|
    | length_m | m | - | the realisation covers at least ``[0, length_m]`` |
    | step_m | m | 0.25 | grid spacing; Nyquist ``1/(2 step)`` must exceed the tapered band |
    | wavelength_band | m | spectrum's ``default_band`` | (lambda_min, lambda_max), full power |
    | seed | - | None (fresh entropy, recorded in ``.seed``) | SeedSequence entropy |
    | components | - | all of ``spectrum.generated`` | the generated ones kept; others are 0 |

    The period (and length) is ``N step`` with ``N`` an FFT-friendly size, at least
    ``max(length_m, 2 TAPER_RATIO lambda_max)`` so the longest waves have several lines. A
    spectrum given per rail (basis ``"rails"``) generates zL, zR, yL, yR; one given as
    combinations generates vertical, alignment, cross level and gauge; the rest is derived
    (module docstring). Every output's expected PSD is ``spectrum.psd(name, f) band_weight(f)``.
    """
    spec = get_spectrum(spectrum)
    band = tuple(float(x) for x in (wavelength_band or spec.default_band))
    if not (len(band) == 2 and 0.0 < band[0] < band[1] and math.isfinite(band[1])):
        raise ValueError(f"generate: wavelength_band = {band!r}; expected 0 < min < max (m)")
    if not (math.isfinite(step_m) and step_m > 0.0):
        raise ValueError(f"generate: step_m = {step_m!r}; expected > 0 m")
    if TAPER_RATIO / band[0] > 0.5 / step_m:
        raise ValueError(
            f"generate: step_m = {step_m} m cannot carry wavelengths down to "
            f"{band[0] / TAPER_RATIO:g} m (band {band} with its taper); expected step_m <= "
            f"{band[0] / (2.0 * TAPER_RATIO):g} m"
        )
    if not (math.isfinite(length_m) and length_m > 0.0):
        raise ValueError(f"generate: length_m = {length_m!r}; expected > 0 m")
    keep = tuple(spec.generated if components is None else components)
    for c in keep:
        if c not in spec.generated:
            raise ValueError(f"generate: component {c!r}; {spec.name} generates {spec.generated}")

    period = max(length_m, 2.0 * TAPER_RATIO * band[1])
    n = next_fast_len(int(math.ceil(period / step_m)) + 1, real=True)
    f = np.fft.rfftfreq(n, d=step_m)
    df = 1.0 / (n * step_m)
    weight = band_weight(f, band)
    on = weight > 0.0
    fo = f[on]

    root = np.random.SeedSequence(seed)
    entropy = root.entropy
    phasors = {}
    for key in sorted({d for c in keep for d in spec.depends(c)}):
        rng = np.random.default_rng(
            np.random.SeedSequence(entropy, spawn_key=(COMPONENT_NAMES.index(key),))
        )
        phasors[key] = np.exp(1j * rng.uniform(0.0, TWO_PI, f.size))[on]

    # X_k = (N/2) a_k e^{i theta_k} with a_k = sqrt(2 G_k df): one cosine of amplitude a_k per line
    scale = 0.5 * n * np.sqrt(2.0 * df * weight[on])
    prim = {}
    for c in spec.generated:
        line = np.zeros(f.size, dtype=complex)
        if c in keep:
            g = spec.psd(c, fo)
            ok = np.isfinite(g) & (g > 0.0)
            if not np.all(ok):
                raise ValueError(
                    f"{spec.name}: PSD of {c} is {g[~ok][0]!r} at f = {fo[~ok][0]:g} 1/m in the "
                    f"band {band} m; expected a finite positive PSD"
                )
            line[on] = scale * spec.primary(c, fo, phasors)
        prim[c] = line
    lines = np.array([prim[k] for k in spec.generated])
    lines[:, 0] = 0.0
    if n % 2 == 0:
        lines[:, -1] = 0.0  # Nyquist line: zero under the taper anyway
    values = np.fft.irfft(lines, n=n, axis=1)
    rates = np.fft.irfft(lines * (1j * TWO_PI * f), n=n, axis=1)
    s = np.arange(n) * step_m
    return _assemble(s, spec.basis, values, rates, spectrum=spec.name, band=band, seed=entropy)


# --- measured geometry ------------------------------------------------------------------------
def read_csv(path, step_m: float | None = None) -> Irregularity:
    """Measured irregularity from a CSV file with a header row (``#`` lines are comments).

    Columns: ``s_m`` (m, strictly increasing) and any of ``vertical_left``, ``vertical_right``,
    ``lateral_left``, ``lateral_right`` with the suffix ``_m`` or ``_mm``, in THIS module's
    frame (vertical up, lateral to the LEFT; convert a recording car's convention first).
    Missing rails are zero. A non-uniform ``s`` (or a given ``step_m``) is resampled linearly
    onto a uniform grid from the first ``s``; rates are second-order finite differences.
    Errors name the file, the line and the column.
    """
    path = Path(path)
    with path.open(newline="") as fh:
        lines = [(i + 1, row) for i, row in enumerate(csv.reader(fh))]
    lines = [(i, r) for i, r in lines if r and not r[0].lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: no header row; expected columns s_m and rail columns")
    header_line, header = lines[0]
    header = [h.strip() for h in header]
    if "s_m" not in header:
        raise ValueError(f"{path}: line {header_line}: no column 's_m' in {header}")
    columns = {}
    for rail in RAIL_NAMES:
        have = [
            (suffix, scale)
            for suffix, scale in (("_m", 1.0), ("_mm", 1e-3))
            if rail + suffix in header
        ]
        if len(have) == 2:
            raise ValueError(f"{path}: both {rail}_m and {rail}_mm; expected one of them")
        if have:
            columns[rail] = (header.index(rail + have[0][0]), have[0][1], rail + have[0][0])
    if not columns:
        raise ValueError(
            f"{path}: line {header_line}: none of the columns "
            f"{[r + '_m' for r in RAIL_NAMES]} (or _mm) in {header}"
        )
    s_col = header.index("s_m")
    data = lines[1:]
    if len(data) < 2:
        raise ValueError(f"{path}: {len(data)} data rows; expected at least 2")
    s = np.empty(len(data))
    values = np.zeros((4, len(data)))
    wanted = [("s_m", s_col, 1.0, None)] + [
        (name, col, scale, RAIL_NAMES.index(rail)) for rail, (col, scale, name) in columns.items()
    ]
    for k, (lineno, row) in enumerate(data):
        if len(row) != len(header):
            raise ValueError(
                f"{path}: line {lineno}: {len(row)} fields; expected {len(header)} as in the header"
            )
        for name, col, scale, slot in wanted:
            text = row[col].strip()
            try:
                x = float(text)
            except ValueError:
                raise ValueError(
                    f"{path}: line {lineno}, column {name}: {text!r} is not a number"
                ) from None
            if not math.isfinite(x):
                raise ValueError(f"{path}: line {lineno}, column {name}: {text!r} (NaN or inf)")
            if slot is None:
                s[k] = x
            else:
                values[slot, k] = x * scale
        if k > 0 and s[k] <= s[k - 1]:
            raise ValueError(
                f"{path}: line {lineno}: s_m = {s[k]:g} after {s[k - 1]:g}; expected s_m "
                "strictly increasing"
            )
    ds = np.diff(s)
    step = float(np.median(ds)) if step_m is None else float(step_m)
    if not step > 0.0:
        raise ValueError(f"{path}: step_m = {step_m!r}; expected > 0 m")
    if step_m is None and np.max(np.abs(ds - step)) <= 1e-6 * step:
        grid = s[0] + np.arange(s.size) * step
    else:
        grid = s[0] + np.arange(int(math.floor((s[-1] - s[0]) / step + 1e-9)) + 1) * step
        if grid.size < 2:
            raise ValueError(f"{path}: step {step} m longer than the data ({s[-1] - s[0]} m)")
        values = np.array([np.interp(grid, s, v) for v in values])
    rates = np.gradient(values, step, axis=1)
    return _assemble(grid, "rails", values, rates, spectrum=f"measured:{path.name}")


# --- kernel lookup ----------------------------------------------------------------------------
@njit
def irregularity_at(s, s0, ds, table, out):
    """Every component of ``table`` and its s-derivative at distance ``s`` (m) into ``out``.

    ``table`` is ``(IRR_SIZE, n)``: values in rows ``IRR_*`` and their exact s-derivatives in
    rows ``IRR_D_*``. Each value is interpolated by the cubic Hermite through the neighbouring
    values and derivatives, and its derivative is that cubic's derivative, so position and rate
    are consistent and smooth (C1). Linear interpolation would put a slope kink at every grid
    point, an excitation at V / ds (178 Hz at 160 km/h on a 0.25 m grid) right where a wheelset
    bounces on its Hertz contact over rigid rails. Beyond either end each row is held at its end
    value (see :meth:`Irregularity.check_covers`). No allocation; returns ``out``.
    """
    i, t = grid_interval(s, s0, ds, table.shape[1])
    t2 = t * t
    t3 = t2 * t
    h00 = 2.0 * t3 - 3.0 * t2 + 1.0
    h10 = t3 - 2.0 * t2 + t
    h01 = -2.0 * t3 + 3.0 * t2
    h11 = t3 - t2
    d00 = (6.0 * t2 - 6.0 * t) / ds
    d10 = 3.0 * t2 - 4.0 * t + 1.0
    d01 = (-6.0 * t2 + 6.0 * t) / ds
    d11 = 3.0 * t2 - 2.0 * t
    for k in range(IRR_COMPONENTS):
        y0 = table[k, i]
        y1 = table[k, i + 1]
        m0 = table[IRR_COMPONENTS + k, i]
        m1 = table[IRR_COMPONENTS + k, i + 1]
        out[k] = h00 * y0 + h10 * ds * m0 + h01 * y1 + h11 * ds * m1
        out[IRR_COMPONENTS + k] = d00 * y0 + d10 * m0 + d01 * y1 + d11 * m1
    return out


def dipped_joint(
    position: float,
    depth: float,
    half_length: float,
    s_range: tuple[float, float],
    step: float = 0.01,
) -> Irregularity:
    """A dipped rail joint on both rails: a V-shaped vertical dip of ``depth`` (m, > 0 down)
    whose flanks run ``half_length`` (m) either side of ``position`` (the joint), i.e. a dip
    angle of depth / half_length each side (the classical P1/P2 impact case, Jenkins et al.
    1974). Sampled every ``step`` m over ``s_range``, exact slopes (the kink is resolved to the
    grid)."""
    if not (depth > 0.0 and half_length > 0.0 and step > 0.0):
        raise ValueError(
            f"dipped_joint: depth = {depth!r} m, half_length = {half_length!r} m, step = "
            f"{step!r} m; expected all > 0"
        )
    lo, hi = s_range
    s = lo + step * np.arange(int(math.ceil((hi - lo) / step)) + 1)
    u = s - position
    inside = np.abs(u) < half_length
    z = np.where(inside, -depth * (1.0 - np.abs(u) / half_length), 0.0)
    dz = np.where(inside, depth / half_length * np.sign(u), 0.0)
    table = np.zeros((IRR_SIZE, s.size))
    for row in (IRR_VERTICAL_LEFT, IRR_VERTICAL_RIGHT, IRR_VERTICAL):
        table[row] = z
        table[IRR_COMPONENTS + row] = dz
    return Irregularity(s=s, table=table, spectrum=f"dipped_joint:{depth * 1e3:g}mm")


def fade_in(irregularity: Irregularity, start: float, length: float) -> Irregularity:
    """``irregularity`` zero before ``start`` (m) and faded in by a cos^2 ramp over ``length``.

    The rates stay the exact s-derivatives of the faded values (product rule). A car starts from
    its equilibrium on perfect track: switching a few millimetres of irregularity on under its
    wheels at t = 0 would be an impulsive start.
    """
    if not (math.isfinite(start) and length > 0.0):
        raise ValueError(
            f"fade_in: start = {start!r} m, length = {length!r} m; expected finite, length > 0"
        )
    s = irregularity.s
    x = np.clip((s - start) / length, 0.0, 1.0)
    w = 0.5 - 0.5 * np.cos(np.pi * x)
    dw = np.where((x > 0.0) & (x < 1.0), 0.5 * np.pi / length * np.sin(np.pi * x), 0.0)
    n = IRR_COMPONENTS
    table = np.asarray(irregularity.table)
    faded = np.vstack([table[:n] * w, table[n:] * w + table[:n] * dw])
    return Irregularity(s=s, table=np.ascontiguousarray(faded), spectrum=irregularity.spectrum,
                        band=irregularity.band, seed=irregularity.seed)  # fmt: skip
