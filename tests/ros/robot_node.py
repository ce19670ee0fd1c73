#!/usr/bin/python3
"""A small robot driver for uframe's ROS integration tests (run it with Debian's
/usr/bin/python3, the interpreter that sees rospy).

Publishes the TCP pose in the robot base frame at 50 Hz on `tcp_pose`
(geometry_msgs/PoseStamped, metres, REP 103), follows motion goals on `goal` (same type) at
`~speed_m_s`, and publishes a probe reading on `probe` (std_msgs/Float64, metres): the tip's
height above the table plane z = `~table_z_m`. Names are relative, so `__ns:=/arm` puts them
under /arm. The reported pose carries a little Gaussian noise (`~noise_m` per axis), like a
real arm's encoders.
"""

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
    rate_hz = 50.0

    position = [float(v) for v in start]
    target = list(position)

    def on_goal(msg):
        p = msg.pose.position
        target[:] = [p.x, p.y, p.z]

    pose_pub = rospy.Publisher("tcp_pose", PoseStamped, queue_size=10)
    probe_pub = rospy.Publisher("probe", Float64, queue_size=10)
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
        seq += 1
        try:
            rate.sleep()
        except rospy.ROSInterruptException:
            break


if __name__ == "__main__":
    main()
