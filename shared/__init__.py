"""Pure logic and data types shared by every OctoFleet service: no I/O, no clocks."""
