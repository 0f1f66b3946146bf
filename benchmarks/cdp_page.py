"""A page of Debian's Chromium driven over the DevTools protocol with nothing
but `Runtime.evaluate`, for benchmarks of what a page's user feels.

Playwright turns on the protocol's Network domain for every page it drives,
so that each request, response and WebSocket message is also reported to it:
Chromium then copies every message of a socket into an event, base64 and
all, and a 200 KB frame that reaches a page in 1.1 ms took 7 ms or more
(docs/performance.md, the studio). The studio's tests use Playwright, which
they need for clicks and drags; its benchmark measures through this, which
asks the browser for nothing while the page works.

Only what benchmarks/studio_bench.py uses: open a page, evaluate a function
or an expression in it (a promise is awaited), wait for a condition."""

from __future__ import annotations

import itertools
import json
import re
import shutil
import subprocess
import tempfile
import time

from websockets.sync.client import connect

CHROMIUM = "/usr/bin/chromium"


class Browser:
    def __init__(self, executable: str = CHROMIUM):
        self.profile = tempfile.mkdtemp(prefix="cdp-page-")
        self.process = subprocess.Popen(
            [executable, "--headless", "--no-sandbox", "--remote-debugging-port=0", "--no-first-run",
             f"--user-data-dir={self.profile}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        address = None
        assert self.process.stderr is not None
        for line in self.process.stderr:
            found = re.search(r"DevTools listening on (ws://\S+)", line)
            if found:
                address = found[1]
                break
        if address is None:
            raise RuntimeError("Chromium did not say where its DevTools listen")
        self.socket = connect(address, max_size=None, compression=None)
        self.ids = itertools.count(1)

    def call(self, method: str, session: str | None = None, **params):
        message = {"id": next(self.ids), "method": method, "params": params}
        if session is not None:
            message["sessionId"] = session
        self.socket.send(json.dumps(message))
        while True:  # no domain is enabled, so little but the answers comes
            answer = json.loads(self.socket.recv())
            if answer.get("id") == message["id"]:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]

    def new_page(self, width: int = 1400, height: int = 1000) -> Page:
        target = self.call("Target.createTarget", url="about:blank", width=width, height=height, newWindow=True)["targetId"]
        session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        return Page(self, target, session)

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except Exception:
            pass
        self.socket.close()
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def _is_function(source: str) -> bool:
    s = source.strip()
    return s.startswith(("function", "async")) or bool(re.match(r"\(?[\w\s,\[\]{}]*\)?\s*=>", s))


class Page:
    def __init__(self, browser: Browser, target: str, session: str):
        self.browser, self.target, self.session = browser, target, session

    def goto(self, url: str) -> None:
        self.browser.call("Page.navigate", self.session, url=url)
        deadline = time.monotonic() + 30
        while True:  # the page before it may still answer, or none while it changes
            try:
                if self.evaluate("document.readyState === 'complete' && location.href !== 'about:blank'"):
                    return
            except RuntimeError:
                pass
            if time.monotonic() > deadline:
                raise TimeoutError(f"{url} did not load within 30 s")
            time.sleep(0.02)

    def evaluate(self, source: str, arg=None):
        expression = f"({source})({json.dumps(arg)})" if _is_function(source) else source
        result = self.browser.call("Runtime.evaluate", self.session, expression=expression,
                                   awaitPromise=True, returnByValue=True)
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            raise RuntimeError(details.get("exception", {}).get("description") or details.get("text"))
        return result["result"].get("value")

    def wait_for_function(self, source: str, arg=None, timeout: float = 30_000, polling: float = 16) -> None:
        check = source if _is_function(source) else f"() => ({source})"
        t0 = time.monotonic()
        ok = self.evaluate(f"""(arg) => new Promise((done) => {{
            const check = {check}, t0 = performance.now();
            const tick = () => {{
                let v = false;
                try {{ v = check(arg); }} catch (e) {{}}
                if (v) done(true);
                else if (performance.now() - t0 > {timeout}) done(false);
                else setTimeout(tick, {polling});
            }};
            tick();
        }})""", arg)
        if not ok:
            raise TimeoutError(f"not true within {timeout / 1000:.0f} s ({time.monotonic() - t0:.1f} s): {source}")

    def close(self) -> None:
        self.browser.call("Target.closeTarget", targetId=self.target)
