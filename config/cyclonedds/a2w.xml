<?xml version="1.0" encoding="UTF-8"?>
<!--
  CycloneDDS for the link to the Unitree A2-W (docs/DEPLOYMENT.md, section 4), referenced by
  CYCLONEDDS_URI: launch/quadruped.launch.py sets it to this file (cyclonedds_uri:= to change it).

  Edit two things only:
    * NetworkInterface name: the interface on the robot's network, 192.168.123.0/24 (Unitree's
      convention); find it with `ip -br addr | grep 192.168.123`. Without it CycloneDDS may pick
      another interface (Wi-Fi, docker0) and never see the robot.
    * Domain Id: "any" applies this to whatever ROS_DOMAIN_ID says; the robot's DDS runs in
      domain 0, so keep ROS_DOMAIN_ID unset or 0 (a number here would only make the file apply to
      that one domain, it does not choose the domain).
  RMW_IMPLEMENTATION must be rmw_cyclonedds_cpp for ROS 2 to read this file at all.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/master/etc/cyclonedds.xsd">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0" priority="default" multicast="default"/>
      </Interfaces>
    </General>
  </Domain>
</CycloneDDS>
