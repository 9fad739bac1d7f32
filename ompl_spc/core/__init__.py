"""Core maths and robots: Lie groups, systems, piece integration, trajectories, goals and
scenes.  No OMPL and no file formats here."""
