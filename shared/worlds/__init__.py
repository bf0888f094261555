"""The shipped worlds (``<name>.yaml``), read by ``services.worlds.load_world``."""
