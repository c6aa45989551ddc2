# The paper's curve case with S1002 wheels on UIC60 inclined 1:40 (European pair), for comparison
# with paper_curve_R1000.yaml (LMA on UIC60 1:40).
name: paper_curve_R1000_s1002
description: passenger car, S1002/UIC60 1:40, 90 km/h, R1000 m curve with 80 mm cant
vehicle: chinese_passenger_car
vehicle_overrides:
  wheel_profile: S1002
  back_to_back: 1.360
speed_kmh: 90
duration_s: 14.0
record_rate_hz: 500
track:
  model: flexible               # the paper's coupled model (rigid / lumped for comparison)
  design: paper_curve_R1000
  start_m: 20.0
contact:
  normal: hertz
  creep: kalker_she
  friction: 0.3
