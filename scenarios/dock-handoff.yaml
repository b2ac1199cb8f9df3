version: 1
name: dock-handoff
description: >
  A tugger drives the length of a machine aisle while two AMRs dock at
  stations on its way. Planned in file order (improve_attempts: 0), the
  tugger goes first and the AMRs wait for it or drive round it: sum of
  arrival times 22.2 s. With planner.improve_attempts, swarmplan tries other
  orders once everyone is planned: amr-a, which waited for the tugger, goes
  ahead of it and docks at once, the tugger steers round it, and amr-b then
  docks at once too: 16.2 s, kept because it is lower.
floor: {width: 12.0, height: 6.0}
time: {horizon: 40.0, step: 0.05}
planner:
  samples: 1200
  min_edges: 8
  dilation: 0.05
  seed: 1
  improve_attempts: 5
static_obstacles:
  - {name: mill, shape: {rectangle: {width: 2.4, height: 1.4}}, pose: [3.0, 5.2, 0]}
  - {name: lathe, shape: {rectangle: {width: 2.4, height: 1.4}}, pose: [8.0, 5.2, 0]}
  - {name: racks, shape: {rectangle: {width: 10.0, height: 0.8}}, pose: [6.0, 0.4, 0]}
robots:
  - name: tugger
    shape: {rectangle: {width: 0.9, height: 0.5}}
    start: [0.7, 3.6, 0]
    goal: [11.3, 3.6, 0]
    rotation: false
  - name: amr-a
    shape: {regular: {sides: 8, radius: 0.3}}
    start: [3.0, 1.5, 0]
    goal: [3.0, 4.0, 0]
  - name: amr-b
    shape: {regular: {sides: 8, radius: 0.3}}
    start: [8.0, 1.5, 0]
    goal: [8.0, 4.0, 0]
expect:
  solved: true
  arrival: {tugger: 10.96, amr-a: 2.5, amr-b: 2.5}
  tolerance: 0.01
