#!/usr/bin/python3
"""A small robot driver for uframe's ROS integration tests (run it with Debian's
/usr/bin/python3, the interpreter that sees rospy).

Publishes the TCP pose in the robot base frame at 50 Hz on `tcp_pose`
(geometry_msgs/PoseStamped, metres, REP 103), follows motion goals on `goal` (same type) at
`~speed_m_s`, and publishes a probe reading on `probe` (std_msgs/Float64, metres): the tip's
height above the table plane z = `~table_z_m`. Names are relative, so `__ns:=/arm` puts them
under /arm. The reported pose carries a little Gaussian noise (`~noise_m` per axis), like a
real arm's encoders.

It also plays a wrist camera's landmark detector, the way ArUco/AprilTag nodes publish with
the base as their reference frame: while the TCP is 0.1 to 0.6 m above the landmark at
`~landmark_m` (turned `~landmark_yaw_rad` about z) and within 30 degrees of straight above
it, the landmark's pose goes out on `landmark_pose` (geometry_msgs/PoseStamped, frame "base");
otherwise nothing, as a detector that sees no marker.
"""

import math

import random

import rospy
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Float64


def main():
    rospy.init_node("uframe_test_robot")
    start = rospy.get_param("~start", [0.45, 0.0, 0.15])
    speed = float(rospy.get_param("~speed_m_s", 0.5))
    noise = float(rospy.get_param("~noise_m", 0.00001))
    table_z = float(rospy.get_param("~table_z_m", 0.0))
    landmark = [float(v) for v in rospy.get_param("~landmark_m", [0.5, 0.1, 0.0])]
    landmark_yaw = float(rospy.get_param("~landmark_yaw_rad", 0.3))
    rate_hz = 50.0

    position = [float(v) for v in start]
    target = list(position)

    def on_goal(msg):
        p = msg.pose.position
        target[:] = [p.x, p.y, p.z]

    pose_pub = rospy.Publisher("tcp_pose", PoseStamped, queue_size=10)
    probe_pub = rospy.Publisher("probe", Float64, queue_size=10)
    landmark_pub = rospy.Publisher("landmark_pose", PoseStamped, queue_size=10)
    rospy.Subscriber("goal", PoseStamped, on_goal, queue_size=10)
    rospy.loginfo("uframe test robot at %s, %.2f m/s", position, speed)

    step = speed / rate_hz
    rate = rospy.Rate(rate_hz)
    seq = 0
    while not rospy.is_shutdown():
        to_go = [t - p for t, p in zip(target, position)]
        distance = sum(d * d for d in to_go) ** 0.5
        if distance <= step:
            position[:] = target
        else:
            position[:] = [p + d * step / distance for p, d in zip(position, to_go)]

        msg = PoseStamped()
        msg.header.seq = seq
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = "base"
        msg.pose.position.x = position[0] + random.gauss(0.0, noise)
        msg.pose.position.y = position[1] + random.gauss(0.0, noise)
        msg.pose.position.z = position[2] + random.gauss(0.0, noise)
        # Tool pointing down: 180 degrees about x.
        msg.pose.orientation.x = 1.0
        msg.pose.orientation.w = 0.0
        pose_pub.publish(msg)
        probe_pub.publish(Float64(data=position[2] - table_z + random.gauss(0.0, noise)))
        sight = [p - q for p, q in zip(position, landmark)]
        height = sight[2]
        off_axis = math.hypot(sight[0], sight[1])
        if 0.1 <= height <= 0.6 and off_axis <= height * math.tan(math.radians(30.0)):
            seen = PoseStamped()
            seen.header.seq = seq
            seen.header.stamp = msg.header.stamp
            seen.header.frame_id = "base"
            seen.pose.position.x = landmark[0] + random.gauss(0.0, noise)
            seen.pose.position.y = landmark[1] + random.gauss(0.0, noise)
            seen.pose.position.z = landmark[2] + random.gauss(0.0, noise)
            seen.pose.orientation.z = math.sin(landmark_yaw / 2.0)
            seen.pose.orientation.w = math.cos(landmark_yaw / 2.0)
            landmark_pub.publish(seen)
        seq += 1
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
