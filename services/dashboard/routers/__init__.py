"""The dashboard's route groups, one router each: status, robots, map, operations and the live page."""
