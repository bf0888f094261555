"""The deterministic episode runner: every service in one process, over the in-memory bus, in lockstep with
the sim clock."""
