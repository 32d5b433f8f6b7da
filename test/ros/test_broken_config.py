#!/usr/bin/env python3
"""rostest (test/ros/broken_mesh.test): sbd_cloth_node must refuse a broken configuration cleanly.

For each namespace prepared by the .test file the node binary runs as a subprocess (__name:=<namespace>, so
the parameters are its private ones). Expected: exit code 1 within a bounded time, the exact error text in its
output, and no message on /<namespace>/markers (the subscriber exists before the node starts).
"""
import os
import signal
import subprocess
import time
import unittest

import roslib.packages
import rospy
import rostest
from visualization_msgs.msg import MarkerArray

PKG = 'sbd_cloth'
# Bounded waits, s: the node only connects to the master and reads a few parameters before it gives up.
EXIT_TIMEOUT = 20.0
# After the node exited, how long to keep listening for a message that might still be in flight.
LATE_MESSAGE_WAIT = 0.5


def node_binary():
    matches = roslib.packages.find_node(PKG, 'sbd_cloth_node')
    if not matches:
        raise RuntimeError('sbd_cloth_node not found (is the workspace built and sourced?)')
    return matches[0]


class BrokenConfigTest(unittest.TestCase):

    def run_refused(self, name, expected_error, max_seconds=EXIT_TIMEOUT):
        """Runs the node as `name`; asserts exit code 1 within `max_seconds`, `expected_error` in its output and
        no markers."""
        received = []
        subscriber = rospy.Subscriber('/%s/markers' % name, MarkerArray, received.append)
        try:
            process = subprocess.Popen([node_binary(), '__name:=' + name], stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, env=os.environ.copy())
            started = time.monotonic()
            try:
                output, _ = process.communicate(timeout=EXIT_TIMEOUT)
                elapsed = time.monotonic() - started
            except subprocess.TimeoutExpired:
                process.send_signal(signal.SIGINT)  # roscpp: SIGINT, so that the output is flushed
                output, _ = process.communicate(timeout=5.0)
                self.fail('%s did not exit within %.0f s with a broken config; output:\n%s'
                          % (name, EXIT_TIMEOUT, output.decode(errors='replace')))
            time.sleep(LATE_MESSAGE_WAIT)
        finally:
            subscriber.unregister()
        text = output.decode(errors='replace')
        self.assertEqual(process.returncode, 1, 'exit code %d, output:\n%s' % (process.returncode, text))
        self.assertIn(expected_error, text)
        self.assertEqual(received, [], '%s published markers with a broken config' % name)
        self.assertLess(elapsed, max_seconds, '%s took %.1f s to refuse its config' % (name, elapsed))

    def test_triangle_index_out_of_range(self):
        self.run_refused('broken_cloth', '/broken_cloth/mesh/triangles: triangle 1 has vertex index 7, '
                                         'but there are only 4 vertices')

    def test_unknown_mesh_type(self):
        self.run_refused('broken_type', "/broken_type/mesh/type: expected one of 'grid', 'obj', 'inline', "
                                        "got the string 'cylinder'")

    def test_size_with_three_elements(self):
        self.run_refused('broken_size', '/broken_size/mesh/size: expected a list of 2 numbers '
                                        '[width, height] in m, got a list of 3 elements [1, 1, 1]')

    def test_non_number_in_list(self):
        self.run_refused('broken_origin', '/broken_origin/mesh/origin: expected a list of 3 numbers '
                                          "[x, y, z] in m (position of vertex 0), but element 1 is the "
                                          "string 'up'")

    def test_obj_without_file(self):
        self.run_refused('broken_obj', "/broken_obj/mesh/file: required when mesh/type is 'obj'")

    def test_unknown_package(self):
        self.run_refused('broken_package', "/broken_package/mesh/file: package 'no_such_package_xyz' "
                                           "(in 'package://no_such_package_xyz/cloth.obj') was not found")

    def test_negative_rate(self):
        self.run_refused('broken_rate', '/broken_rate/rate: expected a finite number > 0 (Hz), got -5')

    def test_zero_substeps(self):
        self.run_refused('broken_substeps', '/broken_substeps/solver/substeps: expected >= 1, got 0')

    def test_negative_threads(self):
        self.run_refused('broken_threads', '/broken_threads/solver/threads: expected >= 0 (0 = all cores), got -1')

    def test_stretch_limit_of_one(self):
        # A limit of 1 would forbid any stretch at all: > 1, or 0 to switch it off.
        self.run_refused('broken_stretch_limit', '/broken_stretch_limit/solver/stretch_limit: expected > 1 (times '
                                                 'the rest length) or 0 (off), got 1')

    def test_fractional_threads(self):
        self.run_refused('broken_threads_fraction',
                         '/broken_threads_fraction/solver/threads: expected an integer (solver threads, >= 0; 0 = '
                         'all cores), got the number 1.5')

    def test_unknown_bending_model(self):
        self.run_refused('broken_model', "/broken_model/bending/model: expected one of 'none', 'crossover', "
                                         "'dihedral', 'isometric', 'adaptive', 'lod', got the string 'springy'")

    def test_negative_compliance(self):
        self.run_refused('broken_compliance',
                         '/broken_compliance/material/stretch_compliance: expected >= 0 m/N, got -1')

    def test_negative_bending_rigidity(self):
        self.run_refused('broken_rigidity',
                         '/broken_rigidity/material/bending_rigidity: expected >= 0 N m, got -1e-05')

    def test_unknown_material_preset(self):
        self.run_refused('broken_preset', "/broken_preset/material/preset: expected one of cotton_shirting, denim, "
                                          "knit_jersey, silk, polyester, wool_suiting, terry_towel, got the string "
                                          "'tinfoil'")

    def test_damping_not_a_number(self):
        self.run_refused('broken_damping',
                         "/broken_damping/damping/strain: expected a number (>= 0, in s), got the string 'soft'")

    def test_tight_level_below_loose_level(self):
        self.run_refused('broken_tight_level', '/broken_tight_level/bending/tight_level: expected greater than '
                                               'bending/loose_level (3), got 2')

    def test_negative_sphere_radius(self):
        self.run_refused('broken_obstacle',
                         '/broken_obstacle/obstacles[1]/radius: expected a finite number > 0 m, got -0.1')

    def test_unknown_obstacle_type(self):
        self.run_refused('broken_obstacle_type', "/broken_obstacle_type/obstacles[0]/type: expected one of "
                                                 "'plane', 'sphere', 'box', 'capsule', 'mesh', got the string 'cone'")

    def test_pin_out_of_range(self):
        self.run_refused('broken_pins', '/broken_pins/pins: expected vertex indices in 0..399, but element 1 is '
                                        '700 (the cloth has 400 vertices)')

    def test_zero_publish_rate(self):
        self.run_refused('broken_publish_rate',
                         '/broken_publish_rate/publish_rate: expected a finite number > 0 (Hz), got 0')

    def test_marker_edges_neither_bool_nor_auto(self):
        self.run_refused('broken_marker_edges', "/broken_marker_edges/markers/edges: expected true, false or "
                                                "'auto' (the wireframe of ~markers), got the string 'sometimes'")

    def test_zero_rate(self):
        self.run_refused('broken_rate_zero', '/broken_rate_zero/rate: expected a finite number > 0 (Hz), got 0')

    def test_a_million_vertices_are_refused_quickly(self):
        # Refused before the grid is built: a 10^6-vertex lod cloth took about 100 s and 6.9 GB to start here.
        self.run_refused('broken_max_vertices',
                         '/broken_max_vertices/mesh/max_vertices: expected a mesh of at most 250000 vertices, got '
                         '1002001 (grid 1001 x 1001); raise mesh/max_vertices to simulate it', max_seconds=5.0)

    def test_max_vertices_below_one(self):
        self.run_refused('broken_max_vertices_zero', '/broken_max_vertices_zero/mesh/max_vertices: expected an '
                                                     'integer >= 1 (the largest vertex count), got 0')

    def test_obstacle_frame_syntax(self):
        self.run_refused('broken_obstacle_frame', "/broken_obstacle_frame/obstacles[0]/frame: expected a tf frame name "
                                                  "(tf2 frame names do not start with '/'), got '/gripper finger'")

    def test_missing_mesh_obstacle_file(self):
        self.run_refused('broken_obstacle_mesh', '/broken_obstacle_mesh/obstacles[1]/file: ')
        self.run_refused('broken_obstacle_mesh', 'test/ros/data/no_such_table.stl: cannot read this mesh file')

    def test_unknown_robot_link(self):
        self.run_refused('broken_robot_link', "/broken_robot_link/robot/links: element 1 'thumb' is not a link of "
                                              "robot 'two_finger_gripper' (links with collision geometry: "
                                              "finger_left, finger_right)")

    def test_invalid_urdf(self):
        self.run_refused('broken_robot_urdf', "/broken_robot_urdf/robot/description: the parameter it names, "
                                              "'/broken_robot_urdf/gripper_description', is not a valid URDF")

    def test_missing_urdf(self):
        self.run_refused('broken_robot_missing', "/broken_robot_missing/robot/description: the parameter it names, "
                                                 "'/no_such_robot_description', is not set")


    def test_unknown_solver_key_names_the_nearest_valid_key(self):
        self.run_refused('broken_unknown_key', '/broken_unknown_key/solver/substep: unknown parameter (nearest valid '
                                               'key: /broken_unknown_key/solver/substeps)')

    def test_unknown_top_level_key(self):
        self.run_refused('broken_unknown_top_key', '/broken_unknown_top_key/rat: unknown parameter (nearest valid '
                                                   'key: /broken_unknown_top_key/rate)')

    def test_mesh_key_the_type_does_not_read(self):
        self.run_refused('broken_mesh_key', "/broken_mesh_key/mesh/resolutoin: not read with mesh/type 'grid' (it "
                                            "reads 'size', 'resolution', 'origin', 'plane', 'type', 'max_vertices'; "
                                            "nearest valid key: /broken_mesh_key/mesh/resolution)")

    def test_leftover_dynamic_reconfigure_values_are_accepted(self):
        received = []
        subscriber = rospy.Subscriber('/leftover_reconfigure/markers', MarkerArray, received.append)
        process = subprocess.Popen([node_binary(), '__name:=leftover_reconfigure'], stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, env=os.environ.copy())
        try:
            end = time.monotonic() + EXIT_TIMEOUT
            while not received and process.poll() is None and time.monotonic() < end:
                time.sleep(0.1)
        finally:
            subscriber.unregister()
            running = process.poll() is None
            if running:
                process.send_signal(signal.SIGINT)
            output, _ = process.communicate(timeout=10.0)
        self.assertTrue(running, 'the node exited with code %s:\n%s' % (process.returncode,
                                                                       output.decode(errors='replace')))
        self.assertTrue(received, 'no markers from a node with leftover dynamic_reconfigure values')

    def test_self_collision_enabled_not_a_bool(self):
        self.run_refused('broken_self_collision_enabled', '/broken_self_collision_enabled/self_collision/enabled: '
                                                          "expected true or false (self-collision on or off), got "
                                                          "the string 'yes'")

    def test_implicit_rigidity_not_a_bool(self):
        self.run_refused('broken_implicit_rigidity', '/broken_implicit_rigidity/solver/implicit_rigidity: expected '
                                                     "true or false (the bending rigidity solved implicitly beyond "
                                                     "the explicit step's range), got the integer 1")

    def test_self_collision_negative_thickness(self):
        self.run_refused('broken_self_collision_thickness', '/broken_self_collision_thickness/self_collision/'
                                                            'thickness: expected >= 0 m (0 = automatic), got -0.01')

    def test_self_collision_friction_not_a_number(self):
        self.run_refused('broken_self_collision_friction', '/broken_self_collision_friction/self_collision/'
                                                           'friction: expected a number (>= 0, Coulomb '
                                                           "coefficient), got the string 'high'")


if __name__ == '__main__':
    rospy.init_node('test_broken_config')
    rostest.rosrun(PKG, 'broken_config', BrokenConfigTest)
