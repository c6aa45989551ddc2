# Controllers against speed in the Gymnasium env (vtenv sweep examples/sweeps/controllers_speed.yaml
# --out results/controllers_speed): passive, skyhook, the LQR baseline (agents/lqr.py) and the
# shipped PPO policy at 350, 400 and 450 km/h, each on the same 3 held-out seeds (100000-100002),
# 5 s episodes on the rigid track of the experiment's evaluation env
# (configs/experiments/ppo_yaw_damper.yaml: 2 actuators);
# 3 x 4 = 12 runs, each one `vtenv evaluate` of its controller (DIR/runs/RUN_ID/comparison.json).
# Plots: DIR/plots/evaluation_vs_key.png (Y r.m.s., frame acceleration r.m.s., (Y/Q)_2m and
# hunting share against speed, one line per controller) and evaluation_map.png (hunting share
# and safety stops per speed and controller).
#
# Schema of kind evaluate (every key checked before any run; vtenv/analysis/sweep.py):
#   kind                  evaluate
#   experiment            whose evaluation env the runs start from (default ppo_yaw_damper)
#   scenario              optional: the env key scenario of every run
#   set / grid / random   env keys of vtenv/YawDamper-v0 (vtenv/env/config.py: speed_kmh, track,
#                         irregularity_scale, conicity, friction, observation_noise, ...) and
#                         the run keys controller (passive | skyhook | pd | lqr | a policy
#                         directory, relative to this file), seed_start, episodes (default 5)
name: controllers_speed
description: passive, skyhook, LQR and the shipped PPO policy against speed, rigid track, held-out seeds
kind: evaluate
experiment: ppo_yaw_damper
set:
  episode_length_s: 5.0
  episodes: 3
  seed_start: 100000
grid:
  speed_kmh: [350, 400, 450]
  controller: [passive, skyhook, lqr, ../../agents/policies/ppo_yaw_damper]
