name: t
nodes: []
edges: []
