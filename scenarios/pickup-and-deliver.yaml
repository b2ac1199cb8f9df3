version: 1
name: pickup-and-deliver
description: >
  An octagon robot collects a long part at a station (its footprint becomes a
  1.6 m x 0.45 m rectangle, about 2.8 times its own area) and delivers it
  through a 1.0 m door that the loaded footprint can only pass lengthwise
  (heading near 0 or 180 degrees); a second robot crosses its way through the
  same door.
floor: {width: 10.0, height: 8.0}
time: {horizon: 60.0, step: 0.05}
planner:
  samples: 3000
  min_edges: 8
  dilation: 0.05
  resolution: {translation: 0.05, rotation: 3.0}
  seed: 1
static_obstacles:
  - {name: wall-south, shape: {rectangle: {width: 0.4, height: 3.5}}, pose: [5.0, 1.75, 0]}
  - {name: wall-north, shape: {rectangle: {width: 0.4, height: 3.5}}, pose: [5.0, 6.25, 0]}
  - {name: station, shape: {rectangle: {width: 1.0, height: 1.0}}, pose: [1.2, 6.0, 0]}
  - {name: bench, shape: {rectangle: {width: 1.2, height: 0.6}}, pose: [8.0, 6.5, 0]}
robots:
  - name: carrier
    shape: {regular: {sides: 8, radius: 0.3}}
    start: [1.0, 1.0, 0]
    speed: 1.0
    rotation: true
    turn_rate: 90.0
    legs:
      - goal: [2.6, 6.0, 90]                         # pick-up beside the station
        dwell: 3.0
        shape: {rectangle: {width: 1.6, height: 0.45}}
      - goal: [8.5, 3.0, 0]                          # drop-off
        dwell: 2.0
        shape: {regular: {sides: 8, radius: 0.3}}
  - name: crosser
    shape: {regular: {sides: 8, radius: 0.3}}
    start: [8.5, 1.0, 0]
    goal: [1.5, 3.5, 0]
    speed: 0.8
    rotation: true
expect:
  solved: true
  arrival: {carrier: 15.23, crosser: 10.13}
  tolerance: 0.01
