"""armtrack.report — figures, pages and animations of plans and runs (the only layer that draws).

``armtrack.report.animate(robot, t, q, path, ...)`` writes one self-contained HTML page of
the arm moving (:func:`armtrack.report.animation.animate`); it is imported on first use, so
that importing this package costs nothing.
"""


def __getattr__(name):
    if name == "animate":
        from armtrack.report.animation import animate

        return animate
    raise AttributeError(f"module 'armtrack.report' has no attribute {name!r}")
