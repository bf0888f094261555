"""Recording a run's bus to MCAP, scoring and replaying recordings, and Foxglove's view of the fleet."""
