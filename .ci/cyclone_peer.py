"""Interoperability check: a ROS 2 peer on Eclipse Cyclone DDS (the `cyclonedds` wheel,
which bundles the C library) talks to `veer ros`.

It publishes four free-space ranges, odometry and the operator's command with ROS 2's wire
conventions (topic `/x` is DDS topic `rt/x`, type `pkg/msg/T` is `pkg::msg::dds_::T_`,
XCDR1 little-endian, reliable commands), and checks that `veer ros` answers on `/cmd`
with the operator's command passed through (nothing near, so the assist leaves it as it
is) after a neutral stick released the watchdog. Exit 0 on success, 1 with a reason.

Usage: ROS_DOMAIN_ID=N python cyclone_peer.py   (veer ros running, localhost only)
"""

import os
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float32, float64, int32, uint32, uint8, array
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Range(IdlStruct, typename="sensor_msgs::msg::dds_::Range_"):
    header: Header
    radiation_type: uint8
    field_of_view: float32
    min_range: float32
    max_range: float32
    range: float32
    variance: float32  # Jazzy's layout (veer ros defaults to jazzy)


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Vector3
    orientation: Quaternion


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: array[float64, 36]


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: array[float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class AckermannDrive(IdlStruct, typename="ackermann_msgs::msg::dds_::AckermannDrive_"):
    steering_angle: float32
    steering_angle_velocity: float32
    speed: float32
    acceleration: float32
    jerk: float32


@dataclass
class AckermannDriveStamped(IdlStruct, typename="ackermann_msgs::msg::dds_::AckermannDriveStamped_"):
    header: Header
    drive: AckermannDrive


def stamp(t):
    sec = int(t)
    return Time(sec=sec, nanosec=int((t - sec) * 1e9))


def zero3():
    return Vector3(0.0, 0.0, 0.0)


def main():
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    dp = DomainParticipant(domain)
    xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    best_effort = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5), xcdr1)
    reliable = Qos(
        Policy.Reliability.Reliable(duration(milliseconds=100)),
        Policy.History.KeepLast(10),
        xcdr1,
    )
    ranges = [
        DataWriter(dp, Topic(dp, f"rt/range/{n}", Range), best_effort)
        for n in ["lf", "lr", "rf", "rr"]
    ]
    odom = DataWriter(dp, Topic(dp, "rt/odom", Odometry), best_effort)
    cmd_in = DataWriter(dp, Topic(dp, "rt/cmd_in", AckermannDriveStamped), reliable)
    cmd_out = DataReader(dp, Topic(dp, "rt/cmd", AckermannDriveStamped), reliable)

    got = []
    start = time.time()
    while time.time() - start < 20.0:
        now = time.time()
        for w, name in zip(ranges, ["lf", "lr", "rf", "rr"]):
            w.write(Range(Header(stamp(now), name), 1, 0.05, 0.1, 0.8, float("inf"), 0.0))
        odom.write(
            Odometry(
                Header(stamp(now), "odom"),
                "base_link",
                PoseWithCovariance(Pose(zero3(), Quaternion(0.0, 0.0, 0.0, 1.0)), [0.0] * 36),
                TwistWithCovariance(Twist(Vector3(0.3, 0.0, 0.0), zero3()), [0.0] * 36),
            )
        )
        # A neutral stick for the first 2 s (it releases the watchdog), then a push.
        pushing = now - start > 2.0
        speed, steer = (0.4, 0.1) if pushing else (0.0, 0.0)
        cmd_in.write(
            AckermannDriveStamped(
                Header(stamp(now), "base_link"), AckermannDrive(steer, 0.0, speed, 0.0, 0.0)
            )
        )
        for m in cmd_out.take(N=100):
            if pushing:
                got.append((m.drive.speed, m.drive.steering_angle))
        if len(got) > 50:
            break
        time.sleep(0.02)
    if not got:
        print("cyclone peer: no filtered command from veer ros on /cmd", file=sys.stderr)
        return 1
    speed, steer = got[-1]
    if abs(speed - 0.4) > 1e-3 or abs(steer - 0.1) > 1e-3:
        print(
            f"cyclone peer: expected the command passed through (0.4 m/s, 0.1 rad), got {speed} m/s, {steer} rad",
            file=sys.stderr,
        )
        return 1
    print(
        f"cyclone peer: {len(got)} filtered commands from veer ros; last {speed:.3f} m/s, {steer:.3f} rad"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
