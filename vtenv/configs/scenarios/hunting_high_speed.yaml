# High-speed car on tangent track well above its critical speed: worn-wheel stand-in (as in
# tangent_worn_wheels: S1002 at 1.360 m back-to-back on UIC60 1:40, equivalent conicity
# 0.19-0.38) with moderately worn yaw-damper end bushes (series stiffness 2.0 MN/m instead of 4.0),
# at 440 km/h. Used by vtenv/YawDamperHighSpeed-v0.
#
# Found by running (passive car, mode hybrid, zero active force, seeds 0-2, 10 s): the hunting
# criterion (vtenv.metrics.hunting_detected) is met on every seed at 440 km/h (frame lateral
# acceleration peaks ~18 m/s^2, wheel lateral force r.m.s. ~12.5 kN); at 420 km/h on some seeds
# only, at 480 km/h with the nominal 4 MN/m bushes not at all.
name: hunting_high_speed
description: high-speed car, worn-wheel stand-in, half-stiffness yaw-damper bushes, 440 km/h, tangent, Chinese high-speed irregularity
vehicle: high_speed_car
vehicle_overrides:
  wheel_profile: S1002
  back_to_back: 1.360
  yaw_damper:
    series_stiffness: 2.0e6
speed_kmh: 440
duration_s: 10.0
record_rate_hz: 500
track:
  model: flexible               # the track vtenv/YawDamperHighSpeed-v0 runs by default (the
                                # speed above was found on rigid track)
  design: tangent
irregularity:
  spectrum: chinese_high_speed
  seed: 1
contact:
  normal: hertz
  creep: kalker_she
