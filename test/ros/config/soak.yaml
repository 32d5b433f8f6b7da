# rostest scenario test/ros/soak.test (and scripts/soak.sh): the default cloth's material and lod bending on a
# 64 x 64 grid (4096 vertices) of 1 m x 1 m hanging (xz) from its two top corners; soak.py grasps, pins and
# releases it at random while tf frames move. Everything not set here is the node's default.
# 30 Hz, not the default 60: a tick of this cloth took 4-5 ms without self-collision when this was chosen, but on
# the shared 2-core test machine (the soak's own python, tf and other jobs) single ticks took up to 40 ms, and at
# 60 Hz some 1 s windows fell 5 % short.
rate: 30.0
pins: [0, 63]
mesh:
  type: grid
  size: [1.0, 1.0]
  resolution: [64, 64]
  origin: [-0.5, 0.0, 1.5]
  plane: xz
# Self-collision is on, as the node's default: soak.py's random grasps on jumping frames crush and tear the cloth
# into a heap that runs out of self-collision's work bound at every step. After 15 such steps the heap gets a
# thirty-second of the bound (docs/algorithm.md, "Self-collision", "A bounded cost"), and the ticks (19-26 ms of
# the 33 ms period here) keep the rate; before, the node ran at 5.7 Hz of 30 with it (docs/results.md,
# "self_collision").
obstacles:
  - {type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], friction: 0.5}
