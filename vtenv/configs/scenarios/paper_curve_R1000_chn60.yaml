# The paper's curve-negotiation case (Chen, Zhai & Zuo; model.md section 9) on the built-in CHN60
# rail (GB/T 2585 60 kg/m: R300-R80-R13 head, 73 mm wide; vtenv/physics/profiles/rails.py,
# chn60_upright) inclined 1:40, with the LMA tread (the nearest public relative of the paper's LM).
# Everything else as paper_curve_R1000.yaml (which keeps UIC60, the car's configured rail).
name: paper_curve_R1000_chn60
description: passenger car, LMA/CHN60 1:40, 90 km/h, R1000 m curve with 80 mm cant (paper case)
vehicle: chinese_passenger_car
vehicle_overrides:
  rail_profile: CHN60
speed_kmh: 90
duration_s: 14.0
record_rate_hz: 500
track:
  model: flexible
  design: paper_curve_R1000
  start_m: 20.0
irregularity:
  spectrum: null
contact:
  normal: paper_g
  tread: lm
  creep: kalker_she
  friction: 0.3
