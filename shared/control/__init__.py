"""control for the OctoFleet robot and server systems."""
