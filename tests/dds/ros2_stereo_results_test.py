#!/usr/bin/env python3
"""ROS 2 output of the stereo pipeline, read by an independent client.

The stereo pipeline runs in a compage process (synthetic pair, stereo, transfer) with its
`stereo/results` topic marked `ros2 = true` over DDS; the PyPI `cyclonedds` package (not icom,
not Debian's libddsc) subscribes to `rt/stereo/results` as a ROS 2 node would and checks that
every message is one valid sensor_msgs/Image: `len(data) == step * height`, `step == 2 *
width`, encoding `mono16` (the KITTI-scaled disparity, nothing else in `data`), `frame_id`,
and a wall-clock stamp (within a minute of time.time(), not the time since boot).
Usage: ros2_stereo_results_test.py COMPAGE_CLI PLUGIN_DIR
Exit 0: images arrived and were valid; 77: skipped (cyclonedds not installed); 1: failure.
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    from ros2_interop_test import Image_, LOOPBACK_ONLY, claim_domain_id
except ImportError as error:
    print(f"SKIP: the PyPI cyclonedds package is not importable ({error})")
    sys.exit(77)

WIDTH, HEIGHT, NUM_DISPARITIES = 160, 120, 32
WANTED = 3


def config(domain_id, system):
    return f"""[system]
name = {system}
stop_timeout = 5s

[dds]
domain_id = {domain_id}

[acquisition:camera]
source = synthetic
width = {WIDTH}
height = {HEIGHT}
format = gray
max_disparity = 20
rate_hz = 5
out.frames = t/frames

[stereo:match]
threads = 1
num_disparities = {NUM_DISPARITIES}
in.frames = t/frames
out.disparity = t/disparity

[transfer:out]
write =
in.disparity = t/disparity
out.results = stereo/results

[topic:t/frames]
policy = block
max_payload = 1MiB

[topic:t/disparity]
policy = block
max_payload = 1MiB
max_held = 8

[topic:stereo/results]
transport = dds
ros2 = true
ros2_frame_id = stereo_left
max_payload = 1MiB
"""


def problems_of(image):
    problems = []
    if len(image.data) != image.step * image.height:
        problems.append(f"len(data) {len(image.data)} != step {image.step} * height {image.height}")
    if (image.width, image.height, image.step) != (WIDTH, HEIGHT, 2 * WIDTH):
        problems.append(f"geometry {image.width}x{image.height} step {image.step}")
    if image.encoding != "mono16" or image.is_bigendian != 0:
        problems.append(f"encoding {image.encoding!r} big-endian {image.is_bigendian}")
    if image.header.frame_id != "stereo_left":
        problems.append(f"frame_id {image.header.frame_id!r}")
    stamp = image.header.stamp.sec + image.header.stamp.nanosec / 1e9
    if abs(stamp - time.time()) > 60:
        problems.append(f"stamp {stamp:.3f} is not the wall clock (now {time.time():.3f})")
    if len(image.data) == image.step * image.height and image.step == 2 * image.width:
        values = [int.from_bytes(bytes(image.data[i:i + 2]), "little") for i in range(0, len(image.data), 2)]
        top = max(values)
        if top == 0 or top > NUM_DISPARITIES * 256:  # KITTI: d * 256, 0 = invalid
            problems.append(f"disparities up to {top / 256:.1f} px, expected 0 < d <= {NUM_DISPARITIES}")
    return problems


def main():
    compage, plugin_dir = sys.argv[1], sys.argv[2]
    domain_id = claim_domain_id()
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_ONLY
    participant = DomainParticipant(domain_id)
    topic = Topic(participant, "rt/stereo/results", Image_)
    reader = DataReader(participant, topic, qos=Qos(Policy.Reliability.Reliable(duration(seconds=1)),
                                                   Policy.History.KeepLast(10)))
    work = tempfile.mkdtemp(prefix="ros2-stereo-")
    ini = os.path.join(work, "stereo-ros2.ini")
    with open(ini, "w") as out:
        out.write(config(domain_id, f"ros2-stereo-{os.getpid()}"))
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI")  # icom uses its own default configuration
    log = open(os.path.join(work, "compage.log"), "w+")
    process = subprocess.Popen([compage, "run", ini, "-P", plugin_dir], env=env, stdout=log,
                               stderr=subprocess.STDOUT, cwd=work)
    try:
        got = []
        deadline = time.time() + 60
        while time.time() < deadline and len(got) < WANTED and process.poll() is None:
            got.extend(reader.take(N=10))
            time.sleep(0.02)
        if len(got) < WANTED:
            log.seek(0)
            print(f"FAIL: {len(got)} images arrived on rt/stereo/results; compage:\n{log.read()[-3000:]}")
            return 1
        for image in got:
            problems = problems_of(image)
            if problems:
                print("FAIL: not a valid sensor_msgs/Image: " + "; ".join(problems))
                return 1
        print(f"OK: {len(got)} stereo results as sensor_msgs/Image (mono16 {WIDTH}x{HEIGHT}, wall-clock stamps)")
        return 0
    finally:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        log.close()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
