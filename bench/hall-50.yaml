version: 1
name: hall-50
description: >
  50 octagon robots crossing a 30 m x 30 m hall with a grid of racks and two circling carts,
  on an 8-connected lattice of 1 m cells (written by bench/hall50.py).
floor: {width: 30.0, height: 30.0}
time: {horizon: 150.0, step: 0.1}
planner:
  dilation: 0.05
  seed: 1
  roadmap: {lattice: {connect: 8}}
static_obstacles:
  - {name: rack-00, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [7.5, 7.5, 0]}
  - {name: rack-01, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [7.5, 12.5, 0]}
  - {name: rack-02, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [7.5, 17.5, 0]}
  - {name: rack-03, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [7.5, 22.5, 0]}
  - {name: rack-10, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [12.5, 7.5, 0]}
  - {name: rack-11, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [12.5, 12.5, 0]}
  - {name: rack-12, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [12.5, 17.5, 0]}
  - {name: rack-13, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [12.5, 22.5, 0]}
  - {name: rack-20, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [17.5, 7.5, 0]}
  - {name: rack-21, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [17.5, 12.5, 0]}
  - {name: rack-22, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [17.5, 17.5, 0]}
  - {name: rack-23, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [17.5, 22.5, 0]}
  - {name: rack-30, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [22.5, 7.5, 0]}
  - {name: rack-31, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [22.5, 12.5, 0]}
  - {name: rack-32, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [22.5, 17.5, 0]}
  - {name: rack-33, shape: {rectangle: {width: 3.0, height: 1.0}}, pose: [22.5, 22.5, 0]}
dynamic_obstacles:
  - name: cart-west
    shape: {rectangle: {width: 1.2, height: 0.6}}
    motion: {circle: {center: [10.0, 15.0], radius: 2.5, period: 24.0}}
  - name: cart-east
    shape: {rectangle: {width: 1.2, height: 0.6}}
    motion: {circle: {center: [20.0, 15.0], radius: 2.5, period: 24.0, clockwise: true}}
robots:
  - {name: w00, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 0.5, 0], goal: [28.5, 20.5, 0], speed: 1.0}
  - {name: w01, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 1.5, 0], goal: [28.5, 5.5, 0], speed: 1.0}
  - {name: w02, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 2.5, 0], goal: [28.5, 22.5, 0], speed: 1.0}
  - {name: w03, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 4.5, 0], goal: [28.5, 4.5, 0], speed: 1.0}
  - {name: w04, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 5.5, 0], goal: [28.5, 17.5, 0], speed: 1.0}
  - {name: w05, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 6.5, 0], goal: [28.5, 14.5, 0], speed: 1.0}
  - {name: w06, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 7.5, 0], goal: [28.5, 12.5, 0], speed: 1.0}
  - {name: w07, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 8.5, 0], goal: [28.5, 0.5, 0], speed: 1.0}
  - {name: w08, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 9.5, 0], goal: [28.5, 23.5, 0], speed: 1.0}
  - {name: w09, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 11.5, 0], goal: [28.5, 21.5, 0], speed: 1.0}
  - {name: w10, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 12.5, 0], goal: [28.5, 9.5, 0], speed: 1.0}
  - {name: w11, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 13.5, 0], goal: [28.5, 8.5, 0], speed: 1.0}
  - {name: w12, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 14.5, 0], goal: [28.5, 1.5, 0], speed: 1.0}
  - {name: w13, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 15.5, 0], goal: [28.5, 27.5, 0], speed: 1.0}
  - {name: w14, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 16.5, 0], goal: [28.5, 16.5, 0], speed: 1.0}
  - {name: w15, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 17.5, 0], goal: [28.5, 15.5, 0], speed: 1.0}
  - {name: w16, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 19.5, 0], goal: [28.5, 7.5, 0], speed: 1.0}
  - {name: w17, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 20.5, 0], goal: [28.5, 19.5, 0], speed: 1.0}
  - {name: w18, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 21.5, 0], goal: [28.5, 6.5, 0], speed: 1.0}
  - {name: w19, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 22.5, 0], goal: [28.5, 28.5, 0], speed: 1.0}
  - {name: w20, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 23.5, 0], goal: [28.5, 26.5, 0], speed: 1.0}
  - {name: w21, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 24.5, 0], goal: [28.5, 2.5, 0], speed: 1.0}
  - {name: w22, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 26.5, 0], goal: [28.5, 24.5, 0], speed: 1.0}
  - {name: w23, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 27.5, 0], goal: [28.5, 11.5, 0], speed: 1.0}
  - {name: w24, shape: {regular: {sides: 8, radius: 0.25}}, start: [0.5, 28.5, 0], goal: [28.5, 13.5, 0], speed: 1.0}
  - {name: e00, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 0.5, 0], goal: [1.5, 12.5, 0], speed: 1.0}
  - {name: e01, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 1.5, 0], goal: [1.5, 2.5, 0], speed: 1.0}
  - {name: e02, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 2.5, 0], goal: [1.5, 9.5, 0], speed: 1.0}
  - {name: e03, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 4.5, 0], goal: [1.5, 8.5, 0], speed: 1.0}
  - {name: e04, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 5.5, 0], goal: [1.5, 24.5, 0], speed: 1.0}
  - {name: e05, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 6.5, 0], goal: [1.5, 14.5, 0], speed: 1.0}
  - {name: e06, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 7.5, 0], goal: [1.5, 19.5, 0], speed: 1.0}
  - {name: e07, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 8.5, 0], goal: [1.5, 0.5, 0], speed: 1.0}
  - {name: e08, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 9.5, 0], goal: [1.5, 28.5, 0], speed: 1.0}
  - {name: e09, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 11.5, 0], goal: [1.5, 7.5, 0], speed: 1.0}
  - {name: e10, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 12.5, 0], goal: [1.5, 22.5, 0], speed: 1.0}
  - {name: e11, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 13.5, 0], goal: [1.5, 5.5, 0], speed: 1.0}
  - {name: e12, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 14.5, 0], goal: [1.5, 20.5, 0], speed: 1.0}
  - {name: e13, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 15.5, 0], goal: [1.5, 26.5, 0], speed: 1.0}
  - {name: e14, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 16.5, 0], goal: [1.5, 13.5, 0], speed: 1.0}
  - {name: e15, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 17.5, 0], goal: [1.5, 17.5, 0], speed: 1.0}
  - {name: e16, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 19.5, 0], goal: [1.5, 15.5, 0], speed: 1.0}
  - {name: e17, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 20.5, 0], goal: [1.5, 6.5, 0], speed: 1.0}
  - {name: e18, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 21.5, 0], goal: [1.5, 1.5, 0], speed: 1.0}
  - {name: e19, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 22.5, 0], goal: [1.5, 23.5, 0], speed: 1.0}
  - {name: e20, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 23.5, 0], goal: [1.5, 11.5, 0], speed: 1.0}
  - {name: e21, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 24.5, 0], goal: [1.5, 4.5, 0], speed: 1.0}
  - {name: e22, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 26.5, 0], goal: [1.5, 16.5, 0], speed: 1.0}
  - {name: e23, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 27.5, 0], goal: [1.5, 21.5, 0], speed: 1.0}
  - {name: e24, shape: {regular: {sides: 8, radius: 0.25}}, start: [29.5, 28.5, 0], goal: [1.5, 27.5, 0], speed: 1.0}
