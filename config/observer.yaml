# Observer node parameters: drillstring_observer --ros-args --params-file config/observer.yaml
# Every key is a parameter of the node (README, "Observer parameters"); an unknown key is refused
# with a did-you-mean. Integers are taken for the floating-point parameters.
/**:
  ros__parameters:
    use_sim_time: false
    design: kalman            # kalman | poles
    poles: paper              # paper | paper-perturbed | p1,p2,... (rad/s, negative), for design: poles
    variant: current          # current: voltage in, speed + current out; torque: surface torque in, speed out
    params_file: ""           # rig parameters YAML; empty = Table 1-2 of the paper
    joint_states_topic: /drillstring/surface/joint_states
    power_topic: /drillstring/motor/power
    reliable_input: false     # best effort matches any publisher
    pair_tolerance: 0.0005    # s, 0 - 1
    sensor_timeout: 1.0       # s, 0.01 - 3600
    sample_period: 0.0        # s; 0 = learn from the first interval
    # Kalman noise: 0 = the rig's default (Table 1's values on Table 1's rig; torque_std and tob_walk
    # scaled with the rig's torque scale max(Tc, k, 1 N·m)); a value set here wins
    speed_std: 0.0            # rad/s (about 3x the sensor noise; Table 1: 0.03)
    current_std: 0.0          # A (Table 1: 0.3)
    torque_std: 0.0           # N·m (Table 1: 15, x T/2600 N·m)
    tob_walk: 0.0             # (N·m)^2/s (Table 1: 1e7, x (T/2600 N·m)^2)
    # detector: time constants in s (0 = that many periods of the measured stick-slip period)
    period: 0.0               # s; 0 = measured from the bit speed
    window: 0.0               # s
    dwell: 0.0                # s
    min_stick: 0.0            # s
    min_slip: 0.0             # s
    settle: 0.0               # s
    window_periods: 1.0       # periods
    dwell_periods: 0.5        # periods
    min_stick_periods: 0.05   # periods
    enter_fraction: 0.05      # a stop starts below this fraction of the mean surface speed, 0 - 1
    exit_fraction: 0.15       # and ends above this fraction, 0 - 1
    mild_ssi: 0.5             # SSI from which stick-slip is mild
    severe_ssi: 1.0           # SSI from which, with a stop in the window, it is severe
