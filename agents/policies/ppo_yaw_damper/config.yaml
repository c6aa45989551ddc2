algo: ppo
env_id: vtenv/YawDamper-v0
seed: 7
description: PPO, 2 antisymmetric actuators, rigid track, 360-440 km/h
source: configs/experiments/ppo_yaw_damper.yaml
evaluation:
  seed_start: 50000
  episodes: 3
  freq: 32768
  env_kwargs:
    speed_range_kmh: null
    episode_length_s: 10.0
  deterministic: true
  seeds:
  - 50000
  - 50001
  - 50002
test_seed_start: 100000
training_first_reset_seeds:
- 7
- 8
vtenv/YawDamper-v0:
  n_timesteps: 98304
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc
  normalize: dict(norm_obs=True, norm_reward=True)
  env_kwargs:
    track: rigid
    actuators: 2
    speed_range_kmh:
    - 360
    - 440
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
