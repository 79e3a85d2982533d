"""Planning and checking fleets: task assignment (`assign`), conflicts between timed paths
(`conflicts`), space-time A* (`spacetime`, `spacetime_kernels`), independent fleet planning
(`fleet`) and its repair (`repair`), seeded scenario families (`scenarios`) and the fleet-safety
verifier (`safety`)."""
