"""MAVLink link layer: the codec (shared with the simulator) and transports."""
