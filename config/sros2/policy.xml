<?xml version="1.0" encoding="UTF-8"?>
<!-- SROS2 access control for a vistamp cell (sros2 policy format 0.2.0; see docs/SECURITY.md for the commands).
     Three enclaves: the planner (serves planning, commands the arm), perception (publishes targets and obstacles,
     may ask for plans) and the operator's tools (ros2 service call, vistamp-call, vistamp-objects). Any other
     participant, on this machine or on the cell network, can neither call the planner nor command the arm. The
     UR driver's own enclave must allow the planner's action goals (its policy is the driver's, not ours). -->
<policy version="0.2.0" xmlns:xi="http://www.w3.org/2001/XInclude">
  <enclaves>
    <enclave path="/vistamp/planner_node">
      <profiles>
        <profile ns="/" node="planner_node">
          <xi:include href="common_node.xml" parse="xml" xpointer="xpointer(/profile/*)"/>
          <services reply="ALLOW">
            <service>plan_to_illuminate</service>
            <service>vistamp/cancel_execution</service>
            <service>vistamp/apply_collision_objects</service>
            <service>vistamp/get_collision_objects</service>
          </services>
          <actions execute="ALLOW">
            <action>vistamp/illuminate</action>
          </actions>
          <actions call="ALLOW">
            <action>scaled_joint_trajectory_controller/follow_joint_trajectory</action>
          </actions>
          <topics subscribe="ALLOW">
            <topic>joint_states</topic>
            <topic>tf</topic>
            <topic>tf_static</topic>
            <topic>collision_object</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>vistamp/planned_trajectory</topic>
            <topic>vistamp/markers</topic>
            <topic>vistamp/scene_markers</topic>
            <topic>vistamp/execution_feedback</topic>
          </topics>
        </profile>
        <!-- the planner's action clients live on a second node of the same process (see ros/execution.py) -->
        <profile ns="/" node="planner_node_execution">
          <xi:include href="common_node.xml" parse="xml" xpointer="xpointer(/profile/*)"/>
          <actions call="ALLOW">
            <action>scaled_joint_trajectory_controller/follow_joint_trajectory</action>
          </actions>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/vistamp/perception_node">
      <profiles>
        <profile ns="/" node="perception_node">
          <xi:include href="common_node.xml" parse="xml" xpointer="xpointer(/profile/*)"/>
          <topics subscribe="ALLOW">
            <topic>zed/zed_node/obj_det/objects</topic>
            <topic>tf</topic>
            <topic>tf_static</topic>
          </topics>
          <topics publish="ALLOW">
            <topic>vistamp/target_sphere</topic>
            <topic>vistamp/target_marker</topic>
            <topic>collision_object</topic>
          </topics>
          <services request="ALLOW">
            <service>plan_to_illuminate</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/vistamp/operator">
      <profiles>
        <profile ns="/" node="*">
          <xi:include href="common_node.xml" parse="xml" xpointer="xpointer(/profile/*)"/>
          <services request="ALLOW">
            <service>plan_to_illuminate</service>
            <service>vistamp/cancel_execution</service>
            <service>vistamp/apply_collision_objects</service>
            <service>vistamp/get_collision_objects</service>
          </services>
          <actions call="ALLOW">
            <action>vistamp/illuminate</action>
          </actions>
          <topics publish="ALLOW">
            <topic>collision_object</topic>
          </topics>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
