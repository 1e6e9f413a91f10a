"""``python -m sitl``: run the ArduSub-like BlueROV2 simulator as a network server."""

import sys

from sitl.server import main

if __name__ == "__main__":
    sys.exit(main())
