"""Planning one robot: grid maps (`grid`), the paper's scenes (`maps`), A* (`astar`) and its
compiled kernels (`astar_kernels`)."""
