name: coupled_track_agents
description: PPO, SAC and TQC on the lumped track with randomisation, judged on the
  flexible track
experiments:
- /work/main/vtenv/configs/experiments/ppo_coupled.yaml
- /work/main/vtenv/configs/experiments/sac_coupled.yaml
- /work/main/vtenv/configs/experiments/tqc_coupled.yaml
seeds:
- 1
- 2
- 3
- 4
- 5
evaluation:
  episodes: 10
  seed_start: 100000
  policy: best
  baselines:
  - passive
  - skyhook
  - lqr
  env_kwargs:
    track: flexible
    speed_kmh: 400
    episode_length_s: 10.0
robustness:
  speed_460:
    speed_kmh: 460
  speed_300:
    speed_kmh: 300
  back_to_back_1.364:
    back_to_back_m: 1.364
  back_to_back_1.366:
    back_to_back_m: 1.366
  noise_0.05:
    observation_noise: 0.05
  delay_4:
    observation_delay_steps: 4
  friction_0.15:
    friction: 0.15
  actuator_3hz:
    actuator_bandwidth_hz: 3.0
metrics:
- lateral_force_rms_kN
- frame_accel_rms_ms2
- safety_stops
- hunting_share
- derailment_quotient_2m_max
- axle_lateral_force_sum_2m_max_kN
- actuator_force_rms_kN
bootstrap:
  confidence: 0.95
  reps: 2000
  seed: 0
