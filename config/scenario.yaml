# A simulator scenario with every key: drillstring_sim --scenario config/scenario.yaml [--output DIR]
# (also drillstring_monitor demo/run --scenario ..., and the simulator node's -p scenario:=...).
# Keys left out take the defaults below; an unknown key is refused with a did-you-mean.
# Presets (--scenario NAME): voltage-step, wob-step, damping, perturbed-wob, stick-slip, lab-rig, deep-well.
name: my-step                 # label of the run in outputs (default: the file's name)
duration: 60.0                # s, > 0: simulated time (default 60; --duration overrides)
# DC drive voltage: one number held from t = 0, or [[time s, value V], ...] starting at t = 0; -1000 to 1000 V
voltage: [[0.0, 125.0], [20.0, 200.0]]            # V: 125 V (stick-slip), 200 V from 20 s
# weight on bit: one number or [[time s, value kg], ...] from t = 0; 0 to 100000 kg (15 t: stick-slip at 125 V)
weight_on_bit: [[0.0, 15000.0], [40.0, 12000.0]]  # kg: 15 t, 12 t from 40 s
# axial vibration added to the WOB: a list of harmonics, amplitude kg (the sum of the amplitudes must not
# exceed the lowest WOB), frequency Hz (> 0), phase rad (default 0)
wob_perturbation:
  - {amplitude: 1500.0, frequency: 1.5, phase: 0.0}   # kg, Hz, rad
  - {amplitude: 750.0, frequency: 4.1, phase: 1.0}    # kg, Hz, rad
# rig parameters, the keys of config/rig_parameters.yaml (or a geometry: block as in config/rig_geometry.yaml);
# the fields left out keep Tables 1-2
parameters:
  Ct: 51.38                   # N·m·s/rad, >= 0
  Cb: 39.79                   # N·m·s/rad, >= 0
  mu_d: 0.4                   # -, <= mu_s
noise:                        # white Gaussian sensor noise, standard deviations >= 0 (default 0: exact)
  surface_speed: 0.01         # rad/s, on the measured surface (top-drive) speed
  motor_current: 0.1          # A, on the measured motor current
seed: 1                       # integer: seed of the sensor noise (same seed, same noise)
