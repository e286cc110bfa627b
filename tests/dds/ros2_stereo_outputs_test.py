#!/usr/bin/env python3
"""The stereo pipeline's ROS 2 outputs (configs/stereo-ros2.ini), read by an independent client.

compage runs the shipped configs/stereo-ros2.ini with the synthetic source (160x120, a
calibration this test writes, so the frames carry its Q) on a domain of its own; the PyPI
`cyclonedds` package (not icom) subscribes to the four ros2 topics as a ROS 2 node would and
checks every message: sensor_msgs/Image (mono8, step * height == len(data)), CameraInfo (k, r,
p of the calibration's rectified left camera P1 and R1, plumb_bob, d zeros, width/height),
stereo_msgs/DisparityImage (f, t, min/max/delta_d, 32FC1 with step == 4 * width, invalid =
min - 1) and PointCloud2 (x y z rgb FLOAT32 at 0/4/8/12, point_step 16, len(data) == row_step,
one point per valid disparity, each reprojecting onto its pixel with the gray of the Image of
the same stamp as rgb and z == f t / d). All four share frame_id and a wall-clock stamp.
Usage: ros2_stereo_outputs_test.py COMPAGE_CLI PLUGIN_DIR CONFIG
Exit 0: every output arrived and was valid; 77: skipped (cyclonedds not installed); 1: failure.
"""
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.idl import IdlStruct
    from cyclonedds.idl.annotations import final
    from cyclonedds.idl.types import array, float32, float64, sequence, uint8, uint32
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    from ros2_interop_test import Header_, Image_, LOOPBACK_ONLY, claim_domain_id
except ImportError as error:
    print(f"SKIP: the PyPI cyclonedds package is not importable ({error})")
    sys.exit(77)


@final
@dataclass
class RegionOfInterest_(IdlStruct, typename="sensor_msgs::msg::dds_::RegionOfInterest_"):
    x_offset: uint32
    y_offset: uint32
    height: uint32
    width: uint32
    do_rectify: bool


@final
@dataclass
class CameraInfo_(IdlStruct, typename="sensor_msgs::msg::dds_::CameraInfo_"):
    header: Header_
    height: uint32
    width: uint32
    distortion_model: str
    d: sequence[float64]
    k: array[float64, 9]
    r: array[float64, 9]
    p: array[float64, 12]
    binning_x: uint32
    binning_y: uint32
    roi: RegionOfInterest_


@final
@dataclass
class DisparityImage_(IdlStruct, typename="stereo_msgs::msg::dds_::DisparityImage_"):
    header: Header_
    image: Image_
    f: float32
    t: float32
    valid_window: RegionOfInterest_
    min_disparity: float32
    max_disparity: float32
    delta_d: float32


@final
@dataclass
class PointField_(IdlStruct, typename="sensor_msgs::msg::dds_::PointField_"):
    name: str
    offset: uint32
    datatype: uint8
    count: uint32


@final
@dataclass
class PointCloud2_(IdlStruct, typename="sensor_msgs::msg::dds_::PointCloud2_"):
    header: Header_
    height: uint32
    width: uint32
    fields: sequence[PointField_]
    is_bigendian: bool
    point_step: uint32
    row_step: uint32
    data: sequence[uint8]
    is_dense: bool


WIDTH, HEIGHT, NUM_DISPARITIES = 160, 120, 32
# The calibration: an ideal rectified pair whose principal point is off the centre, so the
# camera cannot come from the defaults (focal_px 1000, the image centre).
F, CX, CY, BASELINE = 400.0, 70.25, 64.5, 0.12
K = [F, 0, CX, 0, F, CY, 0, 0, 1]
IDENTITY = [1, 0, 0, 0, 1, 0, 0, 0, 1]
P1 = [F, 0, CX, 0, 0, F, CY, 0, 0, 0, 1, 0]
P2 = [F, 0, CX, -F * BASELINE, 0, F, CY, 0, 0, 0, 1, 0]
Q = [1, 0, 0, -CX, 0, 1, 0, -CY, 0, 0, 0, F, 0, 0, 1 / BASELINE, 0]
TOPICS = {"image": "stereo/left/image_rect", "camera_info": "stereo/left/camera_info",
          "disparity": "stereo/disparity_image", "points": "stereo/points"}
WANTED = 3  # frames with all four messages


def matrix(name, rows, cols, values):
    data = ", ".join(repr(float(v)) for v in values)
    return f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n   data: [ {data} ]\n"


def calibration_yaml():
    return ("%YAML:1.0\n---\n" + f"image_width: {WIDTH}\nimage_height: {HEIGHT}\n" + matrix("K1", 3, 3, K) +
            matrix("D1", 1, 5, [0] * 5) + matrix("K2", 3, 3, K) + matrix("D2", 1, 5, [0] * 5) +
            matrix("R", 3, 3, IDENTITY) + matrix("T", 3, 1, [-BASELINE, 0, 0]) + matrix("R1", 3, 3, IDENTITY) +
            matrix("R2", 3, 3, IDENTITY) + matrix("P1", 3, 4, P1) + matrix("P2", 3, 4, P2) + matrix("Q", 4, 4, Q))


def close(a, b, tolerance=1e-6):
    return all(abs(x - y) <= tolerance * max(1.0, abs(y)) for x, y in zip(a, b)) and len(a) == len(b)


def check_header(what, header, problems):
    if header.frame_id != "camera_left_optical":
        problems.append(f"{what}: frame_id {header.frame_id!r}")
    stamp = header.stamp.sec + header.stamp.nanosec / 1e9
    if abs(stamp - time.time()) > 60:
        problems.append(f"{what}: stamp {stamp:.3f} is not the wall clock (now {time.time():.3f})")


def check_image(image, problems):
    check_header("Image", image.header, problems)
    if len(image.data) != image.step * image.height:
        problems.append(f"Image: len(data) {len(image.data)} != step {image.step} * height {image.height}")
    if (image.width, image.height, image.step, image.encoding, image.is_bigendian) != (WIDTH, HEIGHT, WIDTH, "mono8", 0):
        problems.append(f"Image: {image.width}x{image.height} step {image.step} {image.encoding!r}")


def check_camera_info(info, problems):
    check_header("CameraInfo", info.header, problems)
    if (info.width, info.height, info.distortion_model) != (WIDTH, HEIGHT, "plumb_bob"):
        problems.append(f"CameraInfo: {info.width}x{info.height} {info.distortion_model!r}")
    if any(v != 0 for v in info.d):
        problems.append(f"CameraInfo: d {list(info.d)} (the image is rectified)")
    # k and p: the rectified left projection P1; r: R1 of this calibration (identity).
    for name, got, want in (("k", info.k, K), ("r", info.r, IDENTITY), ("p", info.p, P1)):
        if not close(list(got), want):
            problems.append(f"CameraInfo: {name} {list(got)} != {want}")


def disparities(disparity):
    image = disparity.image
    return struct.unpack(f"<{image.width * image.height}f", bytes(image.data))


def check_disparity(disparity, problems):
    check_header("DisparityImage", disparity.header, problems)
    image = disparity.image
    if (image.width, image.height, image.encoding, image.step) != (WIDTH, HEIGHT, "32FC1", 4 * WIDTH):
        problems.append(f"DisparityImage: image {image.width}x{image.height} {image.encoding!r} step {image.step}")
        return
    if len(image.data) != image.step * image.height:
        problems.append(f"DisparityImage: len(data) {len(image.data)} != step * height")
        return
    want = (F, BASELINE, 0.0, NUM_DISPARITIES - 1.0, 1 / 256)
    got = (disparity.f, disparity.t, disparity.min_disparity, disparity.max_disparity, disparity.delta_d)
    if not close(got, want, 1e-6):
        problems.append(f"DisparityImage: f t min max delta_d {got} != {want}")
    values = disparities(disparity)
    valid = [d for d in values if d != disparity.min_disparity - 1]
    if not valid or any(not (0 < d <= NUM_DISPARITIES) for d in valid):
        problems.append(f"DisparityImage: {len(valid)} valid values, range {min(valid, default=0)}..{max(valid, default=0)}")
    w = disparity.valid_window
    if w.width == 0 or w.x_offset + w.width > WIDTH or w.y_offset + w.height > HEIGHT:
        problems.append(f"DisparityImage: valid_window {w}")


def check_points(cloud, disparity, image, problems):
    check_header("PointCloud2", cloud.header, problems)
    fields = [(f.name, f.offset, f.datatype, f.count) for f in cloud.fields]
    if fields != [("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1), ("rgb", 12, 7, 1)]:
        problems.append(f"PointCloud2: fields {fields}")
    if (cloud.height, cloud.point_step, cloud.row_step, cloud.is_dense, cloud.is_bigendian) != (
            1, 16, cloud.width * 16, True, False):
        problems.append(f"PointCloud2: height {cloud.height} point_step {cloud.point_step} row_step "
                        f"{cloud.row_step} (width {cloud.width}) dense {cloud.is_dense}")
    if len(cloud.data) != cloud.row_step or cloud.width * cloud.height * 16 != len(cloud.data):
        problems.append(f"PointCloud2: len(data) {len(cloud.data)}, row_step {cloud.row_step}, width {cloud.width}")
        return
    values = disparities(disparity)
    valid = sum(1 for d in values if d > 0)
    if cloud.width != valid:
        problems.append(f"PointCloud2: {cloud.width} points, {valid} valid disparities")
    data = bytes(cloud.data)
    for i in range(cloud.width):
        x, y, z, rgb = struct.unpack_from("<fffI", data, 16 * i)
        u, v = round(x * F / z + CX), round(y * F / z + CY)
        if not (0 <= u < WIDTH and 0 <= v < HEIGHT):
            problems.append(f"PointCloud2: point {i} ({x}, {y}, {z}) is outside the image")
            return
        gray = image.data[v * WIDTH + u]
        d = values[v * WIDTH + u]
        if rgb != gray * 0x010101 or not math.isclose(z, F * BASELINE / d, rel_tol=1e-4):
            problems.append(f"PointCloud2: point {i} at ({u}, {v}): rgb {rgb:#08x} z {z}, pixel gray {gray} d {d}")
            return


def main():
    compage, plugin_dir, shipped = sys.argv[1], sys.argv[2], sys.argv[3]
    domain_id = claim_domain_id()
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_ONLY
    participant = DomainParticipant(domain_id)
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(16))
    types = {"image": Image_, "camera_info": CameraInfo_, "disparity": DisparityImage_, "points": PointCloud2_}
    readers = {key: DataReader(participant, Topic(participant, "rt/" + TOPICS[key], types[key]), qos=qos)
               for key in TOPICS}
    work = tempfile.mkdtemp(prefix="ros2-stereo-outputs-")
    calibration = os.path.join(work, "calibration.yml")
    with open(calibration, "w") as out:
        out.write(calibration_yaml())
    sets = [f"system.name=ros2-stereo-outputs-{os.getpid()}", f"dds.domain_id={domain_id}", "camera.source=synthetic",
            "camera.left=", "camera.right=", f"camera.width={WIDTH}", f"camera.height={HEIGHT}", "camera.format=gray",
            "camera.max_disparity=20", "camera.rate_hz=5", f"match.num_disparities={NUM_DISPARITIES}", "match.threads=1",
            f"match.calibration={calibration}"]
    command = [compage, "run", shipped, "-P", plugin_dir]
    for s in sets:
        command += ["--set", s]
    env = dict(os.environ)
    env.pop("CYCLONEDDS_URI")  # icom uses its own default configuration
    log = open(os.path.join(work, "compage.log"), "w+")
    process = subprocess.Popen(command, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=work)
    try:
        got = {key: {} for key in TOPICS}  # stamp -> message

        def complete():
            return [s for s in got["image"] if all(s in got[key] for key in TOPICS)]

        deadline = time.time() + 60
        while time.time() < deadline and len(complete()) < WANTED and process.poll() is None:
            for key, reader in readers.items():
                for message in reader.take(N=16):
                    got[key][(message.header.stamp.sec, message.header.stamp.nanosec)] = message
            time.sleep(0.02)
        stamps = complete()
        if len(stamps) < WANTED:
            log.seek(0)
            counts = ", ".join(f"{key} {len(got[key])}" for key in TOPICS)
            print(f"FAIL: {len(stamps)} frames with all four outputs ({counts}); compage:\n{log.read()[-3000:]}")
            return 1
        for key in TOPICS:  # every message, not only the complete frames
            for message in got[key].values():
                problems = []
                {"image": check_image, "camera_info": check_camera_info, "disparity": check_disparity,
                 "points": lambda m, p: check_header("PointCloud2", m.header, p)}[key](message, problems)
                if problems:
                    print("FAIL: " + "; ".join(problems))
                    return 1
        for stamp in stamps:
            problems = []
            check_points(got["points"][stamp], got["disparity"][stamp], got["image"][stamp], problems)
            if problems:
                print("FAIL: " + "; ".join(problems))
                return 1
        points = [got["points"][s].width for s in stamps]
        print(f"OK: {len(stamps)} frames as Image, CameraInfo, DisparityImage and PointCloud2 ({points} points)")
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
