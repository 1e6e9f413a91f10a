"""sitl: a BlueROV2 simulator that behaves like a stock ArduSub vehicle over MAVLink."""
