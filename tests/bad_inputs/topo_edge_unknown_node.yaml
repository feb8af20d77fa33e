name: t
nodes:
  - {name: a, x: 0, y: 0, yaw: 0}
edges:
  - {from: a, to: b, action: move_base}
