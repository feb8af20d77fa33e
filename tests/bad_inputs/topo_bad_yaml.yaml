name: t
nodes:
  - {name: a, x: 0
