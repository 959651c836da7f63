# Field map for a bag of someone else's topics (rosbag2 directory, .mcap, .db3 or a ROS 1 .bag):
#   drillstring_analyze bags/field_hf.bag --map config/map_bag.yaml --output out/field
#   drillstring_replay bags/field_hf.bag --map config/map_bag.yaml     (republished on our topic table)
# Without --map the tools read our own topic table (what drillstring_sim and drillstring_record write).
# This one reads bags/field_hf.bag. An unknown key is refused with a did-you-mean.
#
# time: header (each message's header.stamp; the default) or log (the bag's receive time, for messages
#       without a header such as std_msgs/Float64)
time: log
# signals: any of surface_speed, surface_torque, motor_current, motor_voltage, bit_speed, weight_on_bit,
# torque_on_bit; surface_speed (or a measured bit_speed) is needed. For each:
#   topic:  the topic name
#   field:  the value's path in the message: data, twist.angular.z, velocity[0], wrench.force.z ...
#   unit:   the unit the topic is in (rpm, c/s, kN.m, ft.lbf, kA, kV, t, klbf ...; default SI:
#           rad/s, N·m, A, V, N); or instead
#   scale, offset: SI value = raw × scale + offset (override unit:)
#   null:   a number, or a list, that marks a missing sample (read as NaN), e.g. -999.25
signals:
  surface_speed:  {topic: /rig/topdrive/rpm, field: data, unit: rpm, null: -999.25}
  surface_torque: {topic: /rig/topdrive/torque, field: data, scale: 1000.0, null: [-999.25, -999]}  # kN·m as a scale
  bit_speed:      {topic: /mwd/rpm, field: data, unit: rpm, null: -999.25}                          # downhole, if measured
