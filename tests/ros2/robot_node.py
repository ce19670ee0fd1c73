"""A small ROS 2 robot driver for uframe's ROS 2 integration tests, in rclpy (run it with the
Python 3.11 of the venv that holds the ROS 2 wheels; see .ci/run).

The ROS 2 twin of tests/ros/robot_node.py: publishes the TCP pose in the robot base frame at
50 Hz on `tcp_pose` (geometry_msgs/msg/PoseStamped, metres, REP 103, the default QoS: reliable,
keep last 10), follows motion goals on `goal` (same type) at `speed_m_s`, and publishes a
probe reading on `probe` (std_msgs/msg/Float64, metres): the tip's height above the table
plane z = `table_z_m`. Names are relative, so `--ros-args -r __ns:=/arm` puts them under /arm.
The reported pose carries a little Gaussian noise (`noise_m` per axis), like a real arm's
encoders.

`fault` plays a broken sensor: "nan_probe" publishes NaN as the probe reading, "nan_pose" a
NaN x in every pose (a ROS 2 rosbridge server turns both into JSON null).
"""

import math
import random

import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from std_msgs.msg import Float64

RATE_HZ = 50.0


class Robot(Node):
    def __init__(self):
        super().__init__("uframe_test_robot")
        start = self.declare_parameter("start", [0.45, 0.0, 0.15]).value
        self.speed = float(self.declare_parameter("speed_m_s", 0.5).value)
        self.noise = float(self.declare_parameter("noise_m", 0.00001).value)
        self.table_z = float(self.declare_parameter("table_z_m", 0.0).value)
        self.fault = self.declare_parameter("fault", "").value
        self.position = [float(v) for v in start]
        self.target = list(self.position)
        self.pose_pub = self.create_publisher(PoseStamped, "tcp_pose", 10)
        self.probe_pub = self.create_publisher(Float64, "probe", 10)
        self.create_subscription(PoseStamped, "goal", self.on_goal, 10)
        self.create_timer(1.0 / RATE_HZ, self.tick)
        self.get_logger().info(f"uframe test robot at {self.position}, {self.speed:.2f} m/s")

    def on_goal(self, msg):
        p = msg.pose.position
        self.target = [p.x, p.y, p.z]

    def tick(self):
        step = self.speed / RATE_HZ
        to_go = [t - p for t, p in zip(self.target, self.position)]
        distance = math.sqrt(sum(d * d for d in to_go))
        if distance <= step:
            self.position = list(self.target)
        else:
            self.position = [p + d * step / distance for p, d in zip(self.position, to_go)]

        msg = PoseStamped()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = "base"
        msg.pose.position.x = self.position[0] + random.gauss(0.0, self.noise)
        msg.pose.position.y = self.position[1] + random.gauss(0.0, self.noise)
        msg.pose.position.z = self.position[2] + random.gauss(0.0, self.noise)
        if self.fault == "nan_pose":
            msg.pose.position.x = math.nan
        # Tool pointing down: 180 degrees about x.
        msg.pose.orientation.x = 1.0
        msg.pose.orientation.w = 0.0
        self.pose_pub.publish(msg)
        probe = self.position[2] - self.table_z + random.gauss(0.0, self.noise)
        if self.fault == "nan_probe":
            probe = math.nan
        self.probe_pub.publish(Float64(data=probe))


def main():
    rclpy.init()
    node = Robot()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


if __name__ == "__main__":
    main()
