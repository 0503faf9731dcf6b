#!/usr/bin/env python3
"""Determinism of the nodelet through ROS: the same bag twice gives bit-identical odometry.

The .test file loads two instances of the nodelet into one manager (~nodes, e.g.
/stereo_odometry and /stereo_odometry_twin), both on the same input topics. This script
1. makes a synthetic sequence and its bag during the run (make_synthetic_sequence, kitti_to_bag,
   as bag_regression.py does);
2. plays the bag ~plays times with rosbag play --clock; from the second play on the stamps go
   back, so each instance resets (a looping bag) and starts again at the identity;
3. keeps every odometry message of every instance and play as its serialised bytes, keyed by stamp.

Checks: no frame dropped (each instance answers every image of every play: a dropped frame changes
what follows, and the comparison would mean nothing); for every stamp, the odometry of every
instance in every play is the same bytes (pose, covariance, twist, twist covariance, frame ids;
only the header's seq is left out) as that of the first instance in the first play. So two
instances in one process share no state (FLANN's random numbers, OpenCV's RNG, thread pools), and
the reset after time going backwards gives the state of a fresh node.
"""

import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import rosgraph
import rospy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bag_regression import header_stamp, play_command, program, run  # noqa: E402  (the same helpers as the bag tests)

PKG = "msd_vo"


def odometry_pose(data):
    """Position and quaternion (x, y, z, qx, qy, qz, qw) of a serialised nav_msgs/Odometry without its seq."""
    offset = 8  # stamp (the bytes kept start after the seq)
    for _ in range(2):  # header.frame_id, child_frame_id
        (length,) = struct.unpack_from("<I", data, offset)
        offset += 4 + length
    return struct.unpack_from("<7d", data, offset)


class Collector(object):
    """Serialised odometry per (instance, play), keyed by stamp [ns]; images per play."""

    def __init__(self, image_topic, nodes):
        self.lock = threading.Lock()
        self.play = 0
        self.images = {}  # play -> set of stamps
        self.odometry = {}  # (node, play) -> {stamp: bytes without seq}
        self.duplicates = 0
        self.last_message = time.monotonic()
        self.subscribers = [rospy.Subscriber(image_topic, rospy.AnyMsg, self.onImage, queue_size=1000,
                                             buff_size=1 << 26)]
        for node in nodes:
            self.subscribers.append(rospy.Subscriber(node + "/odometry", rospy.AnyMsg, self.onOdometry,
                                                     callback_args=node, queue_size=1000))

    def onImage(self, message):
        with self.lock:
            self.images.setdefault(self.play, set()).add(header_stamp(message))
            self.last_message = time.monotonic()

    def onOdometry(self, message, node):
        with self.lock:
            received = self.odometry.setdefault((node, self.play), {})
            stamp = header_stamp(message)
            if stamp in received:
                self.duplicates += 1
            received[stamp] = bytes(message._buff[4:])
            self.last_message = time.monotonic()

    def close(self):
        for subscriber in self.subscribers:
            subscriber.unregister()


class BagDeterminism(unittest.TestCase):
    collector = None
    nodes = []
    plays = 0
    error = None

    @classmethod
    def setUpClass(cls):
        work = tempfile.mkdtemp(prefix="msd_vo_determinism_")
        try:
            cls.runPlays(work)
        except Exception as e:  # reported by every test, with the reason
            rospy.logerr("bag determinism: %s", e)
            cls.error = str(e)
        finally:
            shutil.rmtree(work, ignore_errors=True)

    @classmethod
    def runPlays(cls, work):
        cls.nodes = rospy.get_param("~nodes", "/stereo_odometry").split()
        cls.plays = int(rospy.get_param("~plays", 2))
        rate = float(rospy.get_param("~rate", 1.0))
        stereo = rospy.get_param("~stereo", "/stereo").rstrip("/")
        startup_timeout = float(rospy.get_param("~startup_timeout", 60.0))

        sequence = os.path.join(work, "sequence")
        run([program("make_synthetic_sequence"), sequence, "--quiet"] + rospy.get_param("~synthetic_args", "").split(),
            "make_synthetic_sequence", 600)
        bag = os.path.join(work, "sequence.bag")
        run([program("kitti_to_bag"), sequence, bag, "--quiet"], "kitti_to_bag", 600)

        # Every instance subscribed to all four inputs.
        master = rosgraph.Master(rospy.get_name())
        inputs = [stereo + "/left/image_rect", stereo + "/right/image_rect",
                  stereo + "/left/camera_info", stereo + "/right/camera_info"]
        deadline = time.monotonic() + startup_timeout

        def subscribed():
            state = dict(master.getSystemState()[1])
            return all(t in state for t in inputs)

        # Nodelets in one manager subscribe under the manager's name: the master cannot tell the
        # instances apart, so wait for each one's outputs (advertised just before it subscribes).
        while not subscribed():
            if time.monotonic() > deadline:
                raise RuntimeError("the odometry did not subscribe to %s within %.0f s" % (inputs, startup_timeout))
            time.sleep(0.2)
        publishers = dict(master.getSystemState()[0])
        while not all(node + "/odometry" in publishers for node in cls.nodes):
            if time.monotonic() > deadline:
                raise RuntimeError("not every instance of %s advertises odometry within %.0f s"
                                   % (cls.nodes, startup_timeout))
            time.sleep(0.2)
            publishers = dict(master.getSystemState()[0])

        cls.collector = Collector(inputs[0], cls.nodes)
        time.sleep(2.0)  # the last instance's subscriptions; ours connect asynchronously
        for play in range(cls.plays):
            with cls.collector.lock:
                cls.collector.play = play
            log = os.path.join(work, "play%d.log" % play)
            with open(log, "w") as out:
                player = subprocess.Popen(play_command(bag, rate, inputs + ["/tf_static"], "bag_determinism_player"),
                                          stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
                try:
                    player.wait(timeout=600)
                except subprocess.TimeoutExpired:
                    os.killpg(player.pid, signal.SIGKILL)
                    raise RuntimeError("rosbag play did not finish within 600 s")
            if player.returncode != 0:
                raise RuntimeError("rosbag play failed (exit %d): %s" % (player.returncode, open(log).read()[-2000:]))
            # The last frames are in flight: wait until every instance answered every image, or 3 s of silence.
            while True:
                with cls.collector.lock:
                    images = len(cls.collector.images.get(play, ()))
                    done = all(len(cls.collector.odometry.get((n, play), {})) >= images for n in cls.nodes)
                    idle = time.monotonic() - cls.collector.last_message
                if (done and images > 0) or idle > 3.0:
                    break
                time.sleep(0.05)
            time.sleep(0.5)
            with cls.collector.lock:
                rospy.loginfo("play %d: %d images, odometry %s", play, len(cls.collector.images.get(play, ())),
                              ", ".join("%s %d" % (n, len(cls.collector.odometry.get((n, play), {})))
                                        for n in cls.nodes))
        cls.collector.close()

    def setUp(self):
        if self.error is not None:
            self.fail(self.error)

    def test_no_frame_dropped(self):
        c = self.collector
        for play in range(self.plays):
            images = c.images.get(play, set())
            self.assertGreater(len(images), 10, "play %d: the bag played %d images" % (play, len(images)))
            for node in self.nodes:
                received = c.odometry.get((node, play), {})
                missing = images - set(received)
                self.assertFalse(missing, "play %d: %s gave no odometry for %d of %d images (dropped frames make "
                                 "the comparison meaningless; play slower with rate:=0.5)"
                                 % (play, node, len(missing), len(images)))
        self.assertEqual(c.duplicates, 0, "odometry published twice for a stamp")

    def test_bit_identical_odometry(self):
        c = self.collector
        reference_key = (self.nodes[0], 0)
        reference = c.odometry.get(reference_key, {})
        self.assertTrue(reference, "no odometry from %s in the first play" % self.nodes[0])
        compared = 0
        for play in range(self.plays):
            for node in self.nodes:
                if (node, play) == reference_key:
                    continue
                other = c.odometry.get((node, play), {})
                different = [s for s in sorted(reference) if s in other and other[s] != reference[s]]
                if different:
                    first = different[0]
                    p0, p1 = odometry_pose(reference[first])[:3], odometry_pose(other[first])[:3]
                    worst = max(max(abs(a - b) for a, b in zip(odometry_pose(reference[s]), odometry_pose(other[s])))
                                for s in different)
                    self.fail("%s in play %d differs from %s in play 1 at %d of %d stamps; first at %.3f s: "
                              "position %s vs %s; largest pose difference %.3g"
                              % (node, play + 1, self.nodes[0], len(different), len(reference), first * 1e-9,
                                 p1, p0, worst))
                compared += sum(1 for s in reference if s in other)
        rospy.loginfo("bit-identical odometry: %d messages compared with %s's first play", compared, self.nodes[0])
        print("bag determinism: %d odometry messages of %d instances x %d plays bit-identical"
              % (compared + len(reference), len(self.nodes), self.plays))

    def test_restarts_at_identity(self):
        """Each play starts at the identity: the reset after the backward time jump worked."""
        c = self.collector
        for play in range(self.plays):
            for node in self.nodes:
                received = c.odometry.get((node, play), {})
                self.assertTrue(received, "no odometry from %s in play %d" % (node, play + 1))
                pose = odometry_pose(received[min(received)])
                for value, identity in zip(pose, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)):
                    self.assertAlmostEqual(value, identity, delta=1e-9,
                                           msg="%s play %d does not start at the identity: %s"
                                           % (node, play + 1, pose))


if __name__ == "__main__":
    import rostest

    rospy.init_node("bag_determinism", anonymous=False)
    rostest.rosrun(PKG, "bag_determinism", BagDeterminism, sys.argv)
