<?xml version="1.0"?>
<!-- The part of ROS's geometry_msgs that uframe uses, its field lists written from the ROS 1
     message documentation. roslibrust's code generator reads this folder (build.rs);
     catkin marks it as a ROS 1 package, and ROS 1 checks the generated MD5 sums. -->
<package format="2">
  <name>geometry_msgs</name>
  <version>0.0.0</version>
  <description>The subset of geometry_msgs that uframe's ROS backend needs.</description>
  <maintainer email="dev@uframe.invalid">uframe</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
