# a YAML syntax error: reported with file, line and column
# message: yaml_syntax_error.yaml:5:1: YAML syntax error
name: bad
arena: {size: [4.0, 4.0]
robots:
  cf1: {uri: radio://0/80/2M/E7E7E7E701, initial_position: [0.0, 0.0, 0.0]}
