# The demo's simulated robot (scripts/sim_robot) on maps/demo_floor.yaml:
# its loop through the floor plan and the things the map does not show.
# Loaded into the sim_robot node's private namespace; map_file comes from
# the launch file.

# A closed loop, map frame, metres: east along the corridor, north into the
# middle room, east through its side door, back south to the corridor, into
# the store room, west through the hall's pillars and north to the start.
waypoints:
  - [-8.0, 0.0]
  - [0.0, 0.0]
  - [0.0, 2.5]
  - [1.5, 5.0]
  - [4.5, 5.0]
  - [6.0, 3.5]
  - [6.0, 0.0]
  - [6.0, -2.5]
  - [4.0, -4.5]
  - [0.0, -4.5]
  - [-2.0, -4.5]
  - [-5.0, -4.3]
  - [-8.0, -3.0]

# Not in the map: the laser (0.25 m up) sees the first three, only the depth
# camera sees the low step.
obstacles:
  - {type: box, x: -4.0, y: 0.65, size_x: 0.4, size_y: 0.4, height: 0.5}
  - {type: cylinder, x: -1.0, y: -0.7, radius: 0.2, height: 1.0}
  - {type: box, x: -2.5, y: -6.0, size_x: 0.8, size_y: 0.5, height: 0.8}
  - {type: box, x: -5.6, y: -0.6, size_x: 0.6, size_y: 0.3, height: 0.12}

# Not in the world at first: a box that appears in the corridor when the
# robot first comes within 3 m of it, in the way of the demo's first goal.
appearing_obstacles:
  - {type: box, x: 1.5, y: 0.0, size_x: 0.6, size_y: 0.6, height: 0.8, appear_within: 3.0}

# the base (unpadded), for ~clearance
footprint: [[0.25, 0.2], [0.25, -0.2], [-0.25, -0.2], [-0.25, 0.2]]

wall_height: 2.0
speed: 0.4
lookahead: 0.6
seed: 1
