name: lab
nodes:
  - {name: w1, x: 7.000, y: 4.425, yaw: 0.0000}
  - {name: w2, x: 9.200, y: 4.425, yaw: 0.0000}
  - {name: w3, x: 14.400, y: 8.000, yaw: 1.5708}
  - {name: w4, x: 14.400, y: 10.200, yaw: 1.5708}
  - {name: w5, x: 3.000, y: 12.000, yaw: 1.5708}
  - {name: w6, x: 0.500, y: 14.500, yaw: 1.5708}
edges:
  - {from: w1, to: w2, action: move_base}
  - {from: w2, to: w1, action: move_base}
  - {from: w3, to: w4, action: move_base}
  - {from: w4, to: w3, action: move_base}
  - {from: w5, to: w6, action: move_base}
  - {from: w6, to: w5, action: move_base}
  - {from: w2, to: w3, action: move_base}
  - {from: w3, to: w2, action: move_base}
  - {from: w1, to: w5, action: move_base}
  - {from: w5, to: w1, action: move_base}
