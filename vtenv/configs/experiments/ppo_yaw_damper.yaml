# PPO active yaw dampers on vtenv/YawDamper-v0 (scenario tangent_worn_wheels: worn-wheel stand-in
# and worn damper bushes, where the passive car hunts at 400 km/h). The shipped policy
# agents/policies/ppo_yaw_damper was trained from this file:
#
#     vtenv train configs/experiments/ppo_yaw_damper.yaml --out runs/ppo_yaw_damper
#
# Track: rigid, stated explicitly. The coupled flexible track runs the env at ~200 steps/s against
# ~490 on the rigid track (benchmarks/results/env.json); on this 2-core machine shared with other
# jobs that would be 2.5x the training wall time. The passive/skyhook comparison of
# `vtenv evaluate` runs on the policy's own env_kwargs, so it is on the same (rigid) track.
#
# Env choices: actuators 2 (one antisymmetric pair per bogie: a pure yaw moment, what skyhook
# applies; the symmetric part of four independent forces only pulls the frames longitudinally),
# speeds drawn from 360-440 km/h so the policy sees the onset of hunting and the speed sweep has
# something to say; 5 s training episodes (the passive car is hunting within ~2 s) for more
# distinct irregularity realisations per step; validation and test on 10 s at 400 km/h.
description: PPO, 2 antisymmetric actuators, rigid track, 360-440 km/h
algo: ppo
env_id: vtenv/YawDamper-v0
seed: 7
evaluation:
  seed_start: 50000        # validation seeds 50000-50002 (best-model selection)
  episodes: 3
  freq: 32768              # env steps between validations
  env_kwargs:
    speed_range_kmh: null   # removes the training range: the scenario's 400 km/h
    episode_length_s: 10.0
test_seed_start: 100000    # vtenv evaluate: seeds 100000.. (never used in training or selection)

vtenv/YawDamper-v0:
  n_timesteps: 98304
  policy: MlpPolicy
  n_envs: 2
  vec_env: subproc         # two worker processes: the env step is the cost, not the update
  normalize: "dict(norm_obs=True, norm_reward=True)"   # reward scaling: the safety term spans 0..-16 per step
  env_kwargs:
    track: rigid
    actuators: 2
    speed_range_kmh: [360, 440]
    episode_length_s: 5.0
  n_steps: 1024            # per env: 2048 steps per update
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, activation_fn=nn.Tanh)"
