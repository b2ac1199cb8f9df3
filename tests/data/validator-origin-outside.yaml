version: 1
name: fp-origin-dyn
description: U-shaped moving obstacle (held still) whose body origin lies in its notch; a small robot parks in the notch, 0.2 m clear of it
floor: {width: 6.0, height: 6.0}
time: {horizon: 10.0, step: 0.05}
planner: {samples: 200, seed: 1}
dynamic_obstacles:
  - name: u
    shape: {polygon: [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [0.3, 0.5], [0.3, -0.3], [-0.3, -0.3], [-0.3, 0.5], [-0.5, 0.5]]}
    motion: {waypoints: [{t: 0, pose: [3.0, 3.0, 0]}]}
robots:
  - {name: r, shape: {circle: {radius: 0.1}}, start: [3.0, 5.0, 0], goal: [3.0, 3.05, 0], speed: 1.0}
