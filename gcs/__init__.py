"""gcs: a topside control companion for the BlueROV2 (ArduSub over MAVLink)."""

__version__ = "0.1.0"
