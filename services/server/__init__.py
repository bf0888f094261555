"""The coordination server service (stage 2), wrapping shared.server.ServerCore."""
