"""The fleet launcher (``octofleet up``)."""
