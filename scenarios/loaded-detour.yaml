version: 1
name: loaded-detour
description: >
  The short way between the two halves of the floor is a 0.8 m gap: wide
  enough for the empty octagon robot, too narrow for it once it carries a
  1.1 m crate at any heading. The robot takes the gap to the pick-up, and the
  long way round through the wide opening after it.
floor: {width: 10.0, height: 6.0}
time: {horizon: 60.0, step: 0.05}
planner: {samples: 1200, min_edges: 8, dilation: 0.05, seed: 1}
static_obstacles:
  - {name: stub-south, shape: {rectangle: {width: 0.4, height: 0.6}}, pose: [5.0, 0.3, 0]}
  - {name: wall, shape: {rectangle: {width: 0.4, height: 2.8}}, pose: [5.0, 2.8, 0]}
  - {name: stub-north, shape: {rectangle: {width: 0.4, height: 0.2}}, pose: [5.0, 5.9, 0]}
robots:
  - name: carrier
    shape: {regular: {sides: 8, radius: 0.25}}
    start: [1.0, 1.0, 0]
    speed: 1.0
    legs:
      - goal: [8.5, 1.0, 0]                        # pick up a crate
        dwell: 2.0
        shape: {rectangle: {width: 1.1, height: 1.1}}
      - goal: [1.5, 1.2, 0]                        # set it down back west
        dwell: 1.0
        shape: {regular: {sides: 8, radius: 0.25}}
expect:
  solved: true
  arrival: {carrier: 20.29}
  tolerance: 0.01
