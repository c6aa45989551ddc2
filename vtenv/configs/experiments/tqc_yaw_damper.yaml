# TQC (sb3-contrib: truncated quantile critics, a SAC with distributional critics that trims
# over-estimation) on vtenv/YawDamper-v0, same environment as ppo_yaw_damper.yaml (rigid track
# stated explicitly). Not trained to shipped quality here (the shipped policy is PPO).
#
#     vtenv train configs/experiments/tqc_yaw_damper.yaml --out runs/tqc_yaw_damper
description: TQC (sb3-contrib), 2 antisymmetric actuators, rigid track, 360-440 km/h
algo: tqc
env_id: vtenv/YawDamper-v0
seed: 7
evaluation:
  seed_start: 50000
  episodes: 3
  freq: 10000
  env_kwargs:
    speed_range_kmh: null
    episode_length_s: 10.0
test_seed_start: 100000

vtenv/YawDamper-v0:
  n_timesteps: 60000
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  env_kwargs:
    track: rigid
    actuators: 2
    speed_range_kmh: [360, 440]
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
  top_quantiles_to_drop_per_net: 2
  policy_kwargs: "dict(log_std_init=-3, net_arch=[128, 128], n_critics=2)"
