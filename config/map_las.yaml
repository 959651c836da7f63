# Field map for a LAS 2.0 log with a time index (~Curve section: MNEM.UNIT; ~A the data):
#   drillstring_analyze bags/rig_export.las --map config/map_las.yaml --output out/las
# Columns are the curve mnemonics; their units come from the ~Curve section (unit: overrides); the
# ~Well NULL value is a missing sample. This one reads bags/rig_export.las. Keys as in config/map_csv.yaml.
time: {column: TIME}                  # the index curve, s
signals:
  surface_speed:  {column: RPM}       # rpm -> rad/s
  surface_torque: {column: TORQUE}    # kN.m -> N·m
  motor_current:  {column: CURRENT}   # A
  motor_voltage:  {column: VOLTAGE}   # V
  weight_on_bit:  {column: WOB}       # t -> N
