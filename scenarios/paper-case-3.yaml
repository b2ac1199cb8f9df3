version: 1
name: paper-case-3
description: >
  Paper test case 3 (paper's time 13.26 s on its own, unpublished layout):
  rectangular robot (1.4 m x 0.5 m) with rotation, a rectangular cart circling the central pillar
  through both gaps of the divider; standing upright it is too long for a gap, so it turns to pass in time.
floor: {width: 10.0, height: 10.0}
time: {horizon: 40.0, step: 0.05}
planner:
  samples: 1000
  min_edges: 6
  dilation: 0.05
  margin: 0.0
  resolution: {translation: 0.05, rotation: 5.0}
  seed: 1
static_obstacles: &layout
  - {name: wall-south, shape: {rectangle: {width: 0.8, height: 3.5}}, pose: [5.0, 1.75, 0]}
  - {name: wall-north, shape: {rectangle: {width: 0.8, height: 3.5}}, pose: [5.0, 8.25, 0]}
  - {name: pillar, shape: {rectangle: {width: 0.6, height: 0.6}}, pose: [5.0, 5.0, 0]}
  - {name: press, shape: {rectangle: {width: 1.6, height: 1.0}}, pose: [2.2, 7.6, 0]}
  - name: l-bench
    shape: {polygon: [[1.5, 2.5], [3.2, 2.5], [3.2, 3.1], [2.1, 3.1], [2.1, 4.4], [1.5, 4.4]]}
    pose: [0, 0, 0]
  - {name: rack, shape: {rectangle: {width: 0.6, height: 2.2}}, pose: [7.6, 2.4, 20]}
  - {name: cabinet, shape: {rectangle: {width: 1.4, height: 0.8}}, pose: [7.8, 7.6, -15]}
dynamic_obstacles:
  - name: cart
    shape: {rectangle: {width: 0.9, height: 0.3}}
    motion:
      circle: {center: [5.0, 5.0], radius: 1.0, period: 12.0, phase: 120}
robots:
  - name: amr1
    shape: {rectangle: {width: 1.4, height: 0.5}}
    start: [1.0, 1.2, 90]
    goal: [9.0, 8.8, 90]
    speed: 1.0
    rotation: true
    turn_rate: 90.0
expect:
  solved: true
  arrival: {amr1: 12.91}
  tolerance: 0.01
