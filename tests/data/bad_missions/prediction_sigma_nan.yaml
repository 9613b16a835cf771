# a NaN sigma-point weight (NaN weights, then a failed Cholesky factor in every worker)
# field: prediction.neighbours.sigma_beta
# message: expected a finite number
name: bad
arena: {size: [4.0, 4.0], ceiling: 2.5}
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
  cf2: {uri: radio://0/80/2M/E7E7E7E702, initial_position: [1.0, 0.0, 0.0]}
phases:
  - {name: one, pattern: circle}
prediction: {neighbours: {sigma_beta: .nan}}
