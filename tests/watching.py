"""Watching a live page that only watches (a learner's run, a Robotarium script) over its WebSocket."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable

import numpy as np


def watch_three_steps(server, drive: Callable[[], None]) -> tuple[dict, int, int, dict]:
    """Connect to `server`'s page: (its scene, the period of the first row, the period of the row sent
    after `drive()` steps the run and the row is acknowledged, the note sent back when the page asks
    to pause)."""
    base = f"http://127.0.0.1:{server.port}"

    async def watch():
        import aiohttp

        async with aiohttp.ClientSession() as http, http.ws_connect(
                f"{base}/ws?token={server.token}", origin=base) as ws:
            scene = json.loads((await ws.receive(5)).data)
            first = np.frombuffer((await ws.receive(5)).data[:4], "<u4")[0]
            drive()
            await ws.send_str(json.dumps({"op": "ack"}))
            later = np.frombuffer((await ws.receive(5)).data[:4], "<u4")[0]
            await ws.send_str(json.dumps({"op": "pause"}))
            return scene, int(first), int(later), json.loads((await ws.receive(5)).data)

    return asyncio.run(watch())
