# a drone that starts inside a static obstacle
# field: robots.cf2.initial_position
# message: from static obstacle 0 (post)
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
obstacles:
  static:
    - {name: post, centre: [1.2, 0.0], radius: 0.3}
