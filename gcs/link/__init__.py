"""MAVLink link layer: the codec (shared with the simulator), transports and the Link.

    from gcs.link import Link, parse_url
"""

from gcs.link.link import Link, LinkStats, TlogWriter
from gcs.link.transport import LinkError, Transport, parse_url

__all__ = ["Link", "LinkStats", "TlogWriter", "LinkError", "Transport", "parse_url"]
