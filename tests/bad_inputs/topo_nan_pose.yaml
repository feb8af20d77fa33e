name: t
nodes:
  - {name: a, x: .nan, y: 0, yaw: 0}
edges: []
