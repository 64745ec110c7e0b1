"""``pamleg explore``'s API: response times over HTTP on loopback, against their targets.

Starts the server in this process on a free port, warms every endpoint, then
times ``repeat`` requests of each (wall clock from request to the whole JSON
answer read, one connection per request as the page's fetch may use):

* a posture query (``ellipse-to-joint``, ``stiffness``, ``geometry``,
  ``realisable`` at one posture): target < 20 ms each;
* a full take-off plan (``plan``, 201 samples): target < 100 ms.

Prints the median and the 90th percentile on the reference leg (and on the
biarticular leg, a muscle set); never fails on time.  Exit 1 only if an
answer differs from the command line's ``--json`` (checked once per endpoint).

With Playwright and Debian's chromium installed, it also times the page
itself: from a slider moved to every view redrawn (the page's own
``data-update-ms``), for the take-off time (posture queries only) and for
θe (a new plan, then the posture queries); the target is 100 ms.

Usage: ``python benchmarks/bench_explore.py [--repeat N]``
"""

from __future__ import annotations

import argparse
import contextlib
import http.client
import io
import json
import statistics
import sys
import threading
import time
from urllib.parse import urlencode

from pamleg.cli import COMMAND_SET
from pamleg.cli import main as cli_main
from pamleg.server import Api, make_server

POSTURE = {"knee_deg": "-60", "hip_deg": "30"}
ELLIPSE = {"a": "0.15", "b": "0.09", "theta_e_deg": "90"}
#: (label, endpoint, query, target in ms)
QUERIES = [
    ("posture: ellipse-to-joint", "ellipse-to-joint", {**ELLIPSE, **POSTURE}, 20.0),
    ("posture: stiffness", "stiffness", {**POSTURE, "pressure": "knee=0.3"}, 20.0),
    ("posture: geometry (drawing)", "geometry", POSTURE, 20.0),
    ("posture: realisable", "realisable", {**POSTURE, "scale": "0.116"}, 20.0),
    ("take-off plan (201 samples)", "plan", ELLIPSE, 100.0),
]


def _get(port: int, path: str) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
    try:
        conn.request("GET", path)
        r = conn.getresponse()
        return r.status, r.read()
    finally:
        conn.close()


def _cli(endpoint: str, query: dict[str, str], leg: str) -> dict:
    argv = [endpoint, "--leg", leg, "--json"] + [f"--{k.replace('_', '-')}={v}"
                                                for k, v in query.items()]
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        assert cli_main(argv) == 0
    return json.loads(out.getvalue())


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=50, help="requests per endpoint (default 50)")
    args = p.parse_args(argv)
    server = make_server(Api(COMMAND_SET), "127.0.0.1", 0)
    port = server.server_address[1]
    threading.Thread(target=server.serve_forever, daemon=True).start()
    bad = 0
    try:
        for leg in ("reference", "biarticular"):
            print(f"leg {leg}: median / p90 of {args.repeat} requests (target)")
            for label, endpoint, query, target in QUERIES:
                path = f"/api/{endpoint}?{urlencode({**query, 'leg': leg})}"
                status, body = _get(port, path)  # warm-up (and the JIT's compile)
                if status != 200:
                    print(f"  {label}: HTTP {status} {body[:200]!r}")
                    bad += 1
                    continue
                if endpoint != "geometry" and json.loads(body) != _cli(endpoint, query, leg):
                    print(f"  {label}: the answer differs from pamleg {endpoint} --json")
                    bad += 1
                times = []
                for _ in range(args.repeat):
                    t0 = time.perf_counter()
                    _get(port, path)
                    times.append((time.perf_counter() - t0) * 1e3)
                med = statistics.median(times)
                p90 = statistics.quantiles(times, n=10)[-1]
                verdict = "ok" if p90 < target else "SLOWER than the target"
                print(f"  {label:30s} {med:7.2f} / {p90:7.2f} ms  (< {target:g} ms: {verdict})")
        _page_times(server.url, args.repeat)
    finally:
        server.shutdown()
        server.server_close()
    return 1 if bad else 0


def _page_times(url: str, repeat: int) -> None:
    import shutil

    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        print("page: playwright not installed, skipped")
        return
    chromium = shutil.which("chromium")
    if chromium is None:
        print("page: chromium not installed, skipped")
        return
    flags = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=flags)
        page = browser.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
        page.goto(url)
        page.wait_for_function("document.body.dataset.busy === '0'", timeout=30000)
        print(f"page (1280x800, reference leg): median / p90 of {repeat} changes (< 100 ms)")
        for label, selector, values in (
                ("take-off time slider", "#time", [str(10 + 3 * i % 180) for i in range(repeat)]),
                ("theta_e slider (new plan)", "#theta-range",
                 [str(40 + i % 100) for i in range(repeat)])):
            times = []
            for v in values:
                before = page.evaluate("Number(document.body.dataset.updates)")
                page.fill(selector, v)
                page.wait_for_function(f"Number(document.body.dataset.updates) > {before} && "
                                       "document.body.dataset.busy === '0'", timeout=30000)
                times.append(float(page.evaluate("document.body.dataset.updateMs")))
            med, p90 = statistics.median(times), statistics.quantiles(times, n=10)[-1]
            verdict = "ok" if p90 < 100 else "SLOWER than the target"
            print(f"  {label:30s} {med:7.2f} / {p90:7.2f} ms  (< 100 ms: {verdict})")
        browser.close()


if __name__ == "__main__":
    sys.exit(main())
