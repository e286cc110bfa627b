#!/usr/bin/env python3
"""ROS 2 interop of generated types: an independent DDS client and icom exchange
std_msgs/msg/String and geometry_msgs/msg/PoseStamped on `rt/<topic>`, both ways.

The client is the PyPI `cyclonedds` package (its own Cyclone and serialiser): it declares the
ROS 2 types with ROS 2's DDS names (`std_msgs::msg::dds_::String_`, ...), exactly as a ROS 2
node with rmw_cyclonedds_cpp sees them. icom's side is ros2_typed_peer (pub, then sub), which
prints its CDR body of each agreed value. Checked: the values that arrive either way, and the
bytes: the XCDR1 body the client serialises equals icom's for the same value (and what icom
received from the client). Usage: ros2_typed_interop_test.py PEER DOMAIN_ID|auto
Exit 0: all good; 77: skipped (cyclonedds not installed); 1: failure.
"""
import os
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.annotations import final
    from cyclonedds.idl.types import int32, uint32, float64
    from cyclonedds.pub import DataWriter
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
class String_(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str


@final
@dataclass
class Point_(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64
    y: float64
    z: float64


@final
@dataclass
class Quaternion_(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64
    y: float64
    z: float64
    w: float64


@final
@dataclass
class Pose_(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point_
    orientation: Quaternion_


@final
@dataclass
class PoseStamped_(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header_
    pose: Pose_


def pose(sec, nanosec, frame, position, orientation):
    return PoseStamped_(Header_(Time_(sec, nanosec), frame), Pose_(Point_(*position), Quaternion_(*orientation)))


# The values ros2_typed_peer.cpp agrees on, in its order.
VALUES = {
    "string": (String_, [String_("hello ROS 2"), String_(""), String_("caf\u00e9 \u2713"), String_("z" * 300)]),
    "pose": (PoseStamped_, [
        pose(1700000000, 123456789, "map", (1.5, -2.25, 3.0), (0.0, 0.0, 0.7071067811865476, 0.7071067811865476)),
        pose(-1, 0, "", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
        pose(7, 999999999, "base_link_with_odd_len", (-1e-9, 1e300, 42.0), (0.5, -0.5, 0.5, -0.5)),
    ]),
}

# The same loopback-only discovery as icom's default (no multicast, static peer).
LOOPBACK_ONLY = (
    '<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    '<Peers><Peer Address="127.0.0.1"/></Peers><MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>'
    "</Discovery></Domain></CycloneDDS>")

RELIABLE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(16))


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


def xcdr1_body(value):
    """The client's serialisation of `value`: the 4-byte header (checked: CDR LE) and the body."""
    data = value.serialize()
    if data[:2] != b"\x00\x01":
        raise AssertionError(f"PyPI cyclonedds wrote encapsulation {data[:4].hex()} for {value}, not XCDR1 LE")
    return data[4:]


def same_body(ours, theirs):
    """Equal bodies; a trailing zero padding (to 4) on either side does not count."""
    short, long_ = sorted((ours, theirs), key=len)
    return long_[:len(short)] == short and len(long_) - len(short) < 4 and not any(long_[len(short):])


def start_peer(peer, mode, domain_id, topic, kind):
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI")  # icom uses its own default configuration
    return subprocess.Popen([peer, mode, f"domain={domain_id}", f"system=ros2typed-{os.getpid()}", f"topic={topic}",
                             f"type={kind}", "seconds=25"], env=env, stdout=subprocess.PIPE, text=True)


def read_bodies(process, count):
    """The `body I HEX` lines the peer prints first: icom's body of each value."""
    bodies = {}
    while len(bodies) < count:
        line = process.stdout.readline()
        if not line:
            raise AssertionError("the peer ended before printing its bodies")
        word, index, text = line.split()
        if word == "body":
            bodies[int(index)] = b"" if text == "-" else bytes.fromhex(text)
    return bodies


def icom_to_client(participant, peer, domain_id, kind):
    cls, values = VALUES[kind]
    topic_name = f"typed/{kind}{os.getpid()}"
    reader = DataReader(participant, Topic(participant, "rt/" + topic_name, cls), qos=RELIABLE)
    process = start_peer(peer, "pub", domain_id, topic_name, kind)
    try:
        problems = []
        bodies = read_bodies(process, len(values))
        for i, value in enumerate(values):
            if not same_body(bodies[i], xcdr1_body(value)):
                problems.append(f"{kind} {i}: icom's body {bodies[i].hex()} != the client's {xcdr1_body(value).hex()}")
        seen = set()
        deadline = time.time() + 20
        while time.time() < deadline and len(seen) < len(values):
            for sample in reader.take(N=16):
                if sample not in values:
                    problems.append(f"{kind}: an unexpected value arrived: {sample}")
                else:
                    seen.add(values.index(sample))
            time.sleep(0.02)
        if len(seen) < len(values):
            problems.append(f"{kind}: icom -> client: only values {sorted(seen)} of {len(values)} arrived in 20 s")
        return problems
    finally:
        process.terminate()
        process.wait(timeout=10)


def client_to_icom(participant, peer, domain_id, kind):
    cls, values = VALUES[kind]
    topic_name = f"typed/back{kind}{os.getpid()}"
    writer = DataWriter(participant, Topic(participant, "rt/" + topic_name, cls), qos=RELIABLE)
    process = start_peer(peer, "sub", domain_id, topic_name, kind)
    problems = []
    try:
        read_bodies(process, len(values))
        lines = []
        collector = threading.Thread(target=lambda: lines.extend(process.stdout), daemon=True)
        collector.start()
        got = {}
        deadline = time.time() + 20
        while time.time() < deadline and process.poll() is None:
            for value in values:
                writer.write(value)
            time.sleep(0.05)
        if process.poll() is None:
            process.terminate()
        process.wait(timeout=10)
        collector.join(timeout=10)
        for line in lines:
            words = line.split()
            if words[0] == "got":
                if words[1] == "?":
                    problems.append(f"{kind}: icom received a body that is none of the values: {words[2]}")
                else:
                    got[int(words[1])] = b"" if words[2] == "-" else bytes.fromhex(words[2])
            elif words[0] == "dropped" and words[1] != "0":
                problems.append(f"{kind}: icom refused {words[1]} of the client's samples")
        for i, value in enumerate(values):
            if i not in got:
                problems.append(f"{kind}: client -> icom: value {i} did not arrive")
            elif not same_body(got[i], xcdr1_body(value)):
                problems.append(f"{kind} {i}: icom received {got[i].hex()}, the client wrote {xcdr1_body(value).hex()}")
        return problems
    finally:
        if process.poll() is None:
            process.terminate()
        process.wait(timeout=10)


def main():
    peer = sys.argv[1]
    domain_id = claim_domain_id() if sys.argv[2] == "auto" else int(sys.argv[2])
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_ONLY
    participant = DomainParticipant(domain_id)
    problems = []
    for kind in ("string", "pose"):
        problems += icom_to_client(participant, peer, domain_id, kind)
        problems += client_to_icom(participant, peer, domain_id, kind)
    if problems:
        for problem in dict.fromkeys(problems):  # each once
            print("FAIL: " + problem)
        return 1
    print("OK: std_msgs/String and geometry_msgs/PoseStamped both ways with PyPI cyclonedds, bodies byte-identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
