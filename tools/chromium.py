"""Headless Chromium driven over the DevTools protocol: open a page, run JavaScript in it,
record every request it makes, take a screenshot.

Used by `tests/project/test_html.py` (the `make html` pages, offline) and
`tools/check_lab_save.py` (what JupyterLab shows and writes). It needs Debian's Chromium
(`apt-get install chromium`; `make test` installs it as root) and websocket-client (pinned in
environment.txt); `find_chromium()` is None where there is no browser.

    with Browser(offline=True) as b:
        b.open("file:///.../build/html/01_error_criterion.html")
        b.wait_for("document.readyState === 'complete'")
        print(b.evaluate("document.title"), b.requests)
"""
from __future__ import annotations

import base64
import contextlib
import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

#: The flags Chromium needs headless on these machines: without the background-networking
#: ones it tries (and fails) to reach its vendor's hosts at every start.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-default-apps", "--disable-extensions", "--mute-audio",
         "--disable-dev-shm-usage"]
#: Every host name resolves to nothing: a page that would fetch from the internet cannot.
OFFLINE_FLAGS = ["--host-resolver-rules=MAP * ~NOTFOUND"]
#: Local requests go straight to Chromium, whatever proxy the environment names.
LOCAL = urllib.request.build_opener(urllib.request.ProxyHandler({}))
#: URL schemes that never leave the machine.
LOCAL_SCHEMES = ("file:", "data:", "about:", "blob:", "chrome:", "devtools:")


def find_chromium() -> str | None:
    """The Chromium executable on PATH, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class BrowserError(RuntimeError):
    pass


class Browser:
    """One headless Chromium with a fresh profile and one page, closed on exit.

    `offline=True` cuts the page off the network twice over: host names resolve to nothing
    (`OFFLINE_FLAGS`) and the page's network is emulated as disconnected; `requests` lists
    every URL the page asked for either way, so a test can check that none left the machine.
    """

    def __init__(self, offline: bool = True, width: int = 1280, height: int = 900,
                 timeout: float = 30.0):
        import websocket  # websocket-client

        exe = find_chromium()
        if exe is None:
            raise BrowserError("no Chromium on PATH (apt-get install chromium)")
        self.timeout = timeout
        self.profile = Path(tempfile.mkdtemp(prefix="tofmap-chromium-"))
        args = [exe, *FLAGS, *(OFFLINE_FLAGS if offline else []),
                f"--user-data-dir={self.profile}", "--remote-debugging-port=0",
                f"--window-size={width},{height}", "about:blank"]
        self.process = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL)
        try:
            port = self._port()
            page = self._page_target(port)
            self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=timeout,
                                                  suppress_origin=True)
        except BaseException:
            self.close()
            raise
        self._id = 0
        self.events: list[dict] = []
        self.requests: list[str] = []
        self.console: list[str] = []
        for domain in ("Page", "Network", "Runtime"):
            self.send(f"{domain}.enable")
        if offline:
            self.send("Network.emulateNetworkConditions", offline=True, latency=0,
                      downloadThroughput=-1, uploadThroughput=-1)
        self.send("Emulation.setDeviceMetricsOverride", width=width, height=height,
                  deviceScaleFactor=1, mobile=False)

    # -- start-up --------------------------------------------------------------------------
    def _port(self) -> int:
        active = self.profile / "DevToolsActivePort"
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise BrowserError(f"Chromium exited at start (status {self.process.returncode})")
            if active.exists() and active.read_text().strip():
                return int(active.read_text().split()[0])
            time.sleep(0.05)
        raise BrowserError("Chromium did not open its DevTools port")

    def _page_target(self, port: int) -> dict:
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            with LOCAL.open(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if pages:
                return pages[0]
            time.sleep(0.05)
        raise BrowserError("Chromium opened no page")

    # -- the protocol ----------------------------------------------------------------------
    def send(self, method: str, **params) -> dict:
        """Call one DevTools method and return its result (events that arrive meanwhile are
        kept in `events`)."""
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            message = json.loads(self.ws.recv())
            if message.get("id") == self._id:
                if "error" in message:
                    raise BrowserError(f"{method}: {message['error'].get('message')}")
                return message.get("result", {})
            self._event(message)
        raise BrowserError(f"{method}: no answer in {self.timeout} s")

    def _event(self, message: dict) -> None:
        self.events.append(message)
        method, params = message.get("method"), message.get("params", {})
        if method == "Network.requestWillBeSent":
            self.requests.append(params["request"]["url"])
        elif method == "Runtime.consoleAPICalled":
            self.console.append(" ".join(str(a.get("value", a.get("description", "")))
                                         for a in params.get("args", [])))

    def open(self, url: str) -> None:
        """Navigate and wait for the load event; `requests` and `events` start afresh."""
        self.events.clear()
        self.requests.clear()
        self.send("Page.navigate", url=url)
        self.wait_for("document.readyState === 'complete'")

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page (promises are awaited)."""
        result = self.send("Runtime.evaluate", expression=expression, returnByValue=True,
                           awaitPromise=True)
        if "exceptionDetails" in result:
            raise BrowserError(f"{expression[:60]}...: "
                               f"{result['exceptionDetails'].get('exception', {}).get('description')}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float | None = None, poll: float = 0.1):
        """Wait until a JavaScript expression is truthy; return its value."""
        deadline = time.monotonic() + (timeout or self.timeout)
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(poll)
        raise BrowserError(f"timed out waiting for {expression!r}")

    def screenshot(self, path, full_page: bool = True) -> Path:
        """Write a PNG of the page (the whole page, or the viewport)."""
        result = self.send("Page.captureScreenshot", format="png",
                           captureBeyondViewport=full_page)
        path = Path(path)
        path.write_bytes(base64.b64decode(result["data"]))
        return path

    def remote_requests(self) -> list[str]:
        """The requested URLs that would have left the machine (none for an offline page)."""
        return [u for u in self.requests if not u.startswith(LOCAL_SCHEMES)]

    # -- the end ---------------------------------------------------------------------------
    def close(self) -> None:
        ws = getattr(self, "ws", None)
        if ws is not None:
            with contextlib.suppress(OSError):
                ws.close()
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
