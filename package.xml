<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drillstring_monitor</name>
  <version>0.1.0</version>
  <description>Torsional stick-slip monitoring of oil-well drill strings: drill-string simulator, PI unknown-input observer of bit speed and torque-on-bit, stick-slip detector, MCAP recorder and log analysis.</description>
  <maintainer email="drillstring-monitor@example.com">drillstring_monitor developers</maintainer>
  <license>Apache-2.0</license>

  <!-- ROS packages: rclpy, the message packages the nodes use, the ament index (drillstring_sim.io.share) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>

  <!-- Python packages with a rosdep key (rosdistro's rosdep/python.yaml): setup.py's install_requires -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-lxml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <!-- The rest of install_requires has no rosdep key in rosdistro's rosdep/python.yaml (as read when this was
       written): install each with pip, at the version requirements.txt pins. rosdep cannot install them.
       no rosdep key: pip install mcap
       no rosdep key: pip install rosbags
       no rosdep key: pip install pyarrow
       no rosdep key: pip install lasio
       no rosdep key: pip install dask
       no rosdep key: pip install distributed
       no rosdep key: pip install lz4
       no rosdep key: pip install zstandard
  -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- the tests also read bags with mcap-ros2-support (pip only); every tool is pinned in requirements-dev.txt -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
