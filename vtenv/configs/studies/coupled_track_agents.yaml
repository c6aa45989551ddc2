# Issue 17: PPO, SAC and TQC trained on the coupled (lumped) track with randomisation, 5 training
# seeds each, judged with passive, skyhook and LQR on the flexible track on 10 held-out seeds
# (interquartile mean over seeds, 95 % stratified-bootstrap intervals: agents/study.py), then the
# robustness table outside the training ranges.
#
#     vtenv study configs/studies/coupled_track_agents.yaml --out runs/coupled_track_agents
#
# Cost on a 2-core AMD EPYC: the lumped env runs ~300 steps/s per core, so a 98 304-step PPO run is
# about 6 min of env steps on two cores; SAC and TQC (60 000 steps, 8 gradient steps every 8)
# are bound by their updates, about 20-30 min each; 15 runs and their held-out evaluations on the
# flexible track are several hours.
name: coupled_track_agents
description: PPO, SAC and TQC on the lumped track with randomisation, judged on the flexible track
experiments: [ppo_coupled, sac_coupled, tqc_coupled]
seeds: [1, 2, 3, 4, 5]
evaluation:
  episodes: 10
  seed_start: 100000
  policy: best
  baselines: [passive, skyhook, lqr]   # lqr: agents/lqr.py, designed on the rigid track
  env_kwargs: {track: flexible, speed_kmh: 400, episode_length_s: 10.0}
robustness:                    # outside the training ranges, on the flexible track
  speed_460: {speed_kmh: 460}
  speed_300: {speed_kmh: 300}
  back_to_back_1.364: {back_to_back_m: 1.364}   # conicity 0.38 at 3 mm (training: <= 0.22)
  back_to_back_1.366: {back_to_back_m: 1.366}   # 0.68 at 3 mm
  noise_0.05: {observation_noise: 0.05}
  delay_4: {observation_delay_steps: 4}
  friction_0.15: {friction: 0.15}
  actuator_3hz: {actuator_bandwidth_hz: 3.0}
metrics: [lateral_force_rms_kN, frame_accel_rms_ms2, safety_stops, hunting_share,
          derailment_quotient_2m_max, axle_lateral_force_sum_2m_max_kN, actuator_force_rms_kN]
bootstrap: {confidence: 0.95, reps: 2000, seed: 0}
