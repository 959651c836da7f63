# Rig parameters from the drill string's geometry (the paper's Appendix formulas):
#   drillstring_analyze LOG --params config/rig_geometry.yaml
# `geometry:` gives Jt, Jb, Ct, Cb and k: Jp = ½ρπ(Rp⁴−rp⁴)Lp, Jc = ½ρπ(Rc⁴−rc⁴)Lc, k = G·π(Rp⁴−rp⁴)/(2·Lp),
# Cp(c) = 120·η·Rh²·Rp(c)²/(Rh²−Rp(c)²)·Lp(c), Jt = Jm + Jp/3, Jb = Jc + Jp/3, Ct = Cm + Cp/2, Cb = Cc + Cp/2
# (sections, if any, in series with the pipe: their inertia and damping join Jp and Cp, their compliance 1/k).
# The other fields (drive, bit-rock law) are given beside it, as in config/rig_parameters.yaml (units, ranges
# there); Jt, Jb, Ct, Cb or k given beside `geometry:` would override what the geometry gives.
# SI units; an unknown key is refused with a did-you-mean. Rp, rp, Lp, Rc, rc, Lc, Rh and eta are required.
geometry:
  Rp: 0.0635        # m, > 0: drill-pipe outer radius (5 in pipe)
  rp: 0.0543        # m, 0 <= rp < Rp: drill-pipe inner radius
  Lp: 1000.0        # m, > 0: drill-pipe length
  Rc: 0.1143        # m, > 0: drill-collar outer radius (9 in collars)
  rc: 0.0286        # m, 0 <= rc < Rc: drill-collar inner radius
  Lc: 200.0         # m, > 0: drill-collar length
  Rh: 0.155         # m, > Rp and > Rc: borehole radius
  eta: 0.02         # Pa·s, >= 0: mud dynamic viscosity (water 0.001, drilling mud 0.01 - 0.05)
  Jm: 500.0         # kg·m², >= 0: motor and gearbox inertia seen at the string (default 0)
  Cm: 10.0          # N·m·s/rad, >= 0: motor viscous damping (default 0)
  rho: 7850.0       # kg/m³, > 0: steel density (default 7850)
  G: 7.93e+10       # Pa, > 0: steel shear modulus (default 79.3e9)
  wall_friction: 0.0  # N·m/m, >= 0: Coulomb friction on the wall per m of pipe (deviated well; default 0):
                     # the distributed models only (wave relation, simulator, advice)
  sections: []      # tubulars between pipe and collars, top down, each {R, r, L} in m (config/tapered_string.yaml)
r: 0.01             # Ω: armature resistance
l: 0.005            # H: armature inductance
Km: 6.0             # N·m/A: motor constant
n: 7.2              # -: gearbox ratio
epsilon: 1.3e+8     # J/m³: intrinsic specific energy of the rock
depth_of_cut: 0.004 # m/rev: depth of cut per revolution
mu_s: 0.6           # -: static friction coefficient
mu_d: 0.4           # -: dynamic friction coefficient (<= mu_s)
Rbit: 0.1           # m: bit radius
