version: 1
name: last-stop-wait
description: "found by a fuzzer: the robot reaches its last stop at 29.01 s and waits until 29.8 s before its dwell; the trajectory must end at arrival_time"
floor:
  width: 6.9
  height: 7.7
time:
  horizon: 30.0
  step: 0.2
planner:
  seed: 3
  dilation: 0.0
  margin: 0.05
  samples: 328
  min_edges: 5
static_obstacles: []
dynamic_obstacles:
- name: d1
  shape:
    rectangle:
      width: 0.374
      height: 0.256
  motion:
    waypoints:
    - t: 1.0
      pose:
      - 2.92
      - 4.43
      - 0
    - t: 7.2
      pose:
      - 2.73
      - 2.56
      - 180
    - t: 12.5
      pose:
      - 1.95
      - 3.3
      - 180
    - t: 16.9
      pose:
      - 2.2
      - 1.9
      - 0
    - t: 20.8
      pose:
      - 2.92
      - 4.43
      - 0
    repeat: true
  scale:
  - t: 1.7
    value: 0.3
  - t: 5.2
    value:
    - 1.0
    - 2.0
robots:
- name: r1
  shape:
    polygon:
    - - -0.156
      - -0.188
    - - 0.22
      - 0.0
    - - -0.156
      - 0.188
    - - 0.091
      - 0.0
  start:
  - 3.33
  - 7.26
  - 0
  legs:
  - goal:
    - 2.85
    - 2.89
    - 0
    shape:
      rectangle:
        width: 0.549
        height: 0.175
  speed: 1.5
