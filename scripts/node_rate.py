#!/usr/bin/env python3
"""The node's real-time factor on an N x N curtain, with rviz-like marker and state subscribers.

    scripts/node_rate.py [--n 100] [--rate 60] [--publish-rate 30] [--threads 1] [--seconds 30] [--warmup 10]
                         [--no-markers] [--self-collision on|off] [--hang corners|corner]

Starts its own roscore on a free port, loads config/default.yaml into the node's namespace with the curtain
resized to N x N (pinned at its two top corners, or with --hang corner at its first one only: a cloth picked up
by a corner, which swings and curls against itself), runs sbd_cloth_node, subscribes to ~state and (unless
--no-markers) ~markers as raw bytes (every message is serialised and sent as to rviz; only the two numbers it
reports are read), and after the warm-up prints the medians of the node's own `real_time_factor` and
`achieved_rate`, the marker rate received, the size of one serialised marker message, and the CPU time the node's
threads and this subscriber took per second (from /proc). Needs the workspace built and sourced (scripts/env.sh,
sbd_cloth_source_devel). A measurement tool, not a test: its numbers depend on the machine.
"""
import argparse
import os
import socket
import statistics
import struct
import subprocess
import sys
import time

import rospy
import yaml
from sbd_cloth.msg import ClothState

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_port():
    with socket.socket() as s:
        s.bind(('', 0))
        return s.getsockname()[1]


def node_executable():
    """sbd_cloth_node of the first workspace on CMAKE_PREFIX_PATH (the sourced devel or install space)."""
    for prefix in os.environ.get('CMAKE_PREFIX_PATH', '').split(':'):
        path = os.path.join(prefix, 'lib', 'sbd_cloth', 'sbd_cloth_node')
        if prefix and os.access(path, os.X_OK):
            return path
    sys.exit('node_rate.py: no sbd_cloth_node on CMAKE_PREFIX_PATH: source the workspace first')


def thread_cpu_seconds(pid):
    """{thread id: user + system CPU seconds} of a process's threads, from /proc (Linux)."""
    ticks = os.sysconf('SC_CLK_TCK')
    result = {}
    for tid in os.listdir('/proc/%d/task' % pid):
        try:
            with open('/proc/%d/task/%s/stat' % (pid, tid)) as f:
                fields = f.read().rsplit(')', 1)[1].split()  # after "pid (comm)": field 3 onwards
        except OSError:
            continue  # the thread ended
        result[tid] = (int(fields[11]) + int(fields[12])) / ticks  # utime, stime
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--n', type=int, default=100)
    parser.add_argument('--rate', type=float, default=60.0)
    parser.add_argument('--publish-rate', type=float, default=30.0)
    parser.add_argument('--threads', type=int, default=1)
    parser.add_argument('--seconds', type=float, default=30.0)
    parser.add_argument('--warmup', type=float, default=10.0)
    parser.add_argument('--no-markers', action='store_true')
    parser.add_argument('--self-collision', choices=['on', 'off'], default=None,
                        help='override self_collision/enabled (default: the config\'s)')
    parser.add_argument('--hang', choices=['corners', 'corner'], default='corners',
                        help='pin both top corners (default) or the first one only')
    args = parser.parse_args()
    if args.n < 2 or args.threads < 0 or args.seconds <= 0 or args.warmup < 0:
        parser.error('--n >= 2, --threads >= 0, --seconds > 0 and --warmup >= 0')

    with open(os.path.join(REPO, 'config', 'default.yaml')) as f:
        config = yaml.safe_load(f)
    config['rate'] = args.rate
    config['publish_rate'] = args.publish_rate
    config['mesh']['resolution'] = [args.n, args.n]
    config['pins'] = [0, args.n - 1] if args.hang == 'corners' else [0]
    config['solver']['threads'] = args.threads
    if args.self_collision is not None:
        config['self_collision']['enabled'] = args.self_collision == 'on'

    env = dict(os.environ, ROS_MASTER_URI='http://localhost:%d' % free_port())
    processes = []
    try:
        port = int(env['ROS_MASTER_URI'].rsplit(':', 1)[1])
        processes.append(subprocess.Popen(['roscore', '-p', str(port)], env=env, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        os.environ.update(env)
        deadline = time.monotonic() + 30.0
        while subprocess.call(['rosparam', 'list'], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL) != 0:
            if time.monotonic() > deadline:
                sys.exit('node_rate.py: roscore did not start within 30 s')
            time.sleep(0.5)
        loader = subprocess.run(['rosparam', 'load', '-', '/sbd_cloth'], env=env, input=yaml.safe_dump(config),
                                text=True)
        if loader.returncode != 0:
            sys.exit('node_rate.py: rosparam load failed')
        node = subprocess.Popen([node_executable(), '__name:=sbd_cloth'], env=env,
                                stdout=subprocess.DEVNULL if not os.environ.get('NODE_RATE_VERBOSE') else None)
        processes.append(node)

        rospy.init_node('node_rate', anonymous=True, disable_signals=True)
        states, marker_times, marker_bytes = [], [], [0]
        start = [None]

        def on_state(msg):
            # Raw bytes too: the message ends with float64 achieved_rate and float64 real_time_factor
            # (msg/ClothState.msg), so the 10,000 positions of a 100 x 100 cloth are never turned into Python
            # objects, 60 times a second, on the core the node's marker thread needs.
            if start[0] is not None and time.monotonic() >= start[0]:
                achieved_rate, real_time_factor = struct.unpack('<dd', msg._buff[-16:])
                states.append((real_time_factor, achieved_rate))

        def on_markers(msg):
            marker_bytes[0] = len(msg._buff)  # the serialised MarkerArray as it came over TCPROS
            if start[0] is not None and time.monotonic() >= start[0]:
                marker_times.append(time.monotonic())

        rospy.Subscriber('/sbd_cloth/state', rospy.AnyMsg, on_state, queue_size=10)
        if not args.no_markers:
            # Raw bytes: the node serialises and sends every marker message as it would to rviz, but Python's
            # deserialisation of ~60,000 points (far slower than rviz's C++) does not take the CPU from the node.
            # buff_size is rospy's size of each socket read: 2 ** 26 made CPython map a fresh 64 MB buffer for
            # every read, so every byte received page-faulted; that took this subscriber half a core and let it
            # take only ~8 of the 30 messages a second. 1 MB reads reuse the heap.
            rospy.Subscriber('/sbd_cloth/markers', rospy.AnyMsg, on_markers, queue_size=1, buff_size=2 ** 20)
        rospy.wait_for_message('/sbd_cloth/state', ClothState, timeout=120.0)
        start[0] = time.monotonic() + args.warmup
        time.sleep(args.warmup)
        node_before, own_before, wall_before = thread_cpu_seconds(node.pid), time.process_time(), time.monotonic()
        time.sleep(args.seconds)
        node_after, own_after = thread_cpu_seconds(node.pid), time.process_time()
        wall = time.monotonic() - wall_before
        node_cpu = {tid: cpu - node_before.get(tid, 0.0) for tid, cpu in node_after.items()}
        busiest = max(node_cpu.values())  # the tick thread: the solver's step
        if not states:
            sys.exit('node_rate.py: no ~state after the warm-up')
        rtf = statistics.median(s[0] for s in states)
        rate = statistics.median(s[1] for s in states)
        markers = len(marker_times) / args.seconds
        print('node_rate: n %d, rate %.0f Hz, threads %d, markers %s: real-time factor %.3f (median of %d '
              'states), achieved rate %.2f Hz, markers received %.1f Hz of %.2f MB each'
              % (args.n, args.rate, args.threads, 'off' if args.no_markers else '%.0f Hz' % args.publish_rate,
                 rtf, len(states), rate, markers, marker_bytes[0] / 1e6))
        # CPU per wall second over the measurement: where the two cores went (load: the uptime command).
        print('node_rate: CPU ms/s: node tick thread %.0f, node other threads %.0f (marker thread, roscpp, '
              'solver workers), this subscriber %.0f'
              % (1e3 * busiest / wall, 1e3 * (sum(node_cpu.values()) - busiest) / wall,
                 1e3 * (own_after - own_before) / wall))
    finally:
        for p in reversed(processes):
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


if __name__ == '__main__':
    main()
