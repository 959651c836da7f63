# A tapered string like the one of issue 23's third-party model: 5⅞" drill pipe, heavy-weight pipe, 8" collars
#   drillstring_analyze LOG --params config/tapered_string.yaml
# The distributed simulator's `string-tapered` preset (drillstring_sim.core.distributed) is this string. The wave
# relation (drillstring_observer.core.wave) marches the pipe and then each section; the two-inertia model takes the
# sections in series with the pipe (config/rig_geometry.yaml says how). SI units, fields as in rig_geometry.yaml.
geometry:
  Rp: 0.0746        # m, > 0: drill-pipe outer radius (5⅞ in)
  rp: 0.0641        # m, 0 <= rp < Rp: drill-pipe inner radius
  Lp: 2200.0        # m, > 0: drill-pipe length
  Rc: 0.1016        # m, > 0: drill-collar outer radius (8 in)
  rc: 0.0357        # m, 0 <= rc < Rc: drill-collar inner radius
  Lc: 150.0         # m, > 0: drill-collar length
  Rh: 0.1556        # m, > Rp, Rc and every section's R: borehole radius (12¼ in)
  eta: 0.02         # Pa·s, >= 0: mud dynamic viscosity
  Jm: 500.0         # kg·m², >= 0: motor and gearbox inertia seen at the string
  Cm: 10.0          # N·m·s/rad, >= 0: motor viscous damping
  wall_friction: 0.0  # N·m/m, >= 0: Coulomb friction on the wall per m of pipe (deviated well; default 0)
  sections:         # between the drill pipe and the collars, top down
    - {R: 0.0746, r: 0.0508, L: 150.0}  # m: 150 m of 5⅞ in heavy-weight pipe, 4 in bore
