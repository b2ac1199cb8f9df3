version: 1
name: diff-drive-cell
description: >
  A 16 x 10 m machining cell served by five differential-drive carts (1.0 x 0.6 m): each turns on the spot,
  then drives straight along its heading, accelerating at 0.5 m/s^2 and turning at up to 60 deg/s with
  120 deg/s^2; two may back up (reverse: true). A forklift drives down the central aisle and back, then parks at its west end.
floor: {width: 16.0, height: 10.0}
time: {horizon: 80.0, step: 0.05}
planner:
  samples: 900
  min_edges: 6
  dilation: 0.05
  margin: 0.05
  resolution: {translation: 0.05, rotation: 5.0}
  seed: 2
static_obstacles:
  - {name: lathe-1, shape: {rectangle: {width: 2.4, height: 1.4}}, pose: [3.0, 2.2, 0]}
  - {name: lathe-2, shape: {rectangle: {width: 2.4, height: 1.4}}, pose: [8.0, 2.2, 0]}
  - {name: mill-1, shape: {rectangle: {width: 2.0, height: 1.6}}, pose: [3.0, 7.8, 0]}
  - {name: mill-2, shape: {rectangle: {width: 2.0, height: 1.6}}, pose: [8.0, 7.8, 0]}
  - {name: grinder, shape: {rectangle: {width: 1.4, height: 2.2}}, pose: [12.8, 7.4, 0]}
  - {name: rack, shape: {rectangle: {width: 0.6, height: 3.0}}, pose: [13.2, 2.0, 0]}
dynamic_obstacles:
  - name: forklift
    shape: {rectangle: {width: 1.6, height: 0.9}}
    motion:
      waypoints:
        - {t: 0, pose: [1.5, 5.0, 0]}
        - {t: 3, pose: [1.5, 5.0, 0]}
        - {t: 16, pose: [14.5, 5.0, 0]}
        - {t: 19, pose: [14.5, 5.0, 180]}
        - {t: 32, pose: [1.5, 5.0, 180]}
robots:
  - &cart
    name: cart-1
    shape: {rectangle: {width: 1.0, height: 0.6}}
    start: [1.0, 0.8, 0]
    goal: [10.8, 3.6, 90]
    speed: 1.0
    rotation: true
    turn_rate: 60.0
    kinematics: differential
    acceleration: 0.5
    angular_acceleration: 120.0
  - {<<: *cart, name: cart-2, start: [15.0, 0.8, 180], goal: [5.5, 6.6, 90], reverse: true}
  - {<<: *cart, name: cart-3, start: [1.0, 9.2, 0], goal: [10.5, 6.4, -90]}
  - {<<: *cart, name: cart-4, start: [15.0, 9.2, 180], goal: [1.2, 3.4, 0], reverse: true}
  - {<<: *cart, name: cart-5, start: [5.5, 0.7, 90], goal: [14.8, 2.0, 90]}
expect:
  solved: true
  arrival: {cart-1: 22.44, cart-2: 26.13, cart-3: 22.14, cart-4: 27.58, cart-5: 57.73}
  tolerance: 0.05
