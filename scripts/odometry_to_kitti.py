#!/usr/bin/env python3
"""Turns recorded odometry (nav_msgs/Odometry in a bag) into a KITTI pose file.

The odometry gives base_link in odom; KITTI pose files hold the left camera of frame i in
the frame of camera 0 (x right, y down, z forward). With T_bc = pose of the camera in
base_link (from /tf_static, e.g. the one kitti_to_bag writes):

    P_cam(i) = (T_bc^-1 P_base(0) T_bc)^-1 (T_bc^-1 P_base(i) T_bc)

so the first pose is the identity even when the odometry did not start at identity.
Also writes, on request, the matching ground truth (the /ground_truth/pose messages of the
bag made by kitti_to_bag, at the same stamps) and the stamps: when the odometry skipped
frames, the two files still pair up line by line.

Only the Python standard library and rosbag: no numpy on Debian's ROS python.
"""

import argparse
import math
import os
import sys
import tempfile

DEFAULT_TOPIC = "/stereo_odometry/odometry"
DEFAULT_CAMERA_FRAME = "camera_left_optical"


# --- rigid transforms as 3x4 row-major lists [R | t] ------------------------------------------

def from_quaternion(x, y, z, w, tx=0.0, ty=0.0, tz=0.0):
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not n > 0.0:
        raise ValueError("zero quaternion")
    x, y, z, w = x / n, y / n, z / n, w / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), tx],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), ty],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), tz],
    ]


def identity():
    return [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]


def compose(a, b):
    """a * b."""
    out = []
    for r in range(3):
        row = [sum(a[r][k] * b[k][c] for k in range(3)) for c in range(3)]
        row.append(sum(a[r][k] * b[k][3] for k in range(3)) + a[r][3])
        out.append(row)
    return out


def inverse(a):
    rt = [[a[c][r] for c in range(3)] for r in range(3)]
    t = [-sum(rt[r][k] * a[k][3] for k in range(3)) for r in range(3)]
    return [rt[r] + [t[r]] for r in range(3)]


def from_pose_msg(pose):
    q, p = pose.orientation, pose.position
    return from_quaternion(q.x, q.y, q.z, q.w, p.x, p.y, p.z)


def from_transform_msg(transform):
    q, t = transform.rotation, transform.translation
    return from_quaternion(q.x, q.y, q.z, q.w, t.x, t.y, t.z)


def format_pose(pose):
    return " ".join("%.12e" % pose[r][c] for r in range(3) for c in range(4))


def read_pose_file(path):
    poses = []
    with open(path) as f:
        for number, line in enumerate(f, 1):
            if not line.strip():
                continue
            values = [float(v) for v in line.split()]
            if len(values) != 12:
                raise RuntimeError("%s:%d: %d numbers, a KITTI pose needs 12" % (path, number, len(values)))
            poses.append([values[0:4], values[4:8], values[8:12]])
    return poses


def max_difference(a, b):
    """Largest position difference [m] and rotation-matrix element difference between two pose lists."""
    if len(a) != len(b):
        raise RuntimeError("%d poses against %d" % (len(a), len(b)))
    position = 0.0
    rotation = 0.0
    for p, q in zip(a, b):
        position = max(position, math.sqrt(sum((p[r][3] - q[r][3]) ** 2 for r in range(3))))
        rotation = max(rotation, max(abs(p[r][c] - q[r][c]) for r in range(3) for c in range(3)))
    return position, rotation


def write_atomically(path, lines):
    """Writes the lines to a temporary file next to path, then renames it: never half-written."""
    folder = os.path.dirname(os.path.abspath(path))
    try:
        handle, temporary = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    except OSError as e:
        raise RuntimeError("cannot write %s: %s" % (path, e.strerror))
    try:
        with os.fdopen(handle, "w") as f:
            for line in lines:
                f.write(line + "\n")
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


# --- bags ------------------------------------------------------------------------------------

def static_transforms(bag):
    """child frame -> (parent frame, parent_from_child) from every /tf_static message in a bag."""
    parents = {}
    for _, message, _ in bag.read_messages(topics=["/tf_static"]):
        for transform in message.transforms:
            child = transform.child_frame_id.lstrip("/")
            parents[child] = (transform.header.frame_id.lstrip("/"), from_transform_msg(transform.transform))
    return parents


def base_from_camera(parents, base_frame, camera_frame):
    """Pose of camera_frame in base_frame, walking the static tree up from the camera; None if unconnected."""
    base_frame, camera_frame = base_frame.lstrip("/"), camera_frame.lstrip("/")
    transform = identity()
    frame = camera_frame
    seen = set()
    while frame != base_frame:
        if frame in seen or frame not in parents:
            return None
        seen.add(frame)
        parent, parent_from_child = parents[frame]
        transform = compose(parent_from_child, transform)
        frame = parent
    return transform


def read_odometry(bag, topic):
    """[(stamp as rospy.Time, base pose, child_frame_id)] of every odometry message on topic, in bag order."""
    out = []
    for _, message, _ in bag.read_messages(topics=[topic]):
        out.append((message.header.stamp, from_pose_msg(message.pose.pose), message.child_frame_id))
    return out


def to_camera_poses(base_poses, camera_in_base):
    """KITTI poses of the camera relative to its first pose, from base_link poses in odom."""
    base_in_camera = inverse(camera_in_base)
    cameras = [compose(compose(base_in_camera, p), camera_in_base) for p in base_poses]
    first = inverse(cameras[0]) if cameras else identity()
    return [compose(first, c) for c in cameras]


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Writes the odometry recorded in a bag (nav_msgs/Odometry of base_link in odom) as a KITTI "
        "pose file of the left camera (camera i in camera 0; x right, y down, z forward).",
        epilog="Example:\n"
        "  rosbag record -O odom.bag /stereo_odometry/odometry\n"
        "  rosrun msd_vo odometry_to_kitti.py odom.bag estimate.txt --input-bag seq.bag --ground-truth gt.txt\n"
        "  rosrun msd_vo evaluate_odometry gt.txt estimate.txt\n"
        "Exit status: 0 ok, 1 unreadable or inconsistent input, 2 bad arguments.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("recorded", metavar="RECORDED.bag", help="bag with the recorded odometry")
    parser.add_argument("output", metavar="POSES.txt", help="KITTI pose file to write")
    parser.add_argument("--topic", default=DEFAULT_TOPIC, help="odometry topic (default %(default)s)")
    parser.add_argument("--input-bag", metavar="BAG",
                        help="the bag that was played (made by kitti_to_bag): its /tf_static gives the camera "
                        "transform when RECORDED.bag has none, its /ground_truth/pose the ground truth")
    parser.add_argument("--camera-frame", default=DEFAULT_CAMERA_FRAME,
                        help="frame of the left camera in tf_static (default %(default)s)")
    parser.add_argument("--camera-is-base", action="store_true",
                        help="the odometry's base frame is the left camera (bags made with kitti_to_bag "
                        "--camera-is-base): no transform")
    parser.add_argument("--ground-truth", metavar="GT.txt",
                        help="also write the ground truth of --input-bag at the odometry's stamps")
    parser.add_argument("--stamps", metavar="STAMPS.txt", help="also write the odometry stamps [s], one a line")
    parser.add_argument("-q", "--quiet", action="store_true", help="no summary on stderr")
    args = parser.parse_args(argv)
    if args.ground_truth and not args.input_bag:
        parser.error("--ground-truth needs --input-bag")

    try:
        import rosbag
    except ImportError:
        print("error: the rosbag Python module is missing: run with the system python "
              "(PATH=/usr/bin:$PATH) after sourcing the ROS setup", file=sys.stderr)
        return 1

    def open_bag(path):
        try:
            return rosbag.Bag(path)
        except Exception as e:  # rosbag raises several types (ROSBagException, IOError, ...)
            raise RuntimeError("cannot read the bag %s: %s" % (path, e))

    try:
        recorded = open_bag(args.recorded)
        odometry = read_odometry(recorded, args.topic)
        if not odometry:
            raise RuntimeError("%s holds no messages on %s (topics: %s)"
                               % (args.recorded, args.topic, ", ".join(sorted(recorded.get_type_and_topic_info()[1]))))
        input_bag = open_bag(args.input_bag) if args.input_bag else None
        base_frame = odometry[0][2] or "base_link"

        if args.camera_is_base:
            camera_in_base = identity()
            source = "none (--camera-is-base)"
        else:
            camera_in_base = None
            for bag, name in ((recorded, args.recorded), (input_bag, args.input_bag)):
                if bag is not None:
                    camera_in_base = base_from_camera(static_transforms(bag), base_frame, args.camera_frame)
                    if camera_in_base is not None:
                        source = "/tf_static of " + name
                        break
            if camera_in_base is None:
                raise RuntimeError("no static transform %s -> %s in %s: give --input-bag (the played bag), "
                                   "--camera-frame, or --camera-is-base"
                                   % (base_frame, args.camera_frame,
                                      " or ".join(n for n in (args.recorded, args.input_bag) if n)))

        poses = to_camera_poses([p for _, p, _ in odometry], camera_in_base)
        write_atomically(args.output, [format_pose(p) for p in poses])
        if args.stamps:
            write_atomically(args.stamps, ["%d.%09d" % (s.secs, s.nsecs) for s, _, _ in odometry])

        if args.ground_truth:
            truth = {}
            for _, message, _ in input_bag.read_messages(topics=["/ground_truth/pose"]):
                truth[message.header.stamp.to_nsec()] = from_pose_msg(message.pose)
            if not truth:
                raise RuntimeError("%s has no /ground_truth/pose (it needs poses.txt when made with kitti_to_bag)"
                                   % args.input_bag)
            missing = [s for s, _, _ in odometry if s.to_nsec() not in truth]
            if missing:
                raise RuntimeError("%d odometry stamps (first %d.%09d) have no ground truth in %s"
                                   % (len(missing), missing[0].secs, missing[0].nsecs, args.input_bag))
            # The bag's ground truth is base_link in odom (odom = base_link at frame 0), converted back the same way.
            gt = to_camera_poses([truth[s.to_nsec()] for s, _, _ in odometry], camera_in_base)
            write_atomically(args.ground_truth, [format_pose(p) for p in gt])
    except (RuntimeError, ValueError, OSError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 1

    if not args.quiet:
        print("wrote %d poses to %s (camera transform: %s)" % (len(poses), args.output, source), file=sys.stderr)
        if args.ground_truth:
            print("wrote the ground truth at the same %d stamps to %s" % (len(poses), args.ground_truth),
                  file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
