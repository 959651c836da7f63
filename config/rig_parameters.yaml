# Rig parameters, every field of the model (drillstring_analyze/_calibrate/_map --params, drillstring_observer
# --params or -p params_file:=...). The values here are Tables 1-2 of the paper (the defaults): copy the file and
# change what your rig differs in; a field left out keeps its default. SI units only (the tools convert nothing here).
# An unknown key is refused with a did-you-mean. The same fields may sit under one top-level `parameters:` key.
# For parameters computed from the string's geometry (pipe, collars, hole, mud) see config/rig_geometry.yaml.
# Ranges: what the model accepts (DrillStringParams); the notes give typical field values.
Jt: 999.35          # kg·m², > 0: equivalent inertia at the top (drive, gearbox, a third of the pipe); rigs 500-5000
Jb: 127.27          # kg·m², > 0: equivalent inertia of the bottom-hole assembly (collars, a third of the pipe); 50-1000
Ct: 51.38           # N·m·s/rad, >= 0: viscous damping at the top
Cb: 39.79           # N·m·s/rad, >= 0: viscous damping at the bottom
k: 481.29           # N·m/rad, > 0: torsional stiffness of the drill pipe (G·I/L: softer as the well gets deeper); 100-2000
r: 0.01             # Ω, > 0: armature resistance of the DC drive
l: 0.005            # H, > 0: armature inductance
Km: 6.0             # N·m/A, > 0: motor constant (= back-emf constant in V·s/rad)
n: 7.2              # -, > 0: gearbox ratio; the string sees K = n·Km
epsilon: 1.3e+8     # J/m³ (= Pa), >= 0: intrinsic specific energy of the rock; soft 20e6 - hard 300e6
depth_of_cut: 0.004 # m/rev, >= 0: depth of cut per revolution
mu_s: 0.6           # -, >= 0: static dry-friction coefficient at the bit
mu_d: 0.4           # -, 0 <= mu_d <= mu_s: dynamic dry-friction coefficient (mu_s - mu_d drives stick-slip)
Rbit: 0.1           # m, > 0: bit radius (a 8 1/2 in bit: 0.108)
g: 9.81             # m/s², > 0: gravity (weights on bit are in kg; the force is WOB·g)
Dv: 0.001           # rad/s, > 0: Karnopp zero-velocity band of the stick-slip switch (small: 1e-4 - 1e-2)
