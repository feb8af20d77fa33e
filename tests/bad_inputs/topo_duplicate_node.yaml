name: t
nodes:
  - {name: a, x: 0, y: 0, yaw: 0}
  - {name: a, x: 1, y: 0, yaw: 0}
edges: []
