version: 1
name: goal-row-after-arrival
floor:
  width: 6.139
  height: 10.231
time:
  horizon: 46.785
  step: 0.1
planner:
  samples: 599
  min_edges: 8
  dilation: 0.05
  resolution:
    translation: 0.1
    rotation: 5.0
  max_edge: 1.767
  seed: 27
  reorder_attempts: 5
  margin: 0.05
static_obstacles: []
robots:
- name: r0
  shape:
    rectangle:
      width: 0.406
      height: 0.201
  start:
  - 2.337
  - 2.165
  - 0.0
  speed: 0.981
  rotation: true
  legs:
  - goal:
    - 2.875
    - 3.748
    - 148.292
    dwell: 1.624
  priority: 0
description: 'found by a differential fuzzer: the stop copy in the next layer has
  the goal heading 148.292 exactly, the path arrives at 148.29200000000003, and the
  hold after the dwell used to keep a row past arrival_time'
