"""Names of every slot in the contact kernels' packed arrays (the one place they are named).

Kernels exchange plain float64 arrays; these integer constants are the only way code outside a
kernel refers to a slot. Nothing anywhere writes ``result[..., 7]``.

Frames (fixed here, tested in ``tests/physics/test_geometry.py``):

* Track frame O-XYZ, right-handed: X forward (direction of travel), Y to the LEFT, Z UP.
* Wheelset: lateral shift Y, vertical Z (of its centre, from the nominal height r0 above the top of
  rail), roll ``phi`` about the yawed X axis (positive lifts the left wheel), yaw ``psi`` about Z
  (positive turns the leading end to the left). Orientation matrix R = Rz(psi) Rx(phi).
* Side-local coordinates: each side is computed as if it were the left one. ``side`` = +1 left,
  -1 right; the side-local lateral is ``l = side * Y`` (positive outward, to the field side), and
  roll, yaw, rail lateral shift and rail torsion are multiplied by ``side`` too (the mirror image
  across the X-Z plane flips rotations about X and Z).
* Contact frame at each patch (on the rail surface): e1 = X (rolling direction), e3 the outward
  normal of the rail surface (towards the wheel), e2 = e3 x e1 (tangent, pointing to +Y on
  either side). ``CONTACT_ANGLE`` is the side-local angle of e3 from the vertical: positive when
  the normal leans towards the track centre (flange contact gives about +70 deg).
"""

# --- wheel profile parameters (``wheel_meta``) -----------------------------------------------
WHEEL_START = 0  # m, side-local lateral of sample 0 of the wheel profile (tape circle at 0)
WHEEL_STEP = 1  # m, grid spacing of the wheel profile
WHEEL_NOMINAL_RADIUS = 2  # m, rolling radius r0 at the tape circle
WHEEL_TAPE_LATERAL = 3  # m, lateral distance of the tape circle from the wheelset centre
WHEEL_FLANGE_ZONE_END = 4  # m, profile lateral below which a point belongs to the flange zone
WHEEL_SECOND_DERIVATIVE_MAX = 5  # 1/m, the largest |d2 height / d lateral2| of the profile
WHEEL_META_SIZE = 6

# --- rail profile and placement parameters (``rail_meta``) ------------------------------------
RAIL_START = 0  # m, rail-profile lateral of sample 0
RAIL_STEP = 1  # m, grid spacing
RAIL_ORIGIN_LATERAL = 2  # m, side-local track lateral of the rail profile's origin (undeformed)
RAIL_TORSION_DEPTH = 3  # m, depth below the top of rail of the rail's torsion (roll) axis
RAIL_GAP_REFERENCE = 4  # m, minimum gap of the centred wheelset at Z = 0 (the paper's dZ_0)
RAIL_SECOND_DERIVATIVE_MAX = 5  # 1/m, the largest |d2 height / d lateral2| of the profile
RAIL_META_SIZE = 6

# --- profile tables: rows of the (3, n) arrays -------------------------------------------------
PROFILE_HEIGHT = 0  # m: wheel radius increase / rail height (up)
PROFILE_SLOPE = 1  # d height / d lateral
PROFILE_SECOND_DERIVATIVE = 2  # d2 height / d lateral2, 1/m
# Rows 3-6: the cubic Hermite of interval i as c0 + t (c1 + t (c2 + t c3)), t in [0, 1), so the
# scan's lookup is one index and three multiply-adds (the last column is unused).
PROFILE_CUBIC_0 = 3
PROFILE_CUBIC_1 = 4
PROFILE_CUBIC_2 = 5
PROFILE_CUBIC_3 = 6
# Rows 7, 8: the least and the greatest d2 height / d lateral2 of the stored cubics within
# +-BOUND_HALF_WIDTH of each sample (1/m), from which the search bounds how far the gap can dip
# between two scanned sections (the wheel's and the rail's second derivatives largely cancel on
# a conformal tread, which a bound on their magnitudes alone would not see).
PROFILE_SECOND_DERIVATIVE_MIN = 7
PROFILE_SECOND_DERIVATIVE_MAX = 8
PROFILE_ROWS = 9
BOUND_HALF_WIDTH = 0.6e-3  # m: half the coarse scan's 1 mm step and a margin

# --- geometry result of one patch (``patch[k, FIELD]``), k < MAX_PATCHES ------------------------
# One patch per local minimum of the vertical gap along the trace line that penetrates (or comes
# within the search's report band of the rail), deepest first when there are more than
# MAX_PATCHES, stored in order of wheel-profile lateral (flange side first) by the geometry; the
# wheel's contact (wheel.py) then moves each patch to the slot that followed it last step.
MAX_PATCHES = 4

IN_SEARCH = 0  # 1.0 when this slot holds a minimum the search found, else 0.0
# m, vertical gap at the patch's minimum minus the reference gap (the paper's dZ - dZ_0); < 0
# means compression (the patch's penetration).
GAP = 1
WHEEL_LATERAL = 2  # m, wheel-profile lateral of the contact point
RAIL_LATERAL = 3  # m, rail-profile lateral of the contact point (rail-local)
OFFSET_X = 4  # m, contact point minus wheelset centre, track frame (true signs, not side-local)
OFFSET_Y = 5
OFFSET_Z = 6
CONTACT_ANGLE = 7  # rad, side-local angle of the rail-surface normal from vertical (track frame)
WHEEL_CONTACT_ANGLE = 8  # rad, wheel-profile angle relative to the axle, atan(-dh/du)
ROLLING_RADIUS = 9  # m, radius of the wheel circle through the contact point
CURVATURE_A = 10  # 1/m, relative curvature in the rolling direction, 0.5 * sum
CURVATURE_B = 11  # 1/m, relative curvature in the lateral direction, 0.5 * sum
RAIL_TRACK_LATERAL = 12  # m, side-local track lateral of the contact point
# -, the share of its Hertz force the patch carries, in (0, 1]: 1 for a minimum alone in its region
# of penetration; minima that share a region (a conformal tread, the S1002/UIC60 jump, a throat
# below the rail) carry part of theirs, so that the region's force is about one patch's when its
# saddle is shallow and both patches' when it is deep (geometry._share_forces). It keeps the
# wheel's total normal force continuous when regions split, merge, grow a minimum or exchange
# which is deepest.
FORCE_SHARE = 13
FLANGE_ZONE = 14  # 1.0 when the contact point is on the flange (wheel lateral <= flange zone end)
GEOMETRY_SIZE = 15

# --- one wheel's full contact result, appended to the geometry slots of ``patch`` --------------
NORMAL_APPROACH = GEOMETRY_SIZE + 0  # m, compression along the normal (eqs 2-4); 0 if separated
NORMAL_FORCE = GEOMETRY_SIZE + 1  # N, on the wheel along e3
SEMI_AXIS_A = GEOMETRY_SIZE + 2  # m, contact ellipse semi-axis along the rolling direction
SEMI_AXIS_B = GEOMETRY_SIZE + 3  # m, lateral semi-axis
CREEPAGE_X = GEOMETRY_SIZE + 4  # longitudinal creepage (eq 12)
CREEPAGE_Y = GEOMETRY_SIZE + 5  # lateral creepage (eq 12)
CREEPAGE_SPIN = GEOMETRY_SIZE + 6  # 1/m, spin creepage (eq 14)
CREEP_FORCE_X = GEOMETRY_SIZE + 7  # N, on the wheel along e1
CREEP_FORCE_Y = GEOMETRY_SIZE + 8  # N, on the wheel along e2
CREEP_MOMENT = GEOMETRY_SIZE + 9  # N m, spin moment on the wheel about e3
FORCE_X = GEOMETRY_SIZE + 10  # N, total patch force on the wheel, track frame
FORCE_Y = GEOMETRY_SIZE + 11
FORCE_Z = GEOMETRY_SIZE + 12
RAIL_ARM_Y = GEOMETRY_SIZE + 13  # m, contact point minus the rail's torsion axis, track frame
RAIL_ARM_Z = GEOMETRY_SIZE + 14
PATCH_SIZE = GEOMETRY_SIZE + 15

# --- wheelset kinematics given to one wheel's contact (``wheelset_state``) ---------------------
WS_LATERAL = 0  # m
WS_VERTICAL = 1  # m
WS_ROLL = 2  # rad
WS_YAW = 3  # rad
WS_LATERAL_RATE = 4  # m/s
WS_VERTICAL_RATE = 5  # m/s
WS_ROLL_RATE = 6  # rad/s
WS_YAW_RATE = 7  # rad/s, absolute (in a curve: relative yaw rate + V kappa)
WS_SPIN_RATE = 8  # rad/s, spin perturbation rate (beta dot) on top of V / r0
WS_FORWARD_RATE = 9  # m/s, the centre's forward velocity minus V (-V kappa Y in a curve)
WS_STATE_SIZE = 10

# --- the rail under one wheel (``rail_state``), irregularity included --------------------------
RS_LATERAL = 0  # m
RS_VERTICAL = 1  # m
RS_ROLL = 2  # rad
RS_LATERAL_RATE = 3  # m/s, incl. V * d(alignment)/dX
RS_VERTICAL_RATE = 4  # m/s, incl. V * d(profile)/dX
RS_ROLL_RATE = 5  # rad/s
RS_STATE_SIZE = 6

# --- the resultant of one wheel's patches on the wheelset (``wheel_load``) ---------------------
LOAD_FX = 0  # N, force on the wheelset, track frame
LOAD_FY = 1
LOAD_FZ = 2
LOAD_MX = 3  # N m, moment about the wheelset centre, track frame
LOAD_MY = 4
LOAD_MZ = 5
LOAD_SIZE = 6

# --- contact model parameters (``contact_params``) ---------------------------------------------
CP_NORMAL_MODEL = 0  # code, vtenv.physics.contact.normal.NORMAL_*
CP_CREEP_MODEL = 1  # code, vtenv.physics.contact.creep.CREEP_*
CP_FRICTION = 2  # -, Coulomb coefficient mu
CP_COMBINED_MODULUS = 3  # Pa, E* = E / (2 (1 - nu^2)) for wheel and rail of one steel
CP_SHEAR_MODULUS = 4  # Pa
CP_POISSON = 5  # -
CP_PAPER_G = 6  # m/N^(2/3), the paper's G (eq 1) for this wheel radius and tread type
CP_FASTSIM_NX = 7  # FASTSIM grid along x
CP_FASTSIM_NY = 8  # FASTSIM grid along y
CP_RELAXATION = 9  # 1.0: creep forces relax towards their steady value (wheel.py), 0.0: steady
CP_RELAXATION_LENGTH = 10  # -, relaxation length in units of the semi-axis a (tau = l a / V)
CP_SIZE = 11

# --- creep relaxation (``creep_state[k, CREEP_*]`` of one wheel, ``relax[RELAX_*]``) -----------
# Each wheel keeps the creep force of each patch slot from one step to the next, and where the slot
# was on the wheel, so that a patch keeps its slot (and its relaxing creep force) while it moves.
CREEP_STATE_FX = 0  # N, longitudinal creep force on the wheel (e1)
CREEP_STATE_FY = 1  # N, lateral creep force on the wheel (e2)
CREEP_STATE_MZ = 2  # N m, spin moment on the wheel (e3)
CREEP_STATE_ACTIVE = 3  # 1.0 while this slot follows a patch in contact, else 0.0
CREEP_STATE_WHEEL_LATERAL = 4  # m, wheel-profile lateral of that patch at the last call
CREEP_STATE_SIZE = 5
RELAX_DT = 0  # s, the time step; 0 means steady creep (and the state is set to it)
RELAX_RAIL_LATERAL = 1  # 1/kg, bound on the rail head's instantaneous lateral mobility
RELAX_RAIL_VERTICAL = 2  # 1/kg, the same, vertical
RELAX_RAIL_ROLL = 3  # 1/(kg m^2), the same, roll about the torsion axis
RELAX_WHEEL = 4  # 1/kg, the wheelset's lateral mobility (1 / its mass)
RELAX_SIZE = 5
