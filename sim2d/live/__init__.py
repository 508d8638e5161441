"""Watch and steer a run while it runs: `sim2d live WORLD`, or `serve(world)` in Python.

`sim2d.live.session.LiveRun` is the run and its interventions (each one a
world event); `sim2d.live.server` serves it to a browser page drawn by the
same player as the HTML replay; `sim2d.live.frames` is what the page is
sent. docs/live.md shows it at work.
"""

from sim2d.live.server import LiveServer, serve
from sim2d.live.session import LiveRun, Refused

__all__ = ["LiveRun", "LiveServer", "Refused", "serve"]
