<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drone_risk_ros</name>
  <version>0.1.0</version>
  <description>
    Collision probability between an intruding drone and a commercial aircraft in an airport
    restricted area, from collision-course trajectory planning (Zhang, Liu, Ng, Low). A ROS 2
    node publishes the probability time series and alerts after every drone sighting; a command
    line evaluates scenario files offline.
  </description>
  <maintainer email="drone-risk@example.com">drone_risk_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- No buildtool_depend: ament_python is the build type (export below), not a package, and
       rosdep has no key for it. -->

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- drone-risk map: WGS84 (pyproj), NetCDF (xarray, netCDF4), its progress bar (tqdm). Dask,
       for a cluster scheduler, has no rosdep key: an optional extra, pip install '.[cluster]'. -->
  <exec_depend>python3-pyproj</exec_depend>
  <exec_depend>python3-xarray</exec_depend>
  <exec_depend>python3-netcdf4</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-catkin-pkg-modules</test_depend>
  <!-- Not declared, since rosdep has no key for them: rosbags (pip only; the bag reader and
       writer of drone-risk-replay, make demo and the bag tests) and mpmath (the 30-digit
       references of two test modules). Tests that need one of them skip where it is missing;
       `pip install rosbags mpmath` adds them. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
