# rostest scenario test/ros/self_collision_fold.test (and _disabled): a 25 x 25 cloth of 1 m x 1 m lying on a
# table plane at z = 0, 5 mm above it (contact/thickness); test_self_collision.py folds it in half.
rate: 60.0
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [25, 25]
  origin: [0.0, 0.0, 0.005]
  plane: xy
self_collision: {enabled: true}  # off by default
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.5}
