algo: tqc
env_id: vtenv/YawDamper-v0
seed: 3
description: TQC (sb3-contrib), 2 antisymmetric actuators, lumped track, randomised,
  judged on the flexible track
source: /work/main/vtenv/configs/experiments/tqc_coupled.yaml
evaluation:
  seed_start: 50000
  episodes: 3
  freq: 10000
  env_kwargs:
    track: flexible
    speed_range_kmh: null
    back_to_back_range_m: null
    friction_range: null
    irregularity_scale_range: null
    irregularity_spectra: null
    actuator_bandwidth_range_hz: null
    observation_noise_range: null
    observation_delay_steps: 0
    episode_length_s: 10.0
  deterministic: true
  seeds:
  - 50000
  - 50001
  - 50002
test_seed_start: 100000
training_first_reset_seeds:
- 3
vtenv/YawDamper-v0:
  n_timesteps: 60000
  policy: MlpPolicy
  n_envs: 1
  normalize: dict(norm_obs=True, norm_reward=False)
  env_kwargs:
    track: lumped
    actuators: 2
    speed_range_kmh:
    - 360
    - 440
    back_to_back_range_m:
    - 1.357
    - 1.362
    friction_range:
    - 0.25
    - 0.45
    irregularity_scale_range:
    - 0.7
    - 1.3
    irregularity_spectra:
    - chinese_high_speed
    - german_low
    actuator_bandwidth_range_hz:
    - 5.0
    - 12.0
    observation_noise_range:
    - 0.0
    - 0.02
    observation_delay_steps:
    - 0
    - 2
    episode_length_s: 5.0
  learning_rate: 0.00073
  buffer_size: 100000
  batch_size: 256
  ent_coef: auto
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  learning_starts: 2000
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: dict(log_std_init=-3, net_arch=[128, 128], n_critics=2)
