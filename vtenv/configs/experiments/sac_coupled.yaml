# SAC active yaw dampers trained on the coupled track with the randomisation a controller
# needs to transfer (issue 17); judged on the flexible track (configs/studies/coupled_track_agents.yaml).
#
#     vtenv train configs/experiments/sac_coupled.yaml --out runs/sac_coupled
#
# Training track: lumped (rail masses on the flexible track's point stiffness), which reproduces
# the flexible track's hunting metrics within 10 % (benchmarks/track_surrogate.py) at 2.2-3.6x
# its speed; validation (best-model selection) on the flexible track at 400 km/h, fixed wheel.
# Randomised per episode (vtenv/env/domain.py): speed 360-440 km/h; back-to-back 1.357-1.362 m
# (S1002/UIC60 1:40 equivalent conicity 0.13-0.22 at 3 mm, 0.03-0.38 at 1 mm); friction
# 0.25-0.45; irregularity level 0.7-1.3x of the Chinese high-speed spectrum or the German
# low-disturbance one; actuator corner 5-12 Hz; observation noise 0-2 % and delay 0-2 steps.
description: SAC, 2 antisymmetric actuators, lumped track, randomised, judged on the flexible track
algo: sac
env_id: vtenv/YawDamper-v0
seed: 7
evaluation:
  seed_start: 50000
  episodes: 3
  freq: 10000
  env_kwargs:
    track: flexible
    speed_range_kmh: null   # the scenario's 400 km/h
    back_to_back_range_m: null   # the scenario's worn-wheel stand-in, 1.360 m
    friction_range: null
    irregularity_scale_range: null
    irregularity_spectra: null
    actuator_bandwidth_range_hz: null
    observation_noise_range: null
    observation_delay_steps: 0
    episode_length_s: 10.0
test_seed_start: 100000

vtenv/YawDamper-v0:
  n_timesteps: 60000
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  env_kwargs:
    track: lumped
    actuators: 2
    speed_range_kmh: [360, 440]
    back_to_back_range_m: [1.357, 1.362]
    friction_range: [0.25, 0.45]
    irregularity_scale_range: [0.7, 1.3]
    irregularity_spectra: [chinese_high_speed, german_low]
    actuator_bandwidth_range_hz: [5.0, 12.0]
    observation_noise_range: [0.0, 0.02]
    observation_delay_steps: [0, 2]
    episode_length_s: 5.0
  learning_rate: 7.3e-4
  buffer_size: 100000
  batch_size: 256
  ent_coef: auto
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  learning_starts: 2000
  use_sde: true
  policy_kwargs: "dict(log_std_init=-3, net_arch=[128, 128])"
