"""The live server: the token, the origin, what a viewer is sent, and a slow or vanished viewer."""

from __future__ import annotations

import asyncio
import json

import aiohttp
import numpy as np
import pytest

from sim2d import load_world
from sim2d.live.server import serve


@pytest.fixture
def server(tmp_path):
    live = serve(load_world("sweep_line", ["run.duration=2000"]), speed=0, out=tmp_path / "live", block=False)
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
            await ws.send_str(json.dumps({"op": "step"}))
            after = period(await ws.receive(5))
            await ws.send_str("not json")
            note = json.loads((await ws.receive(5)).data)
            return scene, first, after, note

    scene, first, after, note = talk(session())
    assert scene["kind"] == "scene" and scene["n"] == 6 and scene["metrics"][-1] == "formation_error"
    assert after == first + 1
    assert note == {"kind": "refused", "data": "a command is JSON with an \"op\""}


def test_a_slow_viewer_skips_rows_and_one_that_leaves_does_not_stop_the_run(server):
    async def session():
        async with aiohttp.ClientSession() as http, http.ws_connect(
                base(server) + f"/ws?token={server.token}", origin=base(server)) as ws:
            await ws.receive(5)  # the scene
            start = period(await ws.receive(5))
            await ws.send_str(json.dumps({"op": "resume"}))
            await asyncio.sleep(1.0)  # not reading while the run goes as fast as it can
            rows, last = 0, start
            while True:
                try:
                    message = await ws.receive(0.3)
                except asyncio.TimeoutError:
                    break
                if message.type == aiohttp.WSMsgType.BINARY:
                    rows, last = rows + 1, period(message)
                if last - start > 100 and rows:
                    break
            return start, rows, last

    start, rows, last = talk(session())
    assert last - start > 100 and rows < (last - start) / 2  # rows were dropped, not queued
    k = server.run.k
    for _ in range(100):
        if server.run.k > k + 10:
            break
        asyncio.run(asyncio.sleep(0.05))
    assert server.run.k > k + 10  # the viewer left; the run goes on
