version: 1
name: hall-capacity
description: >
  A 20 x 20 m hall: ten racks in five rows with 1 m aisles between them, a 2 m cross aisle at x = 10 and
  2 m side aisles, a cart circling in the open bay at the bottom, and 24 stations (16 in the aisles, 4 at
  the top, 4 docks in the bay). `swarmplan run` plans the two robots below; `swarmplan capacity` copies
  them into fleets of the sizes given and answers how many fit: a robot parked at an aisle station
  blocks that aisle for the others.
floor: {width: 20.0, height: 20.0}
time: {horizon: 50.0, step: 0.1}
planner: {samples: 700, min_edges: 6, dilation: 0.05, seed: 3}
static_obstacles:
  - {name: rack-w4, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [5.5, 4.0, 0]}
  - {name: rack-e4, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [14.5, 4.0, 0]}
  - {name: rack-w7, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [5.5, 7.0, 0]}
  - {name: rack-e7, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [14.5, 7.0, 0]}
  - {name: rack-w10, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [5.5, 10.0, 0]}
  - {name: rack-e10, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [14.5, 10.0, 0]}
  - {name: rack-w13, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [5.5, 13.0, 0]}
  - {name: rack-e13, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [14.5, 13.0, 0]}
  - {name: rack-w16, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [5.5, 16.0, 0]}
  - {name: rack-e16, shape: {rectangle: {width: 7.0, height: 2.0}}, pose: [14.5, 16.0, 0]}
dynamic_obstacles:
  - name: cart
    shape: {rectangle: {width: 1.2, height: 0.6}}
    motion: {circle: {center: [10.0, 1.5], radius: 0.7, period: 10.0}}
robots:
  - {name: amr, shape: {regular: {sides: 8, radius: 0.3}}, start: [1.0, 1.0, 0], goal: [19.0, 18.5, 0]}
  - name: tug
    shape: {rectangle: {width: 0.9, height: 0.5}}
    start: [19.0, 1.0, 0]
    goal: [1.0, 18.5, 0]
    speed: 0.8
expect:
  solved: true
  arrival: {amr: 34.17, tug: 42.81}
capacity:
  fleet:
    - {robot: amr, weight: 3}
    - {robot: tug, weight: 1}
  tasks:
    stations:
      - {name: aisle-5-04, pose: [4.0, 5.5, 0]}
      - {name: aisle-5-07, pose: [7.0, 5.5, 0]}
      - {name: aisle-5-13, pose: [13.0, 5.5, 0]}
      - {name: aisle-5-16, pose: [16.0, 5.5, 0]}
      - {name: aisle-8-04, pose: [4.0, 8.5, 0]}
      - {name: aisle-8-07, pose: [7.0, 8.5, 0]}
      - {name: aisle-8-13, pose: [13.0, 8.5, 0]}
      - {name: aisle-8-16, pose: [16.0, 8.5, 0]}
      - {name: aisle-11-04, pose: [4.0, 11.5, 0]}
      - {name: aisle-11-07, pose: [7.0, 11.5, 0]}
      - {name: aisle-11-13, pose: [13.0, 11.5, 0]}
      - {name: aisle-11-16, pose: [16.0, 11.5, 0]}
      - {name: aisle-14-04, pose: [4.0, 14.5, 0]}
      - {name: aisle-14-07, pose: [7.0, 14.5, 0]}
      - {name: aisle-14-13, pose: [13.0, 14.5, 0]}
      - {name: aisle-14-16, pose: [16.0, 14.5, 0]}
      - {name: top-04, pose: [4.0, 18.5, 0]}
      - {name: top-08, pose: [8.0, 18.5, 0]}
      - {name: top-12, pose: [12.0, 18.5, 0]}
      - {name: top-16, pose: [16.0, 18.5, 0]}
      - {name: dock-03, pose: [3.0, 1.0, 0]}
      - {name: dock-06, pose: [6.0, 1.0, 0]}
      - {name: dock-14, pose: [14.0, 1.0, 0]}
      - {name: dock-17, pose: [17.0, 1.0, 0]}
  sizes: [4, 8, 12, 16, 20, 24]
  trials: 10
  seed: 7
