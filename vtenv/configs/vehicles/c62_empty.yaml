# C62 open wagon, empty (tare), on two 转8A three-piece bogies: the paper's hunting case
# (Chen, Zhai & Zuo; line test on the Beijing loop, 1999, 78 km/h).
# Sources: "Zhai" = W. Zhai, Vehicle-Track Coupled Dynamics, appendix (Chinese freight wagon,
# C62-like), as collected in shared/data/vehicle_parameters.md (C). "Choice" = no value given
# there: a documented engineering value for a 转8A-type bogie, stated here so anyone can change it.
name: c62_empty
source: Zhai, Vehicle-Track Coupled Dynamics, appendix (C62 on 转8A, empty); choices marked
type: freight_wagon
carbody:
  mass: 14600            # kg, Zhai (empty)
  roll_inertia: 2.66e4   # kg m^2, Zhai (empty)
  pitch_inertia: 2.66e5  # kg m^2, Zhai (empty)
  yaw_inertia: 2.84e5    # kg m^2, Zhai (empty)
  cg_height: 1.00        # m above rail, choice (empty open wagon: floor ~1.1 m, light body)
bolster:
  mass: 470              # kg, Zhai
  roll_inertia: 190      # kg m^2, choice (a beam across the track: about Jz)
  pitch_inertia: 30      # kg m^2, choice (its cross-section, ~0.3 x 0.4 m)
  yaw_inertia: 190       # kg m^2, Zhai
  cg_height: 0.56        # m, choice (between nest top and centre plate)
side_frame:
  mass: 330              # kg, Zhai
  roll_inertia: 10       # kg m^2, choice (slender casting along the track)
  pitch_inertia: 100     # kg m^2, Zhai
  yaw_inertia: 80        # kg m^2, Zhai
  cg_height: 0.45        # m, choice (about the axle height)
wheelset:
  mass: 1200             # kg, Zhai
  roll_inertia: 740      # kg m^2, Zhai
  pitch_inertia: 100     # kg m^2, Zhai (about the axle)
  yaw_inertia: 740       # kg m^2, Zhai
  cg_height: 0.42        # m, the wheel radius (axle centre)
spring_nest:             # per side frame
  kx: 4.14e6             # N/m, Zhai (Ksx = Ksy)
  ky: 4.14e6             # N/m, Zhai
  kz: 5.32e6             # N/m, Zhai (whole nest; choice: the two wedge springs included)
  cz: 0.0                # N s/m, choice (steel coils: the wedges are the damping)
  lateral_semi_spacing: 0.978  # m, choice (half the 1956 mm journal centres of RD2 axles)
  height: 0.50           # m, choice (force plane of the nest and wedges)
wedge:                   # two per side frame (front, rear)
  spring_stiffness: 0.769e6   # N/m, Zhai (one wedge spring)
  angle_deg: 45.0        # deg, choice (转8A-type wedge: sloped face at 45 deg)
  friction: 0.30         # -, choice (cast wedge on steel wear plate, dry)
  longitudinal_semi_spacing: 0.23  # m, choice (column faces ~0.46 m apart)
  presliding_stiffness: 1.0e7  # N/m, choice (regularisation: 0.17 mm stick travel at 1.7 kN;
                               # sqrt(k/m_sideframe) = 174 rad/s << 2/dt)
  stick_damping: 1.0e4   # N s/m, choice (about 10 % of critical on a side frame)
centre_plate:
  radius: 0.1525         # m, choice (305 mm plate)
  height: 0.70           # m, choice (plate surface above rail)
  vertical_stiffness: 2.0e8    # N/m, choice (cast steel plate and bowl, linearised)
  vertical_damping: 1.0e5      # N s/m, choice (~15 % of critical on the bolster)
  lateral_stiffness: 5.0e7     # N/m, choice (the bowl's rim)
  friction: 0.10         # -, choice (greased plate, the usual practice for 转8A centre plates;
                         # a dry 0.3 raises the empty wagon's hunting speed to ~100 km/h)
  presliding_stiffness: 5.0e6  # N m/rad, choice (regularisation: 0.4 mrad stick at 2.2 kN m)
  stick_damping: 6.0e3   # N m s/rad, choice (~10 % of critical on bolster yaw)
side_bearer:
  lateral_semi_spacing: 0.76   # m, choice (1520 mm between bearers)
  clearance: 0.005       # m, choice (转8A: 4-6 mm)
  stiffness: 2.0e7       # N/m, choice (steel roller bearer, linearised)
  damping: 2.0e4         # N s/m, choice
  friction: 0.30         # -, choice
  presliding_stiffness: 1.0e7  # N/m, choice (regularisation)
pedestal:                # per axle box
  longitudinal_clearance: 0.003  # m each way, choice (转8A adapter in its jaw)
  lateral_clearance: 0.005       # m each way, choice
  stop_stiffness: 5.0e7  # N/m, choice (cast jaw, linearised)
  vertical_stiffness: 2.0e8    # N/m, choice (adapter and bearing)
  vertical_damping: 2.0e4      # N s/m, choice
  friction: 0.30         # -, choice (adapter crown on the pedestal roof, dry)
  presliding_stiffness: 1.0e7  # N/m, choice (regularisation, as the wedges)
  stick_damping: 1.0e4   # N s/m, choice
  roll_stiffness: 1.0e6  # N m/rad, choice (the side frame's seat on the adapter)
  lateral_semi_spacing: 0.978  # m, choice (side frames over the journals)
geometry:
  half_bogie_distance: 4.25    # m, Zhai
  half_wheelbase: 0.875        # m, Zhai
  wheel_radius: 0.42           # m, Zhai
wheel_profile: LMA       # nearest public relative of the LM wear-type tread ("cone:1/20" = TB)
rail_profile: UIC60      # stand-in for Chinese 60 kg/m rail
rail_inclination: "1/40" # Chinese main lines
gauge: 1.435
back_to_back: 1.353      # m, Chinese wheelsets
