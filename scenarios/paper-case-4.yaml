version: 1
name: paper-case-4
description: >
  Paper test case 4 (paper's time 12.44 s on its own, unpublished layout):
  two small octagons, no rotation, crossing the divider in opposite
  directions while a printed part grows in the north gap and closes it;
  both must use the south gap, so one waits for the other to pass.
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
  - name: printed-part
    shape: {rectangle: {width: 0.8, height: 1.2}}
    motion:
      waypoints:
        - {t: 0, pose: [5.0, 5.9, 0]}
    scale:
      - {t: 0, value: [1.0, 0.05]}
      - {t: 6, value: [1.0, 1.0]}
robots:
  - name: amr1
    shape: {regular: {sides: 8, radius: 0.25}}
    start: [1.0, 1.0, 0]
    goal: [9.0, 9.0, 0]
    speed: 1.0
  - name: amr2
    shape: {regular: {sides: 8, radius: 0.25}}
    start: [9.0, 1.0, 0]
    goal: [1.0, 9.0, 0]
    speed: 1.0
expect:
  solved: true
  arrival: {amr1: 12.01, amr2: 12.97}
  tolerance: 0.01
