"""The live page's server: aiohttp on loopback, a random token, one WebSocket per viewer.

`serve(world)` starts a `LiveRun` and serves it at
`http://127.0.0.1:PORT/?token=TOKEN` (a free port unless one is given; any
other interface only when `host` is given). Every request and WebSocket
without the token is refused (403), and so is a WebSocket whose `Origin`
is not the page's own. The page gets the scene as JSON, then the run's
rows as binary messages (`sim2d.live.frames`), and sends its commands as
JSON (`{"op": "pause"}`, `{"op": "move", "robot": 0, "x": 1.0, "y": 2.0}`,
...: `LiveRun.command`). A viewer has at most one row in flight: it is
sent the next, the newest there is then, only once it has acknowledged the
last (`{"op": "ack"}`, which the page sends when it has drawn it), so a
slow browser skips rows, nothing queues, and a viewer that leaves or stops
reading neither stops nor slows the run.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import secrets
import threading
import webbrowser
from collections import deque
from pathlib import Path
from typing import Any

from aiohttp import WSMsgType, web

from sim2d.live.session import LiveRun
from sim2d.output.replay import SAFE, player_script
from sim2d.sim.simulation import RunResult, Simulation
from sim2d.world.loading import world_of
from sim2d.world.schema import World

NOTES = 32  # messages (refusals, the end) a viewer keeps while it is behind


class _Viewer:
    """One WebSocket: the newest scene and row not yet sent, and the notes."""

    def __init__(self, ws: web.WebSocketResponse) -> None:
        self.ws = ws
        self.scene: str | None = None
        self.row: bytes | None = None
        self.notes: deque[str] = deque(maxlen=NOTES)
        self.ready = asyncio.Event()
        self.acked = True  # the last row sent has been drawn


class LiveServer:
    """A `LiveRun` served to browsers (see the module docstring): `url`, `stop()`, `wait()`."""

    def __init__(self, run: LiveRun, host: str = "127.0.0.1", port: int = 0) -> None:
        self.run = run
        self.host = host
        self.token = secrets.token_urlsafe(24)
        self._viewers: set[_Viewer] = set()
        self._scene: str | None = None
        self._row: bytes | None = None
        self._loop = asyncio.new_event_loop()
        self._started = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._serve, args=(port,), name="sim2d-live", daemon=True)
        self._runner_thread: threading.Thread | None = None
        self.port = 0
        run.publish = self.publish

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/?token={self.token}"

    def start(self) -> LiveServer:
        """Listen (in a thread of its own); raises what binding raised."""
        self._thread.start()
        self._started.wait()
        if self._error is not None:
            raise self._error
        self.publish("scene", self.run.last_scene)
        self.publish("row", self.run.last_row)
        return self

    def publish(self, kind: str, data: Any) -> None:
        """From the run's thread: hand the newest scene, row or note to every viewer."""
        if kind == "row":
            self._row = data
        elif kind == "scene":
            data = json.dumps(data | {"kind": "scene"}, separators=(",", ":"))
            self._scene = data
        else:
            data = json.dumps({"kind": kind, "data": data})
        if self._started.is_set() and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self._hand, kind, data)

    def _hand(self, kind: str, data: Any) -> None:
        for viewer in self._viewers:
            if kind == "row":
                viewer.row = data
            elif kind == "scene":
                viewer.scene, viewer.row = data, None
            else:
                viewer.notes.append(data)
            viewer.ready.set()

    def _serve(self, port: int) -> None:
        asyncio.set_event_loop(self._loop)
        app = web.Application()
        app.router.add_get("/", self._page)
        app.router.add_get("/ws", self._socket)
        self._runner = runner = web.AppRunner(app, access_log=None)
        try:
            self._loop.run_until_complete(runner.setup())
            site = web.TCPSite(runner, self.host, port)
            self._loop.run_until_complete(site.start())
            self.port = runner.addresses[0][1]
        except BaseException as exc:  # the port taken, the host unknown: said by start()
            self._error = exc
            self._started.set()
            return
        self._started.set()
        self._loop.run_forever()
        self._loop.close()

    def _allowed(self, request: web.Request) -> bool:
        return hmac.compare_digest(request.query.get("token", ""), self.token)

    async def _page(self, request: web.Request) -> web.Response:
        if not self._allowed(request):
            raise web.HTTPForbidden(text="sim2d live: open the URL sim2d printed (it holds the token)\n")
        page = Path(__file__).with_name("page.html").read_text(encoding="utf-8")
        title = json.dumps(self.run.world.name).translate(SAFE)
        return web.Response(text=page.replace("__PLAYER__", player_script()).replace("__TITLE__", title),
                            content_type="text/html", headers={"Cache-Control": "no-store"})

    async def _socket(self, request: web.Request) -> web.WebSocketResponse:
        if not self._allowed(request):
            raise web.HTTPForbidden(text="sim2d live: no token\n")
        origin = request.headers.get("Origin")
        if origin is not None and origin != f"{request.scheme}://{request.host}":
            raise web.HTTPForbidden(text="sim2d live: a page of another origin may not connect\n")
        ws = web.WebSocketResponse(max_msg_size=1 << 16)
        await ws.prepare(request)
        viewer = _Viewer(ws)
        viewer.scene, viewer.row = self._scene, self._row
        viewer.ready.set()
        self._viewers.add(viewer)
        sender = asyncio.ensure_future(self._send(viewer))
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    self._command(viewer, msg.data)
        finally:
            self._viewers.discard(viewer)
            sender.cancel()
        return ws

    async def _send(self, viewer: _Viewer) -> None:
        try:
            while not viewer.ws.closed:
                await viewer.ready.wait()
                viewer.ready.clear()
                if viewer.scene is not None:
                    scene, viewer.scene = viewer.scene, None
                    await viewer.ws.send_str(scene)
                while viewer.notes:
                    await viewer.ws.send_str(viewer.notes.popleft())
                if viewer.row is not None and viewer.acked:
                    row, viewer.row, viewer.acked = viewer.row, None, False
                    await viewer.ws.send_bytes(row)
        except (ConnectionError, RuntimeError):  # the viewer went away
            return

    def _command(self, viewer: _Viewer, text: str) -> None:
        try:
            message = json.loads(text)
            op = message.pop("op")
            if not isinstance(op, str):
                raise TypeError
        except (ValueError, TypeError, KeyError, AttributeError):
            viewer.notes.append(json.dumps({"kind": "refused", "data": "a command is JSON with an \"op\""}))
            viewer.ready.set()
            return
        if op == "ack":
            viewer.acked = True
            viewer.ready.set()
            return
        self.run.command(op, **message)

    def stop(self) -> None:
        """End the run (its folder is written) and then the server."""
        self.run.stop()

    def wait(self) -> RunResult:
        """Run until stopped (in this thread, unless `serve(..., block=False)` gave it one), then
        close the server; the run's result."""
        if self._runner_thread is None:
            result = self.run.run()
        else:
            self._runner_thread.join()
            result = self.run.result
        self.close()
        return result

    def close(self) -> None:
        """Stop serving (the run is not touched): every viewer told, the server closed."""
        if self._thread.is_alive() and not self._loop.is_closed():
            asyncio.run_coroutine_threadsafe(self._shutdown(), self._loop).result(timeout=10)
            self._thread.join(timeout=5)

    async def _shutdown(self) -> None:
        for viewer in list(self._viewers):
            await viewer.ws.close(code=1001, message=b"the run has stopped")
        await self._runner.cleanup()
        self._loop.call_soon(self._loop.stop)

    def run_in_background(self) -> LiveServer:
        """Step the run in a thread of its own (for a notebook, or a test)."""
        self._runner_thread = threading.Thread(target=self._background, name="sim2d-live-run", daemon=True)
        self._runner_thread.start()
        return self

    def _background(self) -> None:
        self.run.run()
        self.close()


def serve(world: World | Simulation | str | Path, *, set: tuple[str, ...] | list[str] = (),
          plugins: tuple[str, ...] | list[str] = (), host: str = "127.0.0.1", port: int = 0,
          speed: float = 1.0, out: str | Path | None = None, open_browser: bool = False,
          block: bool = True) -> LiveServer | RunResult:
    """Serve a live run of `world` (a World, a Simulation of one seed, a shipped world's name or a
    path, with `set` overrides and `plugins`) at `speed` times real time, writing its run folder to
    `out` when it ends or is stopped. With `block` (the command line's way), run until stopped and
    return the result; else return the running `LiveServer` (`url`, `stop()`, `wait()`): in a
    notebook, `IPython.display.IFrame(server.url, width=900, height=600)` shows the page."""
    if isinstance(world, Simulation):
        if world.seeds is not None:
            raise ValueError("serve takes a Simulation of one seed, not a batch")
        world = world.world
    run = LiveRun(world_of(world, tuple(set), tuple(plugins)), speed=speed, out=out)
    server = LiveServer(run, host, port).start()
    if open_browser:
        webbrowser.open(server.url)
    if block:
        return server.wait()
    return server.run_in_background()
