"""``gcs identify``: a BlueROV2's heave and yaw fitted from a dive (:mod:`gcs.identify.fit`),
the manoeuvre that excites them (:mod:`gcs.identify.manoeuvre`), the plant overlay and report
it writes (:mod:`gcs.identify.report`)."""
