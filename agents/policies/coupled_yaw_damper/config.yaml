algo: ppo
env_id: vtenv/YawDamper-v0
seed: 5
description: PPO, 2 antisymmetric actuators, lumped track, randomised, judged on the
  flexible track
source: /work/main/vtenv/configs/experiments/ppo_coupled.yaml
evaluation:
  seed_start: 50000
  episodes: 3
  freq: 32768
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
- 5
- 6
vtenv/YawDamper-v0:
  n_timesteps: 98304
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: dict(norm_obs=True, norm_reward=True)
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
  n_steps: 1024
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0,
    activation_fn=nn.Tanh)
