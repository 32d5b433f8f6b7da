#!/usr/bin/env python3
"""rostest of launch/demo_grasp.launch (test/ros/demo_grasp.test): the scripted gripper picks the cloth up by its
corner, carries it and lets it fall back onto the table. Follows the gripper's ~phase and the cloth's ~state:
  * before the grasp the cloth lies on the table (every vertex within 2 cm above its top);
  * while the gripper carries it, the grasped corner is more than half the lift above the table, at the gripper's
    frame, and the cloth's weight hangs on the grasp;
  * after the RELEASE and the gripper's settling time, no grasp is left and the whole cloth lies on the table
    again: every vertex over the table top (inside its 1 m x 1 m), none below it, none more than 25 cm above it
    (the cloth falls in a heap of layers a self-collision thickness apart, up to 19 cm high measured), most of
    it (the median vertex) within 10 cm (3.5 and 6.2 cm measured), and the cloth at rest.
Every ~state is checked finite.
"""
import math
import sys
import threading
import unittest

import rospy
import rostest
import std_msgs.msg
from sbd_cloth.msg import ClothState

PKG = 'sbd_cloth'
TIMEOUT = 60.0  # s of wall time for the whole round (it takes about 12 s)


class DemoGraspTest(unittest.TestCase):
    def setUp(self):
        self.table_top = rospy.get_param('~table_top')
        self.vertex = rospy.get_param('~vertex')
        self.lift = rospy.get_param('~lift')
        self.lock = threading.Lock()
        self.phase = ''
        self.phases = []
        self.latest = None
        self.all_finite = True
        self.carried = []  # (corner z, grasp count, grasp force z) while the phase is "carrying"
        rospy.Subscriber('/demo_gripper/phase', std_msgs.msg.String, self.on_phase)
        rospy.Subscriber('/sbd_cloth/state', ClothState, self.on_state)

    def on_phase(self, message):
        with self.lock:
            self.phase = message.data
            self.phases.append(message.data)

    def on_state(self, state):
        finite = all(math.isfinite(p.x) and math.isfinite(p.y) and math.isfinite(p.z) for p in state.positions)
        with self.lock:
            self.all_finite = self.all_finite and finite
            self.latest = state
            if self.phase == 'carrying':
                force = state.grasp_forces[0].z if state.grasp_forces else 0.0
                self.carried.append((state.positions[self.vertex].z, len(state.grasp_ids), force))

    def wait_for_phase(self, name):
        end = rospy.get_time() + TIMEOUT
        while not rospy.is_shutdown() and rospy.get_time() < end:
            with self.lock:
                if name in self.phases:
                    return self.latest
            rospy.sleep(0.05)
        self.fail('the gripper did not reach phase %r within %g s (phases so far: %s)' %
                  (name, TIMEOUT, self.phases))

    def assert_on_table(self, state, when, pile_height):
        heights = sorted(p.z - self.table_top for p in state.positions)
        self.assertGreater(heights[0], -0.005, '%s: a vertex is %.3f m below the table top' % (when, -heights[0]))
        self.assertLess(heights[-1], pile_height, '%s: a vertex is %.3f m above the table top' % (when, heights[-1]))
        median = heights[len(heights) // 2]
        # A few layers a self-collision thickness (16 mm here) apart: 0.035 m and 0.062 m measured after the
        # release (the heap's shape depends on when the node's ticks sample the gripper's tf); at most about six
        # layers. A cloth still hanging from the gripper at the 0.6 m lift has its median near 0.3 m.
        self.assertLess(median, 0.1, '%s: the median vertex is %.3f m above the table top' % (when, median))
        outside = [p for p in state.positions if abs(p.x) > 0.5 or abs(p.y) > 0.5]
        self.assertEqual(outside, [], '%s: %d vertices are beside the table' % (when, len(outside)))

    def test_pick_carry_release(self):
        before = self.wait_for_phase('approaching')
        self.assert_on_table(before, 'before the grasp', 0.02)
        self.wait_for_phase('released')
        with self.lock:
            # The last states of the phase may already follow the RELEASE (the phase message comes after the
            # service's answer, the states keep coming): only the grasped ones count.
            carried = [c for c in self.carried if c[1] == 1]
            grasp_counts = {c[1] for c in self.carried}
        self.assertGreater(len(carried), 10, 'too few states with the grasp while carrying: %d' % len(carried))
        self.assertTrue(grasp_counts <= {0, 1}, 'grasp counts while carrying: %s' % sorted(grasp_counts))
        highest = max(z for z, _, _ in carried)
        self.assertGreater(highest - self.table_top, 0.5 * self.lift,
                           'the corner rose only %.3f m above the table while carried' % (highest - self.table_top))
        # The cloth hangs on the gripper: it pulls down on it (0.6 m x 0.6 m at 0.1 kg/m^2 weighs 0.35 N, part of
        # it may still rest on the table).
        self.assertLess(carried[-1][2], -0.05, 'the grasp carries no weight: force z %.3f N' % carried[-1][2])
        after = self.wait_for_phase('done')
        self.assertEqual(list(after.grasp_ids), [], 'a grasp is left after the RELEASE')
        # The released cloth heaps on the table; its layers cannot pass through each other and keep the
        # self-collision thickness apart (half the mean edge: 16 mm here), so the heap stands up to about a
        # dozen layers high (0.19 m measured; 0.156 m with self-collision off, which lets layers interpenetrate).
        self.assert_on_table(after, 'after the release', 0.25)
        self.assertLess(after.kinetic_energy, 1e-3, 'the cloth is not at rest: %g J' % after.kinetic_energy)
        with self.lock:
            self.assertTrue(self.all_finite, 'a ~state had a non-finite position')


if __name__ == '__main__':
    rospy.init_node('test_demo_grasp')
    rostest.rosrun(PKG, 'demo_grasp', DemoGraspTest, sys.argv)
