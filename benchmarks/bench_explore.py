"""``pamleg explore``'s API: response times over HTTP on loopback, against their targets.

Starts the server in this process on a free port, warms every endpoint, then
times ``repeat`` requests of each (wall clock from request to the whole JSON
answer read, one connection per request as the page's fetch may use):

* a posture query (``ellipse-to-joint``, ``stiffness``, ``geometry``,
  ``realisable`` at one posture): target < 20 ms each;
* a full take-off plan (``plan``, 201 samples): target < 100 ms;
* ``plan-view`` at a sample, the one request of the page's redraw after θe,
  beside the five requests the page made for it before (one after another).

Prints the median and the 90th percentile on the reference leg (and on the
biarticular leg, a muscle set); never fails on time.  Exit 1 only if an
answer differs from the command line's ``--json`` (checked once per endpoint;
``plan-view`` against the plan's numbers to its rounding, 5e-6).

With Playwright and Debian's chromium installed, it also times the page
itself: from a slider moved to every view redrawn (the page's own
``data-update-ms``, with its parts ``data-fetch-ms``, until every answer is
in, and ``data-draw-ms``), for the take-off time (posture queries only) and
for θe (a new plan); the target is 100 ms.  ``--before SRC`` also serves an
earlier pamleg's page and API (an exported commit's ``src``, e.g. ``git
archive 2fe7243 src | tar -x -C /tmp/before``, then ``--before
/tmp/before/src``) from its own process, the two pages taking turns so that
both see the same load.

Usage: ``python benchmarks/bench_explore.py [--repeat N] [--before SRC]``
"""

from __future__ import annotations

import argparse
import contextlib
import http.client
import io
import json
import math
import os
import re
import statistics
import subprocess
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
    ("plan-view (the page's redraw)", "plan-view", {**ELLIPSE, "sample": "100"}, 100.0),
]
#: The requests the page made for one theta_e change before /api/plan-view: the plan and,
#: at its sample, the target, the drawing, the realisable grid, the planned pressures.
BEFORE_REDRAW = [("plan", ELLIPSE), ("ellipse-to-joint", {**ELLIPSE, **POSTURE,
                                                          "ignore_limits": "1"}),
                 ("geometry", POSTURE), ("realisable", {**POSTURE, "scale": "0.116"}),
                 ("stiffness", {**POSTURE, "pressure": "knee=0.3", "ignore_limits": "1"})]


def _get(port: int, path: str) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=300)  # a cold JIT cache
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
    p.add_argument("--before", metavar="SRC",
                   help="also time the page of an earlier pamleg's src folder (an exported "
                        "commit's src), served by its own process, in turns with this one")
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
                if not _same_as_cli(endpoint, query, leg, json.loads(body)):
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
            times = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                for endpoint, query in BEFORE_REDRAW:
                    _get(port, f"/api/{endpoint}?{urlencode({**query, 'leg': leg})}")
                times.append((time.perf_counter() - t0) * 1e3)
            med, p90 = statistics.median(times), statistics.quantiles(times, n=10)[-1]
            print(f"  {'the 5 requests plan-view replaces':30s} {med:7.2f} / {p90:7.2f} ms  "
                  "(one after another)")
        urls = {"now": server.url}
        if args.before:
            proc, urls["before"] = _before_server(args.before)
        try:
            _page_times(urls, args.repeat)
        finally:
            if args.before:
                proc.terminate()
                proc.wait(60)
    finally:
        server.shutdown()
        server.server_close()
    return 1 if bad else 0


def _same_as_cli(endpoint: str, query: dict[str, str], leg: str, body: dict) -> bool:
    """The answer against the command line: equal, or for plan-view the plan's numbers."""
    if endpoint == "geometry":
        return True
    if endpoint != "plan-view":
        return body == _cli(endpoint, query, leg)
    plan = _cli("plan", {k: v for k, v in query.items() if k != "sample"}, leg)
    pairs = [(body["t"], plan["t"]), (body["error"], plan["error"])]
    pairs += [(body["pressures"][m], plan["pressures"][m]) for m in plan["pressures"]]
    return all(y is None if x is None else math.isclose(x, y, rel_tol=5e-6, abs_tol=1e-300)
               for xs, ys in pairs for x, y in zip(xs, ys, strict=True))


#: The page's sliders timed: (label, selector, value of change k).
SLIDERS = (("take-off time slider", "#time", lambda k: str(10 + 3 * k % 180)),
           ("theta_e slider (new plan)", "#theta-range", lambda k: str(40 + k % 100)))


def _before_server(src: str) -> tuple[subprocess.Popen, str]:
    """``pamleg explore`` of an earlier source folder, in its own process: (process, url)."""
    if not os.path.isfile(os.path.join(src, "pamleg", "__init__.py")):
        raise SystemExit(f"--before {src}: no pamleg package there (give a src folder)")
    env = dict(os.environ, PYTHONPATH=src)
    code = ("import sys; from pamleg.cli import main; "
            "sys.exit(main(['explore', '--no-browser', '--port', '0']))")
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # its "interrupted" at the end
    line = proc.stdout.readline() if proc.stdout else ""
    m = re.search(r"(http://\S+/)", line)
    if m is None:
        proc.terminate()
        err = proc.communicate(timeout=60)[1]
        raise SystemExit(f"--before {src}: no address from pamleg explore: {line!r} {err}")
    return proc, m.group(1)


def _measure(page, selector: str, values: list[str]) -> list[tuple[float, float, float]]:
    """(update, fetch, draw) ms of each change; fetch and draw NaN where the page has none."""
    out = []
    for v in values:
        before = page.evaluate("Number(document.body.dataset.updates)")
        page.fill(selector, v)
        page.wait_for_function(f"Number(document.body.dataset.updates) > {before} && "
                               "document.body.dataset.busy === '0'", timeout=120000)
        d = page.evaluate("[document.body.dataset.updateMs, document.body.dataset.fetchMs, "
                          "document.body.dataset.drawMs]")
        out.append(tuple(float("nan") if x is None else float(x) for x in d))
    return out


def _stats(times: list[float]) -> tuple[float, float]:
    return statistics.median(times), statistics.quantiles(times, n=10)[-1]


def _page_times(urls: dict[str, str], repeat: int) -> None:
    """The page's redraw for each server of `urls` (label -> address), interleaved."""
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
        pages = {}
        for label, url in urls.items():
            page = browser.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
            page.goto(url)
            page.wait_for_function("document.body.dataset.busy === '0'", timeout=120000)
            pages[label] = page
        chunk = max(1, repeat // 5)  # servers take turns, `chunk` changes at a time
        results: dict[tuple[str, str], list] = {}
        for name, selector, value in SLIDERS:
            for start in range(0, repeat, chunk):
                values = [value(k) for k in range(start, min(repeat, start + chunk))]
                for label, page in pages.items():
                    results.setdefault((label, name), []).extend(_measure(page, selector, values))
        print(f"page (1280x800, reference leg): median / p90 of {repeat} changes (< 100 ms); "
              "fetch = answers in, draw = views redrawn")
        for (label, name), rows in results.items():
            med, p90 = _stats([r[0] for r in rows])
            verdict = "ok" if p90 < 100 else "SLOWER than the target"
            parts = ""
            if not math.isnan(rows[0][1]):
                (fm, fp), (dm, dp) = _stats([r[1] for r in rows]), _stats([r[2] for r in rows])
                parts = f"; fetch {fm:.1f} / {fp:.1f}, draw {dm:.1f} / {dp:.1f}"
            print(f"  {label:7s} {name:28s} {med:7.2f} / {p90:7.2f} ms  (< 100 ms: {verdict})"
                  f"{parts}")
        browser.close()


if __name__ == "__main__":
    sys.exit(main())
