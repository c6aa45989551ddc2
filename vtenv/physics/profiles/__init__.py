"""Wheel and rail profiles for the contact search (set-up code, run once; plain numpy/scipy).

Conventions (fixed for the contact geometry kernel; all lengths in metres):

* A profile is a graph over a side-local lateral coordinate ``lateral``, positive OUTWARD (towards
  the field side, away from the track centre line), the same for the left and right side (the
  geometry mirrors the right side).
* Wheel: ``lateral = 0`` at the tape circle (nominal rolling circle), flange on the negative side
  (flange back near -0.070 m). ``height`` is the radius increase over the nominal rolling radius:
  positive towards the flange tip (S1002 tip at +0.028 m): SIMPACK's wheel z after its flags.
* Rail: ``lateral`` as in the UIC60 file (origin near the top of the head, gauge side negative).
  ``height`` is UP positive, with the top of rail (highest point of the mounted, i.e. inclined,
  section) at 0. SIMPACK's rail z points down, so ``height = -z``.

Two representations:

* :class:`Profile`: the section as read or constructed, points in order along the section from the
  flange/gauge side to the field side. It may include near-vertical parts (the flange back, the
  gauge face of the rail) that are not a graph over ``lateral``; they are needed for the gauge point
  and the flange back, but never for contact.
* :class:`UniformProfile`: what the numba kernel consumes: height, slope and second derivative on a
  uniform lateral grid, all three from one C2 representation, over the graph part of the profile
  only (see :func:`resample`).

Sources: the data files and their README (``vtenv/data/profiles``), the LMA arc construction in
``lma_tread_geometry.md`` (project notes, recovered from a public TB/T 449 coordinate table), and
the SIMPACK profile format as documented in SIMPACK's profile files and implemented in CONTACT's
reader (Vollebregt, ``read_simpack_profile``, Apache-2.0; its order of the processing steps is the
one used here).

The package's modules, in the order they build on each other: :mod:`.section` (the types, the
constants, cleaning and the graph part, gauge point and flange back), :mod:`.readers` (files),
:mod:`.wheels` and :mod:`.rails` (built-in profiles and inclination), :mod:`.smoothing` (smoothing
and resampling), :mod:`.loading` (a profile by name or file). Every name is importable from
``vtenv.physics.profiles``.
"""

from __future__ import annotations

from vtenv.physics.profiles import rails, readers, section, wheels
from vtenv.physics.profiles.loading import load_rail, load_wheel
from vtenv.physics.profiles.rails import (
    UPRIGHT_TOLERANCE,
    InclinedSectionError,
    chn60_rail,
    chn60_upright,
    crowned_rail,
    incline_rail,
    mounted_inclination,
    parse_inclination,
    section_inclination,
    uic60_constructed,
    uic60_rail,
    uic60_upright,
)
from vtenv.physics.profiles.readers import (
    read_simpack_profile,
    read_text_profile,
)
from vtenv.physics.profiles.section import (
    BUILTIN_RAILS,
    BUILTIN_WHEELS,
    DEFAULT_MAX_SLOPE,
    DEFAULT_RESOLUTION,
    DEFAULT_STEP,
    DUPLICATE_TOLERANCE,
    MAX_INCLINATION,
    MIN_POINTS,
    AnalyticShape,
    Profile,
    ProfileError,
    UniformProfile,
    flange_back_lateral,
    gauge_point_lateral,
)
from vtenv.physics.profiles.smoothing import resample
from vtenv.physics.profiles.wheels import (
    CONE_TREAD,
    conical_wheel,
    lma_wheel,
    s1002_wheel,
)

# helpers tests/physics/test_profiles.py checks directly, where they were before the split
_element_values = wheels._element_values
_graph_range = section._graph_range
_head_elements = rails._head_elements
_lma_elements = wheels._lma_elements
_make_profile = section._make_profile
_simpack_points = readers._simpack_points
_uic60_file = rails._uic60_file

__all__ = [
    "AnalyticShape",
    "BUILTIN_RAILS",
    "BUILTIN_WHEELS",
    "CONE_TREAD",
    "DEFAULT_MAX_SLOPE",
    "DEFAULT_RESOLUTION",
    "DEFAULT_STEP",
    "DUPLICATE_TOLERANCE",
    "MAX_INCLINATION",
    "MIN_POINTS",
    "Profile",
    "ProfileError",
    "UPRIGHT_TOLERANCE",
    "UniformProfile",
    "conical_wheel",
    "crowned_rail",
    "flange_back_lateral",
    "gauge_point_lateral",
    "incline_rail",
    "InclinedSectionError",
    "section_inclination",
    "chn60_rail",
    "chn60_upright",
    "lma_wheel",
    "load_rail",
    "load_wheel",
    "mounted_inclination",
    "parse_inclination",
    "read_simpack_profile",
    "read_text_profile",
    "resample",
    "s1002_wheel",
    "uic60_constructed",
    "uic60_rail",
    "uic60_upright",
]
