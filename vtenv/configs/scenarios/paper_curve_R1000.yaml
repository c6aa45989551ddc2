# The paper's curve-negotiation case (Chen, Zhai & Zuo; model.md section 9): Chinese passenger
# car at 90 km/h through a 50 m transition into a 100 m circular curve of R = 1000 m with 80 mm
# cant, and out through a 50 m transition. The paper ran the LM tread on Chinese 60 kg/m rail; no
# LM or CHN60 coordinates are public, so this runs LMA on UIC60 inclined 1:40 (the nearest
# Chinese pair available; see paper_curve_R1000_s1002.yaml for S1002/UIC60 1:40).
name: paper_curve_R1000
description: passenger car, LMA/UIC60 1:40, 90 km/h, R1000 m curve with 80 mm cant (paper case)
vehicle: chinese_passenger_car
speed_kmh: 90
duration_s: 14.0
record_rate_hz: 500
track:
  model: flexible               # the paper's coupled model (rigid / lumped for comparison)
  design: paper_curve_R1000     # tangent 100 m, transition 50 m, curve 100 m, transition 50 m, tangent 100 m
  start_m: 20.0
irregularity:
  spectrum: null                # the paper's curve case is on perfect track
contact:
  normal: paper_g               # the paper's G law (LM tread)
  tread: lm
  creep: kalker_she
  friction: 0.3
