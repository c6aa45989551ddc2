# A stability map of the high-speed car with worn wheels (vtenv sweep examples/sweeps/stability_map.yaml
# --out results/stability_map): speed x wheel back-to-back distance (equivalent conicity) x
# irregularity seed, 5 s per run on rigid track; 4 x 2 x 3 = 24 runs, each one `vtenv simulate` of
# its scenario (DIR/runs/RUN_ID/scenario.yaml). Plots: DIR/plots/safety_vs_speed.png (max Y/Q,
# (Y/Q)_2m and (Sum Y)_2m against speed, mean and range over the seeds) and hunting_map.png (share
# of seeds meeting the hunting criterion per speed and back-to-back distance).
#
# Schema (every key checked before any run; vtenv/analysis/sweep.py):
#   name, description     free text
#   kind                  simulate (default) | critical_speed | evaluate (controllers_speed.yaml)
#   scenario              base scenario: built-in name or YAML path (relative to this file)
#   set                   {dotted.key: value} applied to every run
#   grid                  {dotted.key: [values]}: every combination, first key slowest
#   random                {samples: N, seed: S, parameters: {dotted.key: {uniform|loguniform|
#                         randint: [lo, hi]} or {choice: [values]}}}: N draws, x the grid
#   files                 {figures: false, csv: false}: also vtenv simulate's PNGs / timeseries.csv
#   critical_speed        kind critical_speed: low_kmh, high_kmh, tolerance_kmh, duration_s,
#                         perturbation_mm, yaw_dampers
name: stability_map
description: high-speed car, S1002 on UIC60 1:40, worn yaw-damper bushes; speed x back-to-back x seed
scenario: tangent_worn_wheels
set:
  duration_s: 5.0
  track.model: rigid
grid:
  speed_kmh: [300, 350, 400, 450]
  vehicle_overrides.back_to_back: [1.353, 1.360]
  irregularity.seed: [0, 1, 2]
