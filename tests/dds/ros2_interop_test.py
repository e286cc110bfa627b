#!/usr/bin/env python3
"""ROS 2 interop: an independent DDS client reads icom frames as sensor_msgs/msg/Image.

The client is the PyPI `cyclonedds` package (another Cyclone release than Debian's, with its
own libddsc): it declares the ROS 2 types itself, with ROS 2's DDS names, and subscribes to
`rt/<topic>`, exactly as a ROS 2 node with rmw_cyclonedds_cpp would. icom's side is
dds_test_peer ros-pub. Usage: ros2_interop_test.py PEER DOMAIN_ID|auto
Exit 0: images arrived intact; 77: skipped (cyclonedds not installed); 1: failure.
"""
import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass

try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.annotations import final
    from cyclonedds.idl.types import int32, uint32, uint8, sequence
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
except ImportError as error:  # pip could not install it: say so, do not pretend to pass
    print(f"SKIP: the PyPI cyclonedds package is not importable ({error})")
    sys.exit(77)


@final
@dataclass
class Time_(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32
    nanosec: uint32


@final
@dataclass
class Header_(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time_
    frame_id: str


@final
@dataclass
class Image_(IdlStruct, typename="sensor_msgs::msg::dds_::Image_"):
    header: Header_
    height: uint32
    width: uint32
    encoding: str
    is_bigendian: uint8
    step: uint32
    data: sequence[uint8]


# The same loopback-only discovery as icom's default (no multicast, static peer).
LOOPBACK_ONLY = (
    '<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    '<Peers><Peer Address="127.0.0.1"/></Peers><MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>'
    "</Discovery></Domain></CycloneDDS>")


def claim_domain_id():
    """A Cyclone domain id no other test process holds: tests/support/dds_domain.hpp's rule
    (1 ... 232, held by binding the abstract socket "icom-test-dds-domain-ID" while we run)."""
    start = os.getpid() % 232
    for i in range(232):
        domain_id = 1 + (start + i) % 232
        holder = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        try:
            holder.bind(f"\0icom-test-dds-domain-{domain_id}")
        except OSError:
            holder.close()
            continue
        claim_domain_id.holder = holder  # kept open until the process exits
        return domain_id
    return 1 + start


def main():
    peer = sys.argv[1]
    domain_id = claim_domain_id() if sys.argv[2] == "auto" else int(sys.argv[2])
    topic_name = f"interop/cam{os.getpid()}"
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_ONLY
    participant = DomainParticipant(domain_id)
    topic = Topic(participant, "rt/" + topic_name, Image_)
    reader = DataReader(participant, topic, qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)),
                                                   Policy.History.KeepLast(10)))
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI")  # icom uses its own default configuration
    process = subprocess.Popen([peer, "ros-pub", f"domain={domain_id}", f"system=interop-{os.getpid()}", f"topic={topic_name}",
                                "seconds=30"], env=env, stdout=subprocess.PIPE, text=True)
    try:
        got = []
        deadline = time.time() + 20
        while time.time() < deadline and len(got) < 5:
            for image in reader.take(N=10):
                got.append(image)
            time.sleep(0.02)
        if len(got) < 5:
            print(f"FAIL: {len(got)} images arrived in 20 s on rt/{topic_name}")
            return 1
        for image in got:
            expected = bytes(i % 251 for i in range(64 * 48 * 3))
            problems = []
            if (image.width, image.height, image.step) != (64, 48, 192):
                problems.append(f"geometry {image.width}x{image.height} step {image.step}")
            if image.encoding != "rgb8" or image.is_bigendian != 0:
                problems.append(f"encoding {image.encoding!r} big-endian {image.is_bigendian}")
            if image.header.frame_id != "icom_camera" or image.header.stamp.nanosec != 5:
                problems.append(f"header {image.header}")
            if bytes(image.data) != expected:
                problems.append(f"data ({len(image.data)} bytes) differs")
            if problems:
                print("FAIL: " + "; ".join(problems))
                return 1
        print(f"OK: {len(got)} sensor_msgs/Image samples, {64 * 48 * 3} bytes each, read by PyPI cyclonedds")
        return 0
    finally:
        process.terminate()
        process.wait(timeout=10)


if __name__ == "__main__":
    sys.exit(main())
