"""Runs the built page (web/dist) once in headless Chromium on its SwiftShader WebGPU adapter
(or without WebGPU: --no-webgpu) and prints its report and, with frames=N in the query,
the animated benchmark's result, as JSON lines:

    python web/bench.py "batch=bench&splines=1000&points=16&samples=8&frames=20"
"""

import functools
import http.server
import json
import sys
import threading

from playwright.sync_api import sync_playwright

sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent / "tests"))
from test_page import CHROMIUM, DIST, FLAGS  # noqa: E402


def main():
    query = next((a for a in sys.argv[1:] if not a.startswith("--")), "")
    webgpu = "--no-webgpu" not in sys.argv

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    httpd = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(Quiet, directory=str(DIST)))
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    args = FLAGS + (["--enable-unsafe-webgpu"] if webgpu else [])
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=args, headless=True)
        page = b.new_page(viewport={"width": 1000, "height": 1400})
        page.goto(f"http://127.0.0.1:{httpd.server_address[1]}/index.html?{query}")
        page.wait_for_function(
            "window.hermite && ['done', 'error'].includes(window.hermite.state)"
            " && (!new URLSearchParams(location.search).get('frames') || window.hermite.frames"
            " || window.hermite.state === 'error')", timeout=600_000)
        h = page.evaluate("window.hermite")
        if h.get("error"):
            sys.exit(f"the page: {h['error']}")
        print(json.dumps({**h["report"], "adapter": h["adapter"] and h["adapter"]["name"]}))
        if h.get("frames"):
            print(json.dumps(h["frames"]))
        if "--screenshot" in sys.argv:
            page.screenshot(path=sys.argv[sys.argv.index("--screenshot") + 1], full_page=True)
        b.close()
    httpd.shutdown()


main()
