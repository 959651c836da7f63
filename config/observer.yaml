# Observer node parameters: drillstring_observer --ros-args --params-file config/observer.yaml
/**:
  ros__parameters:
    use_sim_time: false
    design: kalman            # kalman | poles
    poles: paper              # paper | paper-perturbed | p1,p2,... (rad/s), for design: poles
    variant: current          # current: voltage in, speed + current out; torque: surface torque in, speed out
    params_file: ""           # rig parameters YAML; empty = Table 1-2 of the paper
    joint_states_topic: /drillstring/surface/joint_states
    power_topic: /drillstring/motor/power
    reliable_input: false     # best effort matches any publisher
    pair_tolerance: 0.0005    # s
    sensor_timeout: 1.0       # s
    sample_period: 0.0        # s; 0 = learn from the first interval
    speed_std: 0.03           # rad/s (about 3x the sensor noise)
    current_std: 0.3          # A
    torque_std: 15.0          # N·m
    tob_walk: 1.0e7           # (N·m)^2/s
    enter_fraction: 0.05
    exit_fraction: 0.15
    min_stick: 0.2            # s
    window: 20.0              # s
    mild_ssi: 0.5
    severe_ssi: 1.0
    severe_stick_fraction: 0.4
    dwell: 3.0                # s
    settle: 2.0               # s after a start or reset not used by the detector (observer converging)
