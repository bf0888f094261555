"""The operator dashboard: a FastAPI app over a FleetView of the bus, with a live web page."""
