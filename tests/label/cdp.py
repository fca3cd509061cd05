# SPDX-License-Identifier: GPL-3.0-or-later
"""A minimal Chrome DevTools Protocol client over --remote-debugging-pipe.

Python 3 standard library only. It launches headless Chromium with software
WebGL (SwiftShader), opens pages, evaluates JavaScript (awaiting promises),
dispatches synthetic mouse and key events, and takes screenshots: enough to
drive the labeling page (label/) in tests and benchmarks.

Chromium reads protocol messages (JSON, each ended by a NUL byte) on its fd 3
and writes replies and events on its fd 4.

    from cdp import Browser

    with Browser() as browser:
        page = browser.open("http://127.0.0.1:8000/?token=T")
        page.wait_for("document.body.dataset.state === 'ready'", timeout=30)
        p = page.evaluate("cosegLabel.screenPoint(0, 12)")
        page.drag([(p["x"], p["y"]), (p["x"] + 20, p["y"])])
        page.evaluate("cosegLabel.whenSaved()")       # promises are awaited
        assert not page.errors(), page.errors()
        open("shot.png", "wb").write(page.screenshot())

Console messages and uncaught exceptions of a page are collected in
page.console (a list of {"type", "text"}); page.errors() lists those of type
"error"/"assert" and exceptions. Browser(log=path) keeps Chromium's stderr.
"""

import base64
import fcntl
import json
import os
import shutil
import subprocess
import tempfile
import threading
import time

CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")

# Flags that work in containers without a GPU (as tests/render/test_report_browser.cpp).
DEFAULT_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-background-timer-throttling",
    "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
    "--mute-audio",
)

# Input.dispatchMouseEvent: button name -> bit of `buttons`.
_BUTTON_BITS = {"none": 0, "left": 1, "right": 2, "middle": 4}
# Modifier bits of Input.dispatch*Event.
ALT, CTRL, META, SHIFT = 1, 2, 4, 8


class CdpError(RuntimeError):
    """A protocol error reply, a JavaScript exception, or a timeout."""


def find_chromium():
    """The Chromium executable, or None ($CHROMIUM first)."""
    env = os.environ.get("CHROMIUM")
    for path in ((env,) if env else ()) + CHROMIUM_CANDIDATES:
        if path and os.path.exists(path):
            return path
    return shutil.which("chromium") or shutil.which("chromium-browser")


class Browser:
    """Headless Chromium driven over a pipe; use as a context manager (or call close())."""

    def __init__(self, chromium=None, window=(1280, 800), flags=(), log=None, timeout=30.0):
        self.chromium = chromium or find_chromium()
        if not self.chromium:
            raise CdpError("chromium is not installed")
        self.timeout = timeout
        self._profile = tempfile.mkdtemp(prefix="cdp-profile-")
        args = [self.chromium, *DEFAULT_FLAGS, f"--window-size={window[0]},{window[1]}",
                f"--user-data-dir={self._profile}", "--remote-debugging-pipe", *flags, "about:blank"]
        # Pipes to the child's fds 3 (it reads) and 4 (it writes), moved above
        # 4 in the parent so that the dup2 calls in the child cannot clobber them.
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        child_r = fcntl.fcntl(to_child_r, fcntl.F_DUPFD_CLOEXEC, 10)
        child_w = fcntl.fcntl(from_child_w, fcntl.F_DUPFD_CLOEXEC, 10)
        os.close(to_child_r)
        os.close(from_child_w)

        def wire():
            os.dup2(child_r, 3)
            os.dup2(child_w, 4)

        self._log = open(log, "wb") if log else subprocess.DEVNULL
        self.process = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=self._log, stderr=self._log,
                                        pass_fds=(3, 4), preexec_fn=wire)
        os.close(child_r)
        os.close(child_w)
        self._out = os.fdopen(to_child_w, "wb", buffering=0)
        self._in = from_child_r
        self._next_id = 0
        self._lock = threading.Lock()
        self._replies = {}
        self._cond = threading.Condition(self._lock)
        self._listeners = []  # callables(message) for events
        self._closed = False
        self._reader = threading.Thread(target=self._read_loop, daemon=True)
        self._reader.start()
        self.send("Target.setDiscoverTargets", {"discover": False})  # the browser answers: it is up

    # -- protocol

    def _read_loop(self):
        buf = b""
        while True:
            try:
                chunk = os.read(self._in, 1 << 16)
            except OSError:
                chunk = b""
            if not chunk:
                with self._cond:
                    self._closed = True
                    self._cond.notify_all()
                return
            buf += chunk
            while b"\0" in buf:
                raw, buf = buf.split(b"\0", 1)
                msg = json.loads(raw)
                if "id" in msg:
                    with self._cond:
                        self._replies[msg["id"]] = msg
                        self._cond.notify_all()
                else:
                    for listener in list(self._listeners):
                        listener(msg)

    def send(self, method, params=None, session=None, timeout=None):
        """Sends a command and waits for its result (a dict); raises CdpError on an error reply."""
        with self._cond:
            self._next_id += 1
            mid = self._next_id
        msg = {"id": mid, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        try:
            self._out.write(json.dumps(msg).encode() + b"\0")
        except OSError as e:
            raise CdpError(f"{method}: the browser is gone ({e})") from e
        deadline = time.monotonic() + (timeout or self.timeout)
        with self._cond:
            while mid not in self._replies:
                left = deadline - time.monotonic()
                if self._closed:
                    raise CdpError(f"{method}: the browser closed")
                if left <= 0:
                    raise CdpError(f"{method}: no reply in {timeout or self.timeout} s")
                self._cond.wait(left)
            reply = self._replies.pop(mid)
        if "error" in reply:
            raise CdpError(f"{method}: {reply['error'].get('message')} {reply['error'].get('data', '')}".strip())
        return reply.get("result", {})

    # -- pages

    def open(self, url, width=None, height=None, wait_load=True):
        """Opens url in a new tab; returns a Page (after its load event when wait_load)."""
        target = self.send("Target.createTarget", {"url": "about:blank", **({"width": width, "height": height}
                                                                            if width and height else {})})
        session = self.send("Target.attachToTarget", {"targetId": target["targetId"], "flatten": True})["sessionId"]
        page = Page(self, target["targetId"], session)
        if url:
            page.goto(url, wait_load=wait_load)
        return page

    def close(self):
        """Closes the browser and removes its profile."""
        if self.process.poll() is None:
            try:
                self.send("Browser.close", timeout=5)
            except CdpError:
                pass
            try:
                self.process.wait(5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        try:
            self._out.close()
        except OSError:
            pass
        if self._log is not subprocess.DEVNULL:
            self._log.close()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Page:
    """One tab: evaluate JavaScript, send input, take screenshots."""

    def __init__(self, browser, target, session):
        self.browser, self.target, self.session = browser, target, session
        self.console = []  # {"type", "text"}
        self._events = []  # (method, params) of this session, for wait_event
        self._cond = threading.Condition()
        browser._listeners.append(self._on_event)
        self.send("Page.enable")
        self.send("Runtime.enable")
        self.send("Log.enable")

    def send(self, method, params=None, timeout=None):
        return self.browser.send(method, params, session=self.session, timeout=timeout)

    def _on_event(self, msg):
        if msg.get("sessionId") != self.session:
            return
        method, params = msg.get("method"), msg.get("params", {})
        if method == "Runtime.consoleAPICalled":
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in params.get("args", []))
            self.console.append({"type": params.get("type"), "text": text})
        elif method == "Runtime.exceptionThrown":
            d = params.get("exceptionDetails", {})
            text = d.get("exception", {}).get("description") or d.get("text", "exception")
            self.console.append({"type": "exception", "text": text})
        elif method == "Log.entryAdded":
            e = params.get("entry", {})
            self.console.append({"type": e.get("level"), "text": f"{e.get('text')} {e.get('url', '')}".strip()})
        with self._cond:
            self._events.append((method, params))
            self._cond.notify_all()

    def errors(self):
        """Console errors, failed asserts, uncaught exceptions and failed loads seen so far."""
        return [m["text"] for m in self.console if m["type"] in ("error", "assert", "exception")]

    def wait_event(self, method, timeout=None, since=0):
        """Waits for an event `method` of this page (from index `since` of the event list); returns its params."""
        deadline = time.monotonic() + (timeout or self.browser.timeout)
        with self._cond:
            while True:
                for k in range(since, len(self._events)):
                    if self._events[k][0] == method:
                        return self._events[k][1]
                left = deadline - time.monotonic()
                if left <= 0:
                    raise CdpError(f"no {method} in {timeout or self.browser.timeout} s")
                self._cond.wait(left)

    def goto(self, url, wait_load=True, timeout=None):
        with self._cond:
            since = len(self._events)
        reply = self.send("Page.navigate", {"url": url})
        if reply.get("errorText"):
            raise CdpError(f"navigate {url}: {reply['errorText']}")
        if wait_load:
            self.wait_event("Page.loadEventFired", timeout, since)

    def evaluate(self, expression, await_promise=True, timeout=None):
        """Value of a JavaScript expression (JSON-able; promises awaited); raises CdpError on exceptions."""
        reply = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                               "awaitPromise": await_promise, "userGesture": True},
                          timeout=timeout)
        if "exceptionDetails" in reply:
            d = reply["exceptionDetails"]
            raise CdpError(d.get("exception", {}).get("description") or d.get("text", "exception"))
        return reply.get("result", {}).get("value")

    def wait_for(self, expression, timeout=30.0, interval=0.05):
        """Polls a JavaScript expression until it is truthy; returns its value."""
        deadline = time.monotonic() + timeout
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise CdpError(f"timed out after {timeout} s waiting for: {expression}")
            time.sleep(interval)

    # -- input

    def mouse(self, kind, x, y, button="none", buttons=None, modifiers=0, click_count=0, delta=(0, 0)):
        """One Input.dispatchMouseEvent: kind is mousePressed, mouseReleased, mouseMoved or mouseWheel."""
        params = {"type": kind, "x": x, "y": y, "button": button, "modifiers": modifiers, "clickCount": click_count}
        if buttons is not None:
            params["buttons"] = buttons
        if kind == "mouseWheel":
            params["deltaX"], params["deltaY"] = delta
        self.send("Input.dispatchMouseEvent", params)

    def click(self, x, y, button="left", modifiers=0):
        bit = _BUTTON_BITS[button]
        self.mouse("mouseMoved", x, y, modifiers=modifiers)
        self.mouse("mousePressed", x, y, button, bit, modifiers, 1)
        self.mouse("mouseReleased", x, y, button, 0, modifiers, 1)

    def drag(self, points, button="left", modifiers=0, steps=1):
        """Presses at points[0], moves through the others (each segment in `steps` moves), releases at the last."""
        bit = _BUTTON_BITS[button]
        x0, y0 = points[0]
        self.mouse("mouseMoved", x0, y0, modifiers=modifiers)
        self.mouse("mousePressed", x0, y0, button, bit, modifiers, 1)
        px, py = x0, y0
        for x, y in points[1:]:
            for k in range(1, steps + 1):
                self.mouse("mouseMoved", px + (x - px) * k / steps, py + (y - py) * k / steps, button, bit, modifiers)
            px, py = x, y
        self.mouse("mouseReleased", px, py, button, 0, modifiers, 1)

    def wheel(self, x, y, dy, dx=0):
        self.mouse("mouseWheel", x, y, delta=(dx, dy))

    def key(self, key, code=None, modifiers=0, text=None):
        """Presses and releases a key, e.g. key("z", "KeyZ", CTRL)."""
        base = {"key": key, "code": code or "", "modifiers": modifiers}
        if len(key) == 1:
            base["windowsVirtualKeyCode"] = ord(key.upper())
        self.send("Input.dispatchKeyEvent", dict(base, type="keyDown", **({"text": text} if text else {})))
        self.send("Input.dispatchKeyEvent", dict(base, type="keyUp"))

    def click_selector(self, selector):
        """Clicks the centre of the first element matching a CSS selector (with real mouse events)."""
        box = self.evaluate(
            f"(() => {{ const e = document.querySelector({json.dumps(selector)}); if (!e) return null;"
            " const r = e.getBoundingClientRect(); return {x: r.left + r.width / 2, y: r.top + r.height / 2}; })()")
        if not box:
            raise CdpError(f"no element {selector}")
        self.click(box["x"], box["y"])

    # -- output

    def screenshot(self, path=None):
        """PNG bytes of the tab's viewport (also written to path when given)."""
        png = base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])
        if path:
            with open(path, "wb") as f:
                f.write(png)
        return png

    def close(self):
        self.browser._listeners.remove(self._on_event)
        self.browser.send("Target.closeTarget", {"targetId": self.target})


if __name__ == "__main__":
    # python3 cdp.py URL [SHOT.png]: opens URL, waits 3 s, prints the console, saves a screenshot.
    import sys

    with Browser() as b:
        page = b.open(sys.argv[1])
        time.sleep(3)
        for m in page.console:
            print(f"{m['type']}: {m['text']}")
        if len(sys.argv) > 2:
            page.screenshot(sys.argv[2])
