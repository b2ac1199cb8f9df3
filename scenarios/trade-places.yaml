version: 1
name: trade-places
description: >
  Two carts with long loads (1.6 m by 0.6 m, fixed heading) trade places
  through a narrow passage that has one bay beside its middle. Each one's
  goal is the other's start, so whichever is planned first drives through
  where the other still stands, and the other cannot get into the bay in
  time: every priority order leaves one cart unplanned. With planner.fleet
  auto (the default), the cart left unplanned is planned again jointly with
  the one blocking it by conflict-based search: one cart backs into the bay
  while the other passes, then both reach their goals (sum of arrival
  times 19.78 s; conflict-based search over the two, about 5 s).
floor: {width: 10.0, height: 3.0}
time: {horizon: 60.0, step: 0.05}
planner:
  roadmap: {lattice: {connect: 4, cell: 1.0}}
  moves: roadmap  # the corridor's own 4-connected moves: with any-angle moves the joint search finds no plan in 300 s
  dilation: 0.05
  time_limit: 300  # the joint search takes about 5 s; a slow machine must not cut it short
static_obstacles:
  - {name: wall-south, shape: {rectangle: {width: 10.0, height: 1.0}}, pose: [5.0, 0.5, 0]}
  - {name: wall-north-west, shape: {rectangle: {width: 3.5, height: 1.0}}, pose: [1.75, 2.5, 0]}
  - {name: wall-north-east, shape: {rectangle: {width: 4.5, height: 1.0}}, pose: [7.75, 2.5, 0]}
robots:
  - name: west-cart
    shape: {rectangle: {width: 1.6, height: 0.6}}
    start: [1.5, 1.5, 0]
    goal: [8.5, 1.5, 0]
    rotation: false
  - name: east-cart
    shape: {rectangle: {width: 1.6, height: 0.6}}
    start: [8.5, 1.5, 0]
    goal: [1.5, 1.5, 0]
    rotation: false
expect:
  solved: true
  arrival: {west-cart: 11.52, east-cart: 8.26}
  tolerance: 0.05
