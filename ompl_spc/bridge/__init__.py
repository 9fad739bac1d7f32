"""The OMPL bridge: spaces, propagator, validity checker, goal region, the ready
``SimpleSetup`` of a problem, RRT-Correct and the SPC post-processor."""
