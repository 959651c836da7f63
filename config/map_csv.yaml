# Field map for a rig recorder's CSV export (a header row of column names; an optional units row under it):
#   drillstring_analyze bags/rig_export.csv --map config/map_csv.yaml --output out/rig
# This one reads bags/rig_export.csv. An unknown key is refused with a did-you-mean.
#
# time: the time index column (required for a table):
#   column: its name (or 0-based index)
#   unit:   s | ms | iso8601 (default: from the units row; ISO 8601 text is recognised)
#   date:   a separate date column, when the time column is only the time of day
time: {column: Time, unit: s}
# signals: any of surface_speed, surface_torque, motor_current, motor_voltage, bit_speed, weight_on_bit,
# torque_on_bit (surface_speed or bit_speed needed), each {column: NAME} with optional
#   unit:  overrides the units row (rpm, rad/s, c/s, N.m, kN.m, ft.lbf, A, kA, V, kV, N, kN, kg, t, lbf, klbf ...)
#   scale, offset: SI value = raw × scale + offset (override any unit)
#   null:  missing-value markers (a number or a list), e.g. -999.25
signals:
  surface_speed:  {column: SURF_RPM}                 # rpm in the units row -> rad/s
  surface_torque: {column: TORQUE_AVG}               # kN.m -> N·m
  motor_current:  {column: MOTOR_I, unit: A}         # A
  motor_voltage:  {column: MOTOR_V, unit: V}         # V
  weight_on_bit:  {column: WOB_AVG, null: -999.25}   # klbf -> N
