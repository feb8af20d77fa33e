name: t
nodes:
  - {name: '', x: 0, y: 0, yaw: 0}
edges: []
