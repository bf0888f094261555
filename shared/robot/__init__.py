"""The robot system (thesis §4.3): control, mapping, exploration, planning and client modules."""
