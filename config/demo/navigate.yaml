# The demo's navigator (examples/navigate.py, node /navigate): the goals it
# drives the simulated robot through, in order, map frame, metres. From the
# start (-8, 0) east along the corridor (where a box appears in the way),
# north through the middle door into the top room, then back west and south
# through the lower-left door to the room with the pillars.
goals:
  - [5.0, 0.0]
  - [1.5, 4.0]
  - [-5.0, -4.5]
goal_tolerance: 0.25
speed: 0.45
