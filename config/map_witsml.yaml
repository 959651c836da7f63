# Field map for a WITSML 1.4.1.1 time log (one log XML file, or a folder of them read in order):
#   drillstring_analyze bags/rig_export_witsml --map config/map_witsml.yaml --output out/witsml
# Columns are the logCurveInfo mnemonics; their units come from logCurveInfo (unit: overrides).
# This one reads bags/rig_export_witsml. Keys as in config/map_csv.yaml; an unknown key is refused.
time: {column: TIME}                  # the index curve (elapsed s, or ISO 8601 date-times)
signals:
  surface_speed:  {column: RPM_SURF}  # rotation: rpm, rad/s, c/s ... -> rad/s
  surface_torque: {column: TQ_SURF}   # torque: N.m, kN.m, ft.lbf ... -> N·m
  motor_current:  {column: MTR_I}     # A
  motor_voltage:  {column: MTR_V}     # V
  weight_on_bit:  {column: WOB}       # force or mass: N, kN, kg, t, klbf ... -> N
