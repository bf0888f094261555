"""Routing: open asymmetric TSP and min-makespan vehicle routing over travel-time matrices (OR-Tools)."""
