# rostest scenario test/ros/self_collision_crumple.test: a 25 x 25 cloth of 1 m x 1 m flat at 0.5 m, centred
# over a sphere of 0.15 m on the floor; it falls onto both, and test_self_collision.py pulls a corner up through
# the heap. 25 x 25 at 30 Hz rather than the issue's 50 x 50: a crumpled 50 x 50 cloth with self-collision
# ticked at under one tick per second on the shared machine (the experiment runs 50 x 50, docs/results.md).
rate: 30.0
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [25, 25]
  origin: [-0.5, -0.5, 0.5]
  plane: xy
self_collision: {enabled: true}  # the default, named because the scenario is about it
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.5}
  - {type: sphere, center: [0.1, 0.05, 0.15], radius: 0.15, friction: 0.5}
