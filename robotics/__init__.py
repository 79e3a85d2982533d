"""robotics: grids, A*, assignment, fleets, conflicts and fleet safety for approxkit."""
