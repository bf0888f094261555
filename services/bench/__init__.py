"""``octofleet bench``: micro-benchmarks (sim, robot, server, bus) and the experiment suite."""
