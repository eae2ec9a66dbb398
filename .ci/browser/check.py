#!/usr/bin/env python3
"""Open a report's index.html in headless Chromium (Debian's package) and check it as a reader
sees it: every <img> loaded and decoded (naturalWidth > 0), no resource failed to load, no
console error or uncaught exception; save a screenshot of the top of the page.

    check.py INDEX_HTML SCREENSHOT_PNG [--expect-failure]

Talks the DevTools protocol over --remote-debugging-pipe (file descriptors 3 and 4, JSON
messages ended by NUL), so it needs nothing but the Python standard library and the browser.
With --expect-failure the exit status is inverted: the self-check on a page with a missing
image, which must be reported.
"""
import base64
import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

TIMEOUT_S = 60.0
WIDTH, HEIGHT = 1300, 900
SHOT_MAX_HEIGHT = 6000


class Browser:
    def __init__(self, exe):
        self.profile = tempfile.mkdtemp(prefix="gearsweep-chromium.")
        cmd_r, self.cmd_w = os.pipe()
        self.out_r, out_w = os.pipe()

        def fds():
            # The browser reads commands on fd 3 and writes replies and events on fd 4 (moved
            # above 10 first, so that neither dup2 overwrites the other's source).
            a = fcntl.fcntl(cmd_r, fcntl.F_DUPFD, 10)
            b = fcntl.fcntl(out_w, fcntl.F_DUPFD, 10)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [
                exe,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--no-first-run",
                "--no-default-browser-check",
                "--hide-scrollbars",
                "--remote-debugging-pipe",
                f"--user-data-dir={self.profile}",
                f"--window-size={WIDTH},{HEIGHT}",
                "about:blank",
            ],
            preexec_fn=fds,
            pass_fds=(3, 4),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=open(os.environ.get("CHROMIUM_LOG", os.devnull), "w"),
        )
        os.close(cmd_r)
        os.close(out_w)
        self.buf = b""
        self.next_id = 0
        self.events = []

    def _read_message(self, deadline):
        while b"\0" not in self.buf:
            if time.monotonic() > deadline:
                raise TimeoutError("no answer from the browser")
            chunk = os.read(self.out_r, 1 << 16)
            if not chunk:
                raise RuntimeError("the browser closed its pipe")
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + TIMEOUT_S
        while True:
            m = self._read_message(deadline)
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, session):
        deadline = time.monotonic() + TIMEOUT_S
        for i, m in enumerate(self.events):
            if m.get("method") == method and m.get("sessionId") == session:
                return self.events.pop(i)
        while True:
            m = self._read_message(deadline)
            if m.get("method") == method and m.get("sessionId") == session:
                return m
            self.events.append(m)

    def close(self):
        try:
            self.call("Browser.close")
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        shutil.rmtree(self.profile, ignore_errors=True)


IMAGES_JS = """JSON.stringify(Array.from(document.images).map(i => ({
  src: i.getAttribute('src'), complete: i.complete, w: i.naturalWidth, h: i.naturalHeight})))"""


def problems_in(events, session):
    """Console errors, uncaught exceptions, failed loads and HTTP/file errors of the page."""
    out = []
    for m in events:
        if m.get("sessionId") != session:
            continue
        p = m.get("params", {})
        meth = m.get("method")
        if meth == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console error: " + " ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
        elif meth == "Runtime.exceptionThrown":
            out.append("exception: " + p.get("exceptionDetails", {}).get("text", ""))
        elif meth == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            e = p["entry"]
            out.append(f"log error ({e.get('source')}): {e.get('text')} {e.get('url', '')}")
        elif meth == "Network.loadingFailed" and not p.get("canceled"):
            out.append(f"load failed: {p.get('errorText')} (request {p.get('requestId')})")
    return out


def check(index, shot):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if not exe:
        sys.exit("browser check: no chromium on PATH (apt-get install chromium)")
    b = Browser(exe)
    try:
        target = b.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = b.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for dom in ("Page", "Runtime", "Log", "Network"):
            b.call(f"{dom}.enable", session=s)
        url = "file://" + os.path.abspath(index)
        nav = b.call("Page.navigate", {"url": url}, session=s)
        if nav.get("errorText"):
            return [f"navigation failed: {nav['errorText']}"], 0
        b.wait_event("Page.loadEventFired", s)
        imgs = json.loads(b.call("Runtime.evaluate", {"expression": IMAGES_JS, "returnByValue": True}, session=s)["result"]["value"])
        problems = [f"broken image: {i['src']}" for i in imgs if not (i["complete"] and i["w"] > 0 and i["h"] > 0)]
        if not imgs:
            problems.append("the page shows no image")
        metrics = b.call("Page.getLayoutMetrics", session=s)
        height = min(int(metrics["cssContentSize"]["height"]), SHOT_MAX_HEIGHT)
        png = b.call(
            "Page.captureScreenshot",
            {"format": "png", "captureBeyondViewport": True, "clip": {"x": 0, "y": 0, "width": WIDTH, "height": height, "scale": 1}},
            session=s,
        )["data"]
        with open(shot, "wb") as f:
            f.write(base64.b64decode(png))
        # Late events (a console error after load) arrive before this answer.
        b.call("Runtime.evaluate", {"expression": "1"}, session=s)
        problems += problems_in(b.events, s)
        return problems, len(imgs)
    finally:
        b.close()


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    expect_failure = "--expect-failure" in sys.argv[1:]
    if len(args) != 2:
        sys.exit(__doc__)
    problems, n = check(args[0], args[1])
    size = os.path.getsize(args[1]) if os.path.exists(args[1]) else 0
    for p in problems:
        print(f"  {p}")
    if expect_failure:
        if not problems:
            sys.exit(f"browser check: {args[0]} has a missing image but nothing was reported")
        print(f"browser check: the self-check's missing image was reported ({len(problems)} problems)")
        return
    if problems:
        sys.exit(f"browser check: {len(problems)} problems in {args[0]}")
    if size < 10000:
        sys.exit(f"browser check: the screenshot {args[1]} is only {size} bytes")
    print(f"browser check: {n} images loaded, no console error, screenshot {args[1]} ({size} bytes)")


if __name__ == "__main__":
    main()
