"""The live server: the token, the origin, what a viewer is sent, and a slow or vanished viewer."""

from __future__ import annotations

import asyncio
import itertools
import json

import aiohttp
import numpy as np
import pytest

from sim2d import load_world
from sim2d.live.server import serve


@pytest.fixture
def server(tmp_path):
    # long enough that a run at full speed is still going when a test is done with it (2,000 periods
    # ended within the slow viewer's two seconds on a fast spell of this machine)
    live = serve(load_world("sweep_line", ["run.duration=20000"]), speed=0, out=tmp_path / "live", block=False)
    live.run.command("pause").wait(10)
    yield live
    live.stop()
    live.wait()


def base(server) -> str:
    return f"http://127.0.0.1:{server.port}"


def talk(coroutine):
    return asyncio.run(coroutine)


def test_it_listens_on_loopback_and_the_url_holds_a_token(server):
    assert server.url == f"http://127.0.0.1:{server.port}/?token={server.token}"
    assert len(server.token) >= 32


def test_requests_without_the_token_are_refused(server):
    async def get(query):
        async with aiohttp.ClientSession() as http, http.get(base(server) + "/" + query) as response:
            return response.status, await response.text()

    assert talk(get(""))[0] == 403
    assert talk(get("?token=wrong"))[0] == 403
    status, page = talk(get(f"?token={server.token}"))
    assert status == 200 and "<canvas id=\"view\">" in page and "function Player(" in page


def test_websockets_without_the_token_or_from_another_origin_are_refused(server):
    async def connect(query, origin):
        async with aiohttp.ClientSession() as http:
            try:
                async with http.ws_connect(base(server) + "/ws" + query, origin=origin):
                    return 101
            except aiohttp.WSServerHandshakeError as exc:
                return exc.status

    assert talk(connect("", base(server))) == 403
    assert talk(connect(f"?token={server.token}", "http://evil.example")) == 403
    assert talk(connect(f"?token={server.token}", base(server))) == 101


def period(message) -> int:
    return int(np.frombuffer(message.data[:4], "<u4")[0])


def test_a_viewer_gets_the_scene_then_rows_and_steers_the_run(server):
    async def session():
        async with aiohttp.ClientSession() as http, http.ws_connect(
                base(server) + f"/ws?token={server.token}", origin=base(server)) as ws:
            scene = json.loads((await ws.receive(5)).data)
            first = period(await ws.receive(5))
            await ws.send_str(json.dumps({"op": "ack"}))
            await ws.send_str(json.dumps({"op": "step"}))
            after = period(await ws.receive(5))
            await ws.send_str("not json")
            note = json.loads((await ws.receive(5)).data)
            return scene, first, after, note

    scene, first, after, note = talk(session())
    assert scene["kind"] == "scene" and scene["n"] == 6 and scene["metrics"][-1] == "formation_error"
    assert after == first + 1
    assert note == {"kind": "refused", "data": "a command is JSON with an \"op\""}


def test_a_slow_viewer_gets_the_newest_rows_and_one_that_stops_reading_does_not_slow_the_run(server):
    async def session():
        async with aiohttp.ClientSession() as http, http.ws_connect(
                base(server) + f"/ws?token={server.token}", origin=base(server)) as ws:
            await ws.receive(5)  # the scene
            await ws.receive(5)  # the row of now
            await ws.send_str(json.dumps({"op": "resume"}))
            seen = []  # (the run's period, the period of the row received) at each read
            for _ in range(5):  # a viewer drawing five frames a second
                await ws.send_str(json.dumps({"op": "ack"}))
                message = await ws.receive(5)
                seen.append((server.run.k, period(message)))
                await asyncio.sleep(0.2)
            stalled = server.run.k
            await asyncio.sleep(1.0)  # reading nothing, acknowledging nothing
            return seen, stalled

    seen, stalled = talk(session())
    for (before, _), (now, got) in itertools.pairwise(seen):
        assert now - got < (now - before) / 2  # the newest row of its moment, not the next one queued
    assert server.run.k > stalled + 100  # the run went on at full speed
