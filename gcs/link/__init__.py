"""MAVLink link layer: the codec (shared with the simulator), transports and the Link.

    from gcs.link import Link, parse_url

Connection strings have one parser, :func:`parse_endpoint` (profile, ``--connect``, transports).
"""

from gcs.errors import LinkError
from gcs.link.endpoint import Endpoint, parse_endpoint
from gcs.link.link import Link, LinkStats, TlogWriter
from gcs.link.transport import Transport, parse_url, transport_for

__all__ = ["Link", "LinkStats", "TlogWriter", "LinkError", "Endpoint", "parse_endpoint", "Transport", "parse_url",
           "transport_for"]
