<?xml version="1.0" encoding="UTF-8"?>
<!--
  SROS2 access policy of drone_risk_node (docs/node.md, "Running it in an SROS2 enclave"):
  what the node in namespace / may subscribe to, publish and serve, nothing else.

    ros2 security create_keystore ~/sros2_keystore
    ros2 security create_enclave ~/sros2_keystore /drone_risk
    ros2 security create_permission ~/sros2_keystore /drone_risk \
        $(ros2 pkg prefix drone_risk_ros)/share/drone_risk_ros/config/sros2/drone_risk_policy.xml

  Names are resolved as ros2 security resolves them: relative to the profile's ns, ~ to the
  node's own name, / absolute. A node run in another namespace (or with remapped topics) needs
  ns and the names changed to match. test/ros/test_sros2_policy.py holds this file against the
  policy format's rules and against the topics and services of the running node.
-->
<policy version="0.2.0">
  <contexts>
    <context path="/drone_risk">
      <profiles>
        <profile ns="/" node="drone_risk">
          <!-- Inputs: drone fixes, the aircraft's flight plans, simulated time. -->
          <topics subscribe="ALLOW">
            <topic>tracks</topic>
            <topic>tracks_wgs84</topic>
            <topic>sightings</topic>
            <topic>sightings_with_covariance</topic>
            <topic>flight_plan</topic>
            <topic>flight_plan_phases</topic>
            <topic>/clock</topic>
          </topics>
          <!-- Outputs, and what every rclpy node publishes (log, parameter events). -->
          <topics publish="ALLOW">
            <topic>collision_probability</topic>
            <topic>track_risk</topic>
            <topic>track_status</topic>
            <topic>peak</topic>
            <topic>alert</topic>
            <topic>markers</topic>
            <topic>aircraft_risk</topic>
            <topic>aircraft_status</topic>
            <topic>hold_advice</topic>
            <topic>/diagnostics</topic>
            <topic>/rosout</topic>
            <topic>/parameter_events</topic>
          </topics>
          <!-- Its parameter services (ros2 param) and the type description service. -->
          <services reply="ALLOW">
            <service>~/describe_parameters</service>
            <service>~/get_parameter_types</service>
            <service>~/get_parameters</service>
            <service>~/list_parameters</service>
            <service>~/set_parameters</service>
            <service>~/set_parameters_atomically</service>
            <service>~/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </context>
  </contexts>
</policy>
