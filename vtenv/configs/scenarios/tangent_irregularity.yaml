# Tangent track with random irregularity from the Chinese trunk-line spectrum (CARS 1999; 1-50 m
# wavelengths), Chinese passenger car at 160 km/h.
name: tangent_irregularity
description: passenger car, LMA/UIC60 1:40, 160 km/h, tangent, Chinese trunk-line irregularity
vehicle: chinese_passenger_car
speed_kmh: 160
duration_s: 10.0
record_rate_hz: 500
track:
  model: flexible               # the paper's coupled model (rigid / lumped for comparison)
  design: tangent
irregularity:
  spectrum: chinese_trunk_line
  band_m: [1.0, 50.0]
  seed: 1
contact:
  normal: hertz
  creep: kalker_she
