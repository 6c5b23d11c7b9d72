"""The web page (web/dist, built by scripts/build-web.sh) in Debian's headless Chromium on
its own SwiftShader WebGPU adapter, driven by Playwright: batches with every end condition,
knot spacing and dim 1-4 dropped on it as JSON; its verdict against the wasm f64
reference; its samples (NPY bytes) against `hermite eval` of the same file on lavapipe; its
canvas against `hermite render` of the same file; a bad file's one-line error; no console
error; and the page without WebGPU still checking and drawing on the CPU. No adapter fails
these tests; nothing is skipped.

Needs HERMITE_BIN (the command, default target/debug/hermite) and CHROMIUM (default
/usr/bin/chromium)."""

import base64
import functools
import http.server
import io
import json
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[2]
DIST = ROOT / "web" / "dist"
HERMITE = os.environ.get("HERMITE_BIN", str(ROOT / "target" / "debug" / "hermite"))
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
# Headless WebGPU on SwiftShader needs all of these; the rest keep Chromium off the network.
FLAGS = [
    "--headless=new", "--no-sandbox", "--enable-features=Vulkan", "--use-vulkan=swiftshader",
    "--use-angle=swiftshader", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run", "--disable-quic",
]
SIZE = (480, 360)
SAMPLES = 3
# tests/render.rs's agreement measure: a pixel differs when a channel differs by more than
# a quarter of full scale; stroked pixels are those not white in either picture.
THRESHOLD = 64
F32_TOLERANCE = 4e-6

ENDS = ["natural", "clamped", "not-a-knot", "periodic", "catmull-rom", "tangents", "pchip",
        "akima", "makima", "pair"]
KNOTS = ["uniform", "chordal", "centripetal", "explicit"]


def batch(dim, splines, seed):
    """Every end condition x knot spacing, 2 to 8 points (3 for periodic), coordinates in
    [-1, 1] around an offset."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(splines):
        end, knots = ENDS[i % len(ENDS)], KNOTS[(i // len(ENDS)) % len(KNOTS)]
        n = int(rng.integers(3 if end in ("periodic", "not-a-knot") else 2, 9))
        points = (rng.uniform(-2, 2, dim) + rng.uniform(-1, 1, (n, dim))).round(6)
        s = {"points": points.tolist()}
        vec = lambda: rng.uniform(-1, 1, dim).round(6).tolist()
        if end == "clamped":
            s.update(end="clamped", start_tangent=vec(), end_tangent=vec())
        elif end == "tangents":
            s["tangents"] = [vec() for _ in range(n)]
        elif end == "pair":
            s["end"] = ["natural", {"first": vec()}]
        else:
            s["end"] = end
        if knots == "explicit":
            count = n + (end == "periodic")
            s["knots"] = np.cumsum(rng.uniform(0.25, 2, count)).round(6).tolist()
        else:
            s["knots"] = knots
        out.append(s)
    return {"splines": out}


@pytest.fixture(scope="module")
def server():
    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *args):
            pass

    handler = functools.partial(Quiet, directory=str(DIST))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/index.html"
    httpd.shutdown()


@pytest.fixture(scope="module")
def playwright():
    assert (DIST / "hermite_web_bg.wasm").exists(), "build the page: scripts/build-web.sh"
    with sync_playwright() as p:
        yield p


def launch(playwright, webgpu):
    args = FLAGS + (["--enable-unsafe-webgpu"] if webgpu else [])
    return playwright.chromium.launch(executable_path=CHROMIUM, args=args, headless=True)


@pytest.fixture(scope="module")
def browser(playwright):
    b = launch(playwright, True)
    yield b
    b.close()


class Page:
    """One page load, with every console error and uncaught exception it raised."""

    def __init__(self, browser, url, query):
        self.page = browser.new_page(viewport={"width": 1000, "height": 1400})
        self.errors = []
        self.page.on("console", lambda m: m.type == "error" and self.errors.append(m.text))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(f"{url}?size={SIZE[0]}x{SIZE[1]}&samples={SAMPLES}&{query}")
        self.wait()

    def wait(self):
        self.page.wait_for_function(
            "window.hermite && ['ready', 'done', 'error'].includes(window.hermite.state)",
            timeout=120_000)
        return self.page.evaluate("window.hermite")

    def drop(self, path):
        self.page.evaluate("window.hermite.state = 'dropping'")
        self.page.set_input_files("#file", str(path))
        return self.wait()

    def npy(self):
        b64 = self.page.evaluate("""() => {
            const b = window.hermite.npy(); let s = '';
            for (let i = 0; i < b.length; i += 0x8000)
                s += String.fromCharCode.apply(null, b.subarray(i, i + 0x8000));
            return btoa(s); }""")
        return np.load(io.BytesIO(base64.b64decode(b64)))

    def canvas(self):
        box = self.page.evaluate("""() => { const c = document.querySelector('canvas');
            const r = c.getBoundingClientRect();
            return {x: r.left + c.clientLeft, y: r.top + c.clientTop, width: c.width, height: c.height}; }""")
        png = self.page.screenshot(clip=box)
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))


def agreement(a, b):
    assert a.shape == b.shape, (a.shape, b.shape)
    stroked = ((a[..., :3] < 250).any(-1) | (b[..., :3] < 250).any(-1)).sum()
    bad = (np.abs(a.astype(int) - b.astype(int)) > THRESHOLD).any(-1).sum()
    assert stroked > 0, "nothing drawn"
    return 1 - bad / stroked, int(stroked)


def hermite(*args):
    return subprocess.run([HERMITE, "--quiet", *args], capture_output=True, text=True)


def test_the_adapter_is_found(server, browser):
    p = Page(browser, server, "run=0")
    h = p.wait()
    assert h["webgpu"], f"Chromium found no WebGPU adapter: {p.page.inner_text('#webgpu')}"
    print("adapter:", h["adapter"])
    assert p.errors == []


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_a_dropped_batch_agrees_with_the_command(server, browser, tmp_path, dim):
    path = tmp_path / f"batch{dim}.json"
    path.write_text(json.dumps(batch(dim, 2400, 100 + dim)))
    p = Page(browser, server, "run=0")
    h = p.drop(path)
    assert h["state"] == "done", h.get("error")
    r = h["report"]
    print({k: r[k] for k in ("samples", "max_rel", "failures", "evaluate_s", "draw_s")})
    assert r["backend"] == "gpu" and r["passed"] and r["failures"] == 0
    assert r["compared"] == r["samples"] > 0

    # The samples against `hermite eval` of the same file on lavapipe, within 4e-6 of each
    # segment's scale (here the largest coordinate among the segment's samples, which is
    # at most the scale `hermite check` uses: a stricter test).
    out = tmp_path / "eval.npy"
    e = hermite("eval", str(path), "-o", str(out), "--samples", str(SAMPLES), "--backend", "gpu")
    assert e.returncode == 0, e.stderr
    want, offsets = np.load(out), np.load(tmp_path / "eval.offsets.npy")
    got = p.npy()
    assert got.shape == want.shape
    scale = np.empty(len(want))
    ends = list(offsets[1:]) + [len(want)]
    for a, b in zip(offsets, ends):
        m = np.abs(want[a:b]).max(-1)
        local = np.empty(b - a)
        for k in range(0, b - a - 1, SAMPLES):
            local[k:k + SAMPLES] = m[k:k + SAMPLES + 1].max()
        local[-1] = m[-2:].max()
        scale[a:b] = local
    err = np.abs(got.astype(np.float64) - want).max(-1) / np.maximum(scale, 1e-30)
    assert err.max() <= F32_TOLERANCE, f"page vs hermite eval: {err.max():.2e}"

    # The canvas against `hermite render` of the same file, by triangles as the page draws.
    png = tmp_path / "render.png"
    e = hermite("render", str(path), "-o", str(png), "--size", f"{SIZE[0]}x{SIZE[1]}",
                "--samples", str(SAMPLES), "--raster", "triangles")
    assert e.returncode == 0, e.stderr
    share, stroked = agreement(p.canvas(), np.asarray(Image.open(png).convert("RGBA")))
    print(f"dim {dim}: canvas agrees with hermite render on {share:.4f} of {stroked} pixels")
    assert share >= 0.99
    assert p.errors == []


def test_a_bad_file_shows_its_one_line_error(server, browser, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"splines": [{"points": [[0, 0], [1, 1]]}, {"points": [[0, 0]]}]}')
    e = hermite("eval", str(bad), "-o", str(tmp_path / "x.npy"))
    assert e.returncode == 2
    p = Page(browser, server, "splines=50")
    h = p.drop(bad)
    shown = p.page.inner_text("#error")
    assert h["state"] == "error" and shown == h["error"]
    assert "\n" not in shown and len(shown) < 200
    # The command's line, the file named as the page knows it.
    assert shown == e.stderr.strip().removeprefix("hermite: ").replace(str(bad), "bad.json")
    assert p.errors == []


def test_the_generated_benchmark_animates(server, browser):
    p = Page(browser, server, "batch=bench&splines=300&points=16&frames=8")
    h = p.wait()
    assert h["state"] == "done", h.get("error")
    assert h["report"]["passed"] and h["report"]["samples"] == 300 * 15 * SAMPLES + 300
    f = h["frames"]
    print("frames:", f)
    for key in ("backend", "device", "splines", "points", "samples_per_segment", "dim",
                "samples", "solve_s", "fps", "frame_s", "samples_per_s"):
        assert key in f
    assert f["frames"] == 8 and f["fps"] > 0
    assert p.errors == []


def test_without_webgpu_the_cpu_checks_and_draws(server, playwright, tmp_path):
    b = launch(playwright, False)
    try:
        path = tmp_path / "batch.json"
        path.write_text(json.dumps(batch(2, 600, 7)))
        p = Page(b, server, "run=0")
        h = p.drop(path)
        assert not h["webgpu"]
        assert p.page.inner_text("#webgpu").startswith("No WebGPU")
        assert h["state"] == "done", h.get("error")
        r = h["report"]
        assert r["backend"] == "cpu" and r["passed"] and r["compared"] == r["samples"] > 0
        # Drawn: the exact Béziers on a 2-D canvas cover about what `hermite render` does.
        png = tmp_path / "render.png"
        e = hermite("render", str(path), "-o", str(png), "--size", f"{SIZE[0]}x{SIZE[1]}")
        assert e.returncode == 0, e.stderr
        share, stroked = agreement(p.canvas(), np.asarray(Image.open(png).convert("RGBA")))
        print(f"2-D canvas: agrees with hermite render on {share:.4f} of {stroked} pixels")
        assert share > 0.9
        assert p.errors == []
    finally:
        b.close()
