<?xml version="1.0" encoding="UTF-8"?>
<!-- What every ROS 2 node needs (sros2's own common/node.xml): parameters, rosout, parameter events. -->
<profile>
  <topics publish="ALLOW">
    <topic>rosout</topic>
    <topic>parameter_events</topic>
  </topics>
  <topics subscribe="ALLOW">
    <topic>parameter_events</topic>
  </topics>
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
