# a list where the mission mapping belongs
# message: expected a mapping of mission sections
- name: bad
- arena: {size: [4.0, 4.0]}
