version: 1
name: c06-footprint-switch-old-hit
description: 'adversarial validator case; expected: violation: cart overlaps a''s
  old 1x1 footprint on (5.0017, 5.005), before the 0.2x0.2 one applies'
floor:
  width: 6.0
  height: 6.0
time:
  horizon: 10.0
  step: 0.05
planner:
  samples: 100
  seed: 1
  dilation: 0.05
dynamic_obstacles:
- name: cart
  shape:
    rectangle:
      width: 0.1
      height: 0.1
  motion:
    waypoints:
    - t: 0.0
      pose:
      - 4.0
      - 2.0
      - 0
    - t: 5.0
      pose:
      - 2.56
      - 2.0
      - 0
    - t: 5.005
      pose:
      - 2.53
      - 2.0
      - 0
    - t: 6.0
      pose:
      - 4.0
      - 2.0
      - 0
robots:
- name: a
  shape:
    rectangle:
      width: 1.0
      height: 1.0
  start:
  - 1.0
  - 2.0
  - 0
  speed: 1.0
  legs:
  - goal:
    - 2.0
    - 2.0
    - 0
    dwell: 4.005
    shape:
      rectangle:
        width: 0.2
        height: 0.2
