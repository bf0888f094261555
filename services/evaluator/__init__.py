"""The evaluator service: scores the five measures live from the sim's truth and the fleet's frames."""
