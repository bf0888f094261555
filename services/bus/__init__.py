"""The network transport: the Bus interface over Zenoh sessions (I/O, so it lives outside shared/)."""
