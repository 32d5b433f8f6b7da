#!/usr/bin/env python3
"""rostests of self-collision (issue 13), judged from the positions and triangles in ~state alone.

Suite `fold` (self_collision_fold.test, config/self_collision_fold.yaml: a 25 x 25 cloth of 1 m lying on a table
plane at z = 0): a GRASP of the edge x = 0 follows a tf frame that this test moves along a half circle over the
middle line to just short of the opposite edge (0.5 m/s of simulated time), RELEASE, 1.5 s to settle. Then: no vertex of the moved
half lies below the lower half, the layers are at least half the thickness apart, no pair of triangles without
a common vertex intersects, and self_contacts in ~state was > 0 while the layers touched.
Suite `fold_disabled` (self_collision_disabled.test, the same with self_collision/enabled false): the moved half
passes through (layers closer than half the thickness, intersecting triangles): the fold test can fail.
Suite `crumple` (self_collision_crumple.test): a 25 x 25 cloth of 1 m (50 x 50 was too slow for the suite, see
config/self_collision_crumple.yaml) dropped from 0.5 m onto a sphere and the floor, then a grasp on a corner pulled up through the heap to 0.8 m: no intersecting pair at the end.
The intersection test is this file's own (numpy; segment-triangle crossings, which decide intersection for
triangles that are not coplanar), independent of the core's Moeller counter.
"""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from sbd_cloth.msg import ClothCommand

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_extreme import TIMEOUT, NodeFixture  # noqa: E402  (the node fixture with tf frames, bounded waits)

PKG = 'sbd_cloth'
NODE = '/sbd_cloth'
# m/s of simulated time of the grasp frame (the core test and the experiment fold at 2 m/s, with the path given
# exactly at every step). Here the path reaches the node through tf from this test's thread, which a loaded
# machine stalls: at 1 m/s the hand then jumped by centimetres, yanked the cloth, and the lower half slid along
# the table by up to 0.31 m until the moved half landed beside it (4 runs of 6 under load 4); at 0.5 m/s it
# slid 0.04-0.08 m and the fold held (3 of 3).
FOLD_SPEED = 0.5
# Bounded waits are this many times the extreme tests' bounds.
WAIT_SCALE = 4.0


def positions_of(state):
    return np.array([[p.x, p.y, p.z] for p in state.positions])


def triangles_of(state):
    return np.array(state.triangles, dtype=np.int64).reshape(-1, 3)


def intersecting_pairs(x, tris):
    """Pairs (i, j) of triangles without a common vertex whose surfaces cross: some edge of one passes through
    the other (Moeller-Trumbore segment test, both orders)."""
    corners = x[tris]                       # (T, 3, 3)
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    pairs = []
    for start in range(0, len(tris), 512):  # box overlap, in row blocks
        block = slice(start, min(start + 512, len(tris)))
        overlap = np.all(lo[block, None, :] <= hi[None, :, :], axis=2) & np.all(lo[None, :, :] <= hi[block, None, :],
                                                                                  axis=2)
        i, j = np.nonzero(overlap)
        i = i + start
        keep = i < j
        pairs.append(np.stack([i[keep], j[keep]], axis=1))
    pairs = np.concatenate(pairs)
    shared = (tris[pairs[:, 0], :, None] == tris[pairs[:, 1], None, :]).any(axis=(1, 2))
    pairs = pairs[~shared]
    if len(pairs) == 0:
        return pairs

    def edges_cross(a, b):
        # Each of a's three edges against triangle b (arrays over the candidate pairs).
        hit = np.zeros(len(a), dtype=bool)
        v0, v1, v2 = b[:, 0], b[:, 1], b[:, 2]
        e1, e2 = v1 - v0, v2 - v0
        for k in range(3):
            p, q = a[:, k], a[:, (k + 1) % 3]
            d = q - p
            h = np.cross(d, e2)
            det = np.einsum('ij,ij->i', e1, h)
            ok = np.abs(det) > 1e-15
            inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
            s = p - v0
            u = inv * np.einsum('ij,ij->i', s, h)
            qv = np.cross(s, e1)
            v = inv * np.einsum('ij,ij->i', d, qv)
            t = inv * np.einsum('ij,ij->i', e2, qv)
            hit |= ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)
        return hit

    a, b = corners[pairs[:, 0]], corners[pairs[:, 1]]
    return pairs[edges_cross(a, b) | edges_cross(b, a)]


def mean_edge_length(x, tris):
    edges = set()
    for t in tris:
        for k in range(3):
            a, b = int(t[k]), int(t[(k + 1) % 3])
            edges.add((min(a, b), max(a, b)))
    return float(np.mean([np.linalg.norm(x[a] - x[b]) for a, b in edges]))


class SelfCollisionTest(NodeFixture):

    def thickness(self, rest, tris):
        value = float(rospy.get_param(NODE + '/self_collision/thickness', 0.0))
        return value if value > 0.0 else 0.5 * mean_edge_length(rest, tris)

    def move_frame(self, name, path, speed):
        """Moves frame `name` along the polyline `path` (points) at `speed` m/s of simulated time: its position
        follows the node's sim_time in ~state, so a node that falls behind real time (a loaded machine) still
        sees the frame move at `speed` per simulated second instead of jumping."""
        path = np.array(path, dtype=float)
        along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        start = self.latest().sim_time
        deadline = time.monotonic() + WAIT_SCALE * (TIMEOUT + along[-1] / speed)
        while not rospy.is_shutdown():
            travelled = min(along[-1], speed * (self.latest().sim_time - start))
            k = min(int(np.searchsorted(along, travelled, side='right')) - 1, len(path) - 2)
            f = (travelled - along[k]) / max(along[k + 1] - along[k], 1e-12)
            self.frames.set(name, tuple(path[k] + min(1.0, f) * (path[k + 1] - path[k])))
            if travelled >= along[-1]:
                return
            self.assertLess(time.monotonic(), deadline, 'the node did not simulate the frame\'s path in time')
            time.sleep(0.005)

    def wait_ticks(self, ticks):
        """Waits (bounded, WAIT_SCALE times the fixture's bound: self-collision ticks of a crumpled cloth are
        slow on a loaded machine) until `ticks` more ~state messages arrived."""
        target = self.count() + ticks
        self.wait_for(lambda: self.count() >= target, '%d ticks' % ticks,
                      timeout=WAIT_SCALE * (TIMEOUT + ticks / self.rate))

    def fold(self):
        """The fold; returns (final state, rest positions, triangles, grid size n, states during the run)."""
        n = int(rospy.get_param(NODE + '/mesh/resolution')[0])
        size = float(rospy.get_param(NODE + '/mesh/size')[0])
        first = self.latest()
        rest, tris = positions_of(first), triangles_of(first)
        t = self.thickness(rest, tris)
        spacing = size / (n - 1)
        edge = [j * n for j in range(n)]
        z0 = rest[0, 2]
        self.frames.set('hand', (0.0, 0.0, z0))
        self.grasp(edge, 'fold', 'hand')
        since = self.count()
        # Half circle about x = size / 2 - spacing (radius the same): from the edge at x = 0 to x = size - 2
        # spacings, rising by two thicknesses on the way, so that it lands just above the lower half.
        radius = 0.5 * size - spacing
        path = []
        for k in range(61):
            angle = math.pi * (1.0 - k / 60.0)
            path.append((radius + radius * math.cos(angle), 0.0, z0 + radius * math.sin(angle) + 2.0 * t * k / 60.0))
        self.move_frame('hand', path, FOLD_SPEED)
        self.wait_ticks(int(0.2 * self.rate))
        answer = self.command(ClothCommand(action=ClothCommand.RELEASE, grasp_id='fold'))
        self.assertTrue(answer.success, answer.message)
        self.wait_ticks(int(1.5 * self.rate))
        with self.lock:
            states = self.states[since:]
        return self.latest(), rest, tris, n, size, t, states

    def layer_gaps(self, x, tris, n):
        """Heights of the moved half's vertices (grid column < n / 2) over the lower layer: the lower half's
        triangles that lie flat (normal within 18 degrees of vertical), at the vertex's xy. Only vertices over
        such a triangle count. Measured on the current positions, so a cloth dragged along the table is judged
        where it lies."""
        column = tris % n
        lower = tris[(column >= n // 2).all(axis=1)]
        a, b, c = x[lower[:, 0]], x[lower[:, 1]], x[lower[:, 2]]
        normal = np.cross(b - a, c - a)
        flat = np.abs(normal[:, 2]) > 0.95 * np.linalg.norm(normal, axis=1)
        a, b, c = a[flat], b[flat], c[flat]
        moved = x[np.arange(len(x)) % n < n // 2]
        gaps = []
        for p in moved:
            # Barycentric coordinates of p's xy in every flat lower triangle.
            d = (b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1])
            u = ((b[:, 1] - c[:, 1]) * (p[0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (p[1] - c[:, 1])) / d
            v = ((c[:, 1] - a[:, 1]) * (p[0] - c[:, 0]) + (a[:, 0] - c[:, 0]) * (p[1] - c[:, 1])) / d
            w = 1.0 - u - v
            inside = (u >= 0) & (v >= 0) & (w >= 0)
            if inside.any():
                z = u[inside] * a[inside, 2] + v[inside] * b[inside, 2] + w[inside] * c[inside, 2]
                gaps.append(p[2] - z.max())
        return np.array(gaps)

    def over_lower_half(self, x, n):
        """Moved-half vertices (grid column < n / 2) whose xy lies within the box of the lower half's current xy."""
        column = np.arange(len(x)) % n
        lower, moved = x[column >= n // 2], x[column < n // 2]
        lo, hi = lower[:, :2].min(axis=0), lower[:, :2].max(axis=0)
        return int(np.all((moved[:, :2] >= lo) & (moved[:, :2] <= hi), axis=1).sum())

    def report(self, text):
        print('[self_collision] %s: %s' % (self.id().split('.')[-1], text), flush=True)


class FoldTest(SelfCollisionTest):

    def test_fold_in_half(self):
        end, rest, tris, n, size, t, states = self.fold()
        x = positions_of(end)
        gaps = self.layer_gaps(x, tris, n)
        over = self.over_lower_half(x, n)
        pairs = intersecting_pairs(x, tris)
        contacts = max(s.self_contacts for s in states)
        self.report('thickness %.4f m; %d moved vertices within the lower half\'s footprint, %d over its flat '
                    'part, min gap %.4f m, %d below; '
                    '%d intersecting pairs; max self_contacts %d, at the end %d; lower half moved by %.3f m in x'
                    % (t, over, len(gaps), gaps.min() if len(gaps) else float('nan'), int((gaps < 0).sum()), len(pairs),
                       contacts, end.self_contacts,
                       float(np.mean((x - rest)[np.arange(len(x)) % n >= n // 2, 0]))))
        # The fold happened: at least a fifth of the moved half lies within the lower half's footprint (the box
        # of its current xy: the lifting drags it along the table by 0.1-0.2 m, and wrinkles it). The gaps are
        # measured where the lower half lies flat under a moved vertex; how many such vertices there are depends
        # on the wrinkles (24 to 95 in runs under load), so only a grid row of them is required. Without
        # self-collision (FoldDisabledTest) the moved half lies in or under the lower one instead.
        self.assertGreater(over, n * n // 10, 'the moved half did not come over the lower half')
        self.assertGreaterEqual(len(gaps), n, 'too few moved vertices over a flat part of the lower half')
        self.assertEqual(int((gaps < 0).sum()), 0, 'moved vertices below the lower half')
        self.assertGreaterEqual(gaps.min(), 0.5 * t, 'layers closer than half the thickness')
        self.assertEqual(len(pairs), 0, 'intersecting triangle pairs: %s' % pairs[:5].tolist())
        self.assertGreater(contacts, 0, 'self_contacts never > 0 in ~state')


class FoldDisabledTest(SelfCollisionTest):

    def test_fold_passes_through_without_self_collision(self):
        end, rest, tris, n, size, t, states = self.fold()
        x = positions_of(end)
        gaps = self.layer_gaps(x, tris, n)
        pairs = intersecting_pairs(x, tris)
        self.report('thickness %.4f m; %d moved vertices over the lower half, min gap %s m, %d below; '
                    '%d intersecting pairs; max self_contacts %d'
                    % (t, len(gaps), '%.4f' % gaps.min() if len(gaps) else '-', int((gaps < 0).sum()),
                       len(pairs), max(s.self_contacts for s in states)))
        # What the fold test requires fails here: the moved half sinks into the lower half, down to the table
        # beside it. It shows as moved vertices below the lower layer, as crossing triangles, or both (where
        # both halves lie in one plane their overlap is not a crossing of edges; where the lower half is
        # crumpled by the sinking half, no flat lower triangle may remain to measure a gap over).
        below = int((gaps < 0).sum())
        self.assertGreater(below + len(pairs), 0, 'no sign of the pass-through without self-collision')
        fold_holds = (self.over_lower_half(x, n) > n * n // 10 and len(gaps) >= n and below == 0 and
                      gaps.min() >= 0.5 * t and len(pairs) == 0)
        self.assertFalse(fold_holds, 'the fold test would pass without self-collision')
        self.assertEqual(max(s.self_contacts for s in states), 0)


class CrumpleTest(SelfCollisionTest):

    def test_crumple_and_pull_through(self):
        self.wait_ticks(int(1.5 * self.rate))  # the drop onto the sphere and the floor
        heap = self.latest()
        x = positions_of(heap)
        corner = x[0]
        self.frames.set('hand', tuple(corner))
        self.grasp([0], 'pull', 'hand')
        self.move_frame('hand', [tuple(corner), (0.1, 0.05, 0.8)], 1.0)
        self.wait_ticks(int(0.3 * self.rate))
        end = self.latest()
        x = positions_of(end)
        pairs = intersecting_pairs(x, triangles_of(end))
        self.report('corner pulled from (%.3f, %.3f, %.3f) to %s; %d intersecting pairs; self_contacts %d; '
                    'heap intersecting pairs %d' % (corner[0], corner[1], corner[2], np.round(x[0], 3).tolist(),
                                                    len(pairs), end.self_contacts,
                                                    len(intersecting_pairs(positions_of(heap),
                                                                           triangles_of(heap)))))
        self.assertLess(np.linalg.norm(x[0] - (0.1, 0.05, 0.8)), 0.01)
        self.assertEqual(len(pairs), 0, 'intersecting triangle pairs: %s' % pairs[:5].tolist())


if __name__ == '__main__':
    rospy.init_node('test_self_collision')
    suite = rospy.get_param('~suite')
    cases = {'fold': FoldTest, 'fold_disabled': FoldDisabledTest, 'crumple': CrumpleTest}
    rostest.rosrun(PKG, 'self_collision_' + suite, cases[suite])
