# TD3 active yaw dampers on vtenv/YawDamper-v0, same environment as ppo_yaw_damper.yaml (rigid
# track stated explicitly). Not trained to shipped quality here (the shipped policy is PPO);
# hyperparameters after the rl-zoo's PyBullet TD3 entries, smaller network and buffer.
#
#     vtenv train configs/experiments/td3_yaw_damper.yaml --out runs/td3_yaw_damper
description: TD3, 2 antisymmetric actuators, rigid track, 360-440 km/h
algo: td3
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
  learning_rate: 1.0e-3
  buffer_size: 100000
  batch_size: 256
  gamma: 0.98
  train_freq: 8
  gradient_steps: 8
  learning_starts: 2000
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"
