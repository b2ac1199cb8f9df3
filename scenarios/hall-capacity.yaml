version: 1
name: hall-capacity
description: >
  A 20 x 20 m hall: ten racks in five rows with 1 m aisles between them, a 2 m cross aisle at x = 10 and
  2 m side aisles, a cart circling in the open bay at the bottom, and 34 stations (24 in the aisles, 6 at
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
  arrival: {amr: 31.99, tug: 40.87}
capacity:
  fleet:
    - {robot: amr, weight: 3}
    - {robot: tug, weight: 1}
  tasks:
    stations:
      - {name: aisle-5-030, pose: [3, 5.5, 0]}
      - {name: aisle-5-055, pose: [5.5, 5.5, 0]}
      - {name: aisle-5-080, pose: [8, 5.5, 0]}
      - {name: aisle-5-120, pose: [12, 5.5, 0]}
      - {name: aisle-5-145, pose: [14.5, 5.5, 0]}
      - {name: aisle-5-170, pose: [17, 5.5, 0]}
      - {name: aisle-8-030, pose: [3, 8.5, 0]}
      - {name: aisle-8-055, pose: [5.5, 8.5, 0]}
      - {name: aisle-8-080, pose: [8, 8.5, 0]}
      - {name: aisle-8-120, pose: [12, 8.5, 0]}
      - {name: aisle-8-145, pose: [14.5, 8.5, 0]}
      - {name: aisle-8-170, pose: [17, 8.5, 0]}
      - {name: aisle-11-030, pose: [3, 11.5, 0]}
      - {name: aisle-11-055, pose: [5.5, 11.5, 0]}
      - {name: aisle-11-080, pose: [8, 11.5, 0]}
      - {name: aisle-11-120, pose: [12, 11.5, 0]}
      - {name: aisle-11-145, pose: [14.5, 11.5, 0]}
      - {name: aisle-11-170, pose: [17, 11.5, 0]}
      - {name: aisle-14-030, pose: [3, 14.5, 0]}
      - {name: aisle-14-055, pose: [5.5, 14.5, 0]}
      - {name: aisle-14-080, pose: [8, 14.5, 0]}
      - {name: aisle-14-120, pose: [12, 14.5, 0]}
      - {name: aisle-14-145, pose: [14.5, 14.5, 0]}
      - {name: aisle-14-170, pose: [17, 14.5, 0]}
      - {name: top-03, pose: [3.0, 18.5, 0]}
      - {name: top-06, pose: [6.0, 18.5, 0]}
      - {name: top-09, pose: [9.0, 18.5, 0]}
      - {name: top-11, pose: [11.0, 18.5, 0]}
      - {name: top-14, pose: [14.0, 18.5, 0]}
      - {name: top-17, pose: [17.0, 18.5, 0]}
      - {name: dock-03, pose: [3.0, 1.0, 0]}
      - {name: dock-06, pose: [6.0, 1.0, 0]}
      - {name: dock-14, pose: [14.0, 1.0, 0]}
      - {name: dock-17, pose: [17.0, 1.0, 0]}
  sizes: [8, 16, 24, 32]
  trials: 10
  seed: 7
