# Simulator node parameters: drillstring_sim --ros-args --params-file config/simulator.yaml
/**:
  ros__parameters:
    scenario: voltage-step    # preset or scenario YAML (read at start)
    publish_rate: 100.0       # Hz
    step: 0.001               # s, internal event-search step
    real_time_factor: 1.0     # 0 = as fast as possible
    noise_surface_speed: 0.01 # rad/s
    noise_motor_current: 0.1  # A
    seed: 1
