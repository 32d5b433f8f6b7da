#!/usr/bin/env python3
"""rostest of the node's /diagnostics (test/ros/node_diagnostics.test, config/diagnostics.yaml).

  * normal running: "sbd_cloth: simulation", "sbd_cloth: cloth" and "sbd_cloth: grasps" are all OK, with the
    documented keys (achieved rate, tick time, max stretch, degenerate triangles, NaN recoveries, active grasps);
  * a grasp whose tf frame stops being published: "sbd_cloth: grasps" turns WARN, its message naming the grasp and
    the frame, within a few seconds; after the RELEASE it is OK again with 0 active grasps;
  * a provoked level: node sbd_cloth_strict runs the same cloth with diagnostics/max_stretch 1.0001, which the
    hanging cloth exceeds: "sbd_cloth_strict: cloth" is WARN "over-stretched: max stretch ...";
  * the bending rigidity's range: the normal node's cloth gets all of it (fraction 1 at its 10 substeps); the strict
    node, at 1 substep per tick, gets a fraction of it, and its status names the substeps that give all of it.
Every wait is bounded.
"""
import math
import sys
import threading
import unittest

import rospy
import rostest
import tf2_ros
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TransformStamped
from sbd_cloth.msg import ClothCommand
from sbd_cloth.srv import Command

PKG = 'sbd_cloth'
TIMEOUT = 20.0  # s, bound of every wait
LEVELS = {DiagnosticStatus.OK: 'OK', DiagnosticStatus.WARN: 'WARN', DiagnosticStatus.ERROR: 'ERROR',
          DiagnosticStatus.STALE: 'STALE'}


class DiagnosticsTest(unittest.TestCase):
    def setUp(self):
        self.lock = threading.Lock()
        self.statuses = {}  # name -> latest DiagnosticStatus
        self.subscriber = rospy.Subscriber('/diagnostics', DiagnosticArray, self.on_diagnostics)

    def tearDown(self):
        self.subscriber.unregister()

    def on_diagnostics(self, message):
        with self.lock:
            for status in message.status:
                self.statuses[status.name] = status

    def wait_for(self, name, level, text=''):
        """The first status `name` at `level` whose message contains `text`."""
        end = rospy.get_time() + TIMEOUT
        while not rospy.is_shutdown() and rospy.get_time() < end:
            with self.lock:
                status = self.statuses.get(name)
            if status is not None and status.level == level and text in status.message:
                return status
            rospy.sleep(0.1)
        with self.lock:
            status = self.statuses.get(name)
        self.fail('%s not %s with %r within %g s; last: %s' % (
            name, LEVELS[level], text, TIMEOUT,
            'none' if status is None else '%s %r' % (LEVELS.get(status.level, status.level), status.message)))

    @staticmethod
    def values(status):
        return {item.key: item.value for item in status.values}

    def test_1_all_ok_in_normal_running(self):
        simulation = self.wait_for('sbd_cloth: simulation', DiagnosticStatus.OK, 'Hz of 30 Hz')
        self.assertIn('achieved rate (Hz)', self.values(simulation))
        self.assertIn('tick time mean (ms)', self.values(simulation))
        self.assertIn('tick time max (ms)', self.values(simulation))
        cloth = self.wait_for('sbd_cloth: cloth', DiagnosticStatus.OK, 'max stretch')
        for key in ('max stretch', 'degenerate triangles', 'NaN recoveries'):
            self.assertIn(key, self.values(cloth))
        self.assertEqual(self.values(cloth)['NaN recoveries'], '0')
        self.assertEqual(self.values(cloth)['bending rigidity applied (fraction, worst vertex)'], '1')
        self.assertEqual(self.values(cloth)['substeps for the full bending rigidity'], '10')
        grasps = self.wait_for('sbd_cloth: grasps', DiagnosticStatus.OK, '0 active grasp(s)')
        self.assertEqual(self.values(grasps)['active grasps'], '0')

    def test_2_lost_grasp_frame_is_a_warning(self):
        broadcaster = tf2_ros.TransformBroadcaster()
        frame = TransformStamped()
        frame.header.frame_id = 'world'
        frame.child_frame_id = 'diagnostics_gripper'
        frame.transform.translation.x, frame.transform.translation.z = 0.2, 0.8
        frame.transform.rotation.w = 1.0
        command = rospy.ServiceProxy('/sbd_cloth/command', Command)
        command.wait_for_service(TIMEOUT)
        grasp = ClothCommand(action=ClothCommand.GRASP, vertices=[40], grasp_id='probe',
                             follow_frame='diagnostics_gripper')
        end = rospy.get_time() + TIMEOUT
        accepted = None
        while accepted is None and rospy.get_time() < end:  # until tf knows the new frame
            frame.header.stamp = rospy.Time.now()
            broadcaster.sendTransform(frame)
            rospy.sleep(0.05)
            response = command(grasp)
            accepted = response if response.success else None
        self.assertIsNotNone(accepted, 'GRASP not accepted within %g s' % TIMEOUT)
        end = rospy.get_time() + 3.0
        while rospy.get_time() < end:  # the frame is alive: OK with 1 grasp
            frame.header.stamp = rospy.Time.now()
            broadcaster.sendTransform(frame)
            rospy.sleep(0.05)
        ok = self.wait_for('sbd_cloth: grasps', DiagnosticStatus.OK, '1 active grasp(s)')
        self.assertEqual(self.values(ok)['active grasps'], '1')
        # Stop broadcasting: after grasp_frame_timeout (0.3 s) the frame is lost.
        warn = self.wait_for('sbd_cloth: grasps', DiagnosticStatus.WARN,
                             "grasp frame lost: 'probe' (frame 'diagnostics_gripper')")
        self.assertIn('LOST', self.values(warn)["grasp 'probe'"])
        released = command(ClothCommand(action=ClothCommand.RELEASE, grasp_id='probe'))
        self.assertTrue(released.success, released.message)
        self.wait_for('sbd_cloth: grasps', DiagnosticStatus.OK, '0 active grasp(s)')

    def test_3_stretch_above_the_threshold_is_a_warning(self):
        cloth = self.wait_for('sbd_cloth_strict: cloth', DiagnosticStatus.WARN, 'over-stretched: max stretch')
        self.assertEqual(self.values(cloth)['max stretch WARN above'], '1.0001')
        self.assertGreater(float(self.values(cloth)['max stretch']), 1.0001)

    def test_4_too_few_substeps_give_a_fraction_of_the_rigidity(self):
        cloth = self.wait_for('sbd_cloth_strict: cloth', DiagnosticStatus.WARN, 'over-stretched')
        fraction = float(self.values(cloth)['bending rigidity applied (fraction, worst vertex)'])
        substeps = int(self.values(cloth)['substeps for the full bending rigidity'])
        self.assertGreater(fraction, 0.0)
        self.assertLess(fraction, 1.0)
        # The ratio grows as 1 / substeps^2: the named count is the fewest with a ratio <= 1.
        self.assertEqual(substeps, math.ceil(math.sqrt(1.0 / fraction) - 1e-9))


if __name__ == '__main__':
    rospy.init_node('test_diagnostics')
    rostest.rosrun(PKG, 'node_diagnostics', DiagnosticsTest, sys.argv)
