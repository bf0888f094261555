"""The shipped worlds (``<name>.yaml``), loaded by ``shared.world.load_world``."""
