# High-speed car with worn wheels and worn yaw-damper end bushes on tangent track: the default
# scenario of vtenv/YawDamper-v0, where the passive car hunts.
#
# Worn-wheel stand-in: S1002 wheels mounted at 1.360 m back-to-back on UIC60 1:40 (gauge 1.435 m)
# have an equivalent conicity of 0.38 / 0.23 / 0.19 at 1 / 2 / 3 mm amplitude
# (vtenv.physics.contact.characteristics.equivalent_conicity), the high small-amplitude conicity
# of worn treads; the car's own new LMA wheels (1.353 m) have 0.03. Worn yaw dampers: the series
# (end-bush) stiffness is 1.0 MN/m instead of 4.0 MN/m, so at the hunting frequency (~6 Hz) the
# dampers act mostly as springs.
#
# Found by running (passive car, mode hybrid, zero active force, seeds 0-2, 10 s): a
# flange-to-flange limit cycle of ~6 Hz appears from about 360 km/h (band-passed frame lateral
# acceleration peaks 8-9 m/s^2); at 400 km/h the hunting criterion (0.5-10 Hz, >= 6 successive
# peaks >= 8 m/s^2, vtenv.metrics.hunting_detected) is met on every seed, with wheel lateral
# force r.m.s. ~17 kN and Y/Q peaks near 3 at flange impacts. With the nominal 4 MN/m bushes the
# same wheels stay below the criterion up to 480 km/h.
name: tangent_worn_wheels
description: high-speed car, worn-wheel stand-in (S1002 at 1.360 m, conicity 0.19-0.38), worn yaw-damper bushes, 400 km/h, tangent, Chinese high-speed irregularity
vehicle: high_speed_car
vehicle_overrides:
  wheel_profile: S1002
  back_to_back: 1.360
  yaw_damper:
    series_stiffness: 1.0e6
speed_kmh: 400
duration_s: 10.0
record_rate_hz: 500
track:
  model: flexible               # the environment's default track (the speed was found on rigid
                                # track; on the flexible one the passive car hunts too: vtenv/env/README.md)
  design: tangent
irregularity:
  spectrum: chinese_high_speed
  seed: 1
contact:
  normal: hertz
  creep: kalker_she
