// The page: reads its settings from the form (or the URL: ?batch=mixed&dim=3&splines=3000
// &samples=8&seed=7&size=640x480&webgpu=0&frames=60), drives the wasm side (hermite_web.js)
// and shows what it reports. `window.hermite` holds the last report, the frames' result
// and the samples as NPY bytes, for whoever drives the page (the browser tests).
import init, { Page } from "./hermite_web.js";

const $ = (id) => document.getElementById(id);
const url = new URLSearchParams(location.search);
const form = $("controls");
for (const [k, v] of url) if (form.elements[k]) form.elements[k].value = v;
let canvas = $("canvas");
const size = (url.get("size") || "").match(/^(\d+)x(\d+)$/);
if (size) [canvas.width, canvas.height] = [+size[1], +size[2]];
canvas.style.width = canvas.width + "px";
canvas.style.height = canvas.height + "px";

const hermite = (window.hermite = { state: "loading" });
let page;

function settings() {
  const f = form.elements;
  return {
    batch: f.batch.value, dim: +f.dim.value, splines: +f.splines.value,
    points: +f.points.value, samples: +f.samples.value, seed: +f.seed.value,
  };
}

function fail(e) {
  const line = String(e && e.message ? e.message : e).split("\n")[0];
  $("error").textContent = line;
  hermite.error = line;
  hermite.state = "error";
}

const ms = (s) => (s * 1e3).toFixed(1) + " ms";
const rate = (r) => (r / 1e6).toFixed(1) + " M samples/s";

// Without WebGPU the exact Béziers are drawn on a 2-D canvas.
function draw2d() {
  let ctx = canvas.getContext("2d");
  if (!ctx) {
    // A WebGPU context that failed after it was made holds the canvas: draw on a fresh one.
    const fresh = canvas.cloneNode();
    canvas.replaceWith(fresh);
    canvas = fresh;
    ctx = canvas.getContext("2d");
  }
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const b = page.beziers();
  const { width, strokes } = JSON.parse(page.strokes());
  ctx.lineWidth = width;
  ctx.lineCap = ctx.lineJoin = "round";
  let i = 0;
  for (const [segments, colour] of strokes) {
    ctx.strokeStyle = colour;
    ctx.beginPath();
    ctx.moveTo(b[i], b[i + 1]);
    for (let k = 0; k < segments; k++, i += 8) {
      ctx.bezierCurveTo(b[i + 2], b[i + 3], b[i + 4], b[i + 5], b[i + 6], b[i + 7]);
    }
    ctx.stroke();
  }
}

function show(r) {
  const rows = [
    ["backend", r.backend + (r.adapter ? ": " + hermite.adapter.name : " (wasm)")],
    ["batch", `${r.splines} splines, ${r.points} points, dim ${r.dim}, ${r.samples} samples`],
    ["solve (f64, wasm)", ms(r.solve_s)],
  ];
  if (r.backend === "gpu") {
    rows.push(["pack and upload", ms(r.upload_s)]);
    rows.push(["kernel (submit to done)", ms(r.kernel_wall_s)]);
    rows.push(["evaluate", `${ms(r.evaluate_s)}, ${rate(r.evaluate_samples_per_s)}`]);
    rows.push(["draw", ms(r.draw_s)]);
    rows.push(["read back", ms(r.readback_s)]);
  } else {
    rows.push(["evaluate (f32 CPU twin)", `${ms(r.evaluate_s)}, ${rate(r.evaluate_samples_per_s)}`]);
    rows.push(["draw (2-D canvas)", ms(r.draw_s)]);
  }
  rows.push(["verify (f64 reference)", ms(r.verify_s)]);
  rows.push(["end to end", `${ms(r.end_to_end_s)}, ${rate(r.end_to_end_samples_per_s)}`]);
  $("timings").replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement("tr");
    for (const t of [k, v]) tr.appendChild(document.createElement("td")).textContent = t;
    return tr;
  }));
  const v = $("verdict");
  v.className = r.passed ? "pass" : "fail";
  v.textContent = `${r.passed ? "PASS" : "FAIL"}: ${r.compared} samples against the f64 reference, ` +
    `max relative error ${r.max_rel.toExponential(2)} (tolerance ${r.tolerance.toExponential(0)}), ` +
    `${r.failures} outside`;
}

async function run(load) {
  $("error").textContent = "";
  hermite.state = "running";
  try {
    load();
    const report = JSON.parse(await page.run());
    if (report.backend === "cpu") {
      const t = performance.now();
      draw2d();
      report.draw_s = (performance.now() - t) / 1e3;
    }
    hermite.report = report;
    hermite.npy = () => page.samples_npy();
    show(report);
    hermite.state = "done";
  } catch (e) {
    fail(e);
  }
}

const generate = () => {
  const s = settings();
  page.generate(s.batch, s.dim, s.splines, s.points, BigInt(s.seed), s.samples);
};

async function dropped(file) {
  const text = await file.text();
  await run(() => page.parse(file.name, text, settings().samples));
}

// The animated benchmark: each frame moves the points, solves, evaluates and draws.
async function animate(frames) {
  hermite.state = "animating";
  const times = [];
  const steps = [];
  const start = performance.now();
  for (let i = 0; i < frames; i++) {
    await new Promise(requestAnimationFrame);
    const t0 = performance.now();
    const f = JSON.parse(await page.frame(i / 30));
    if (hermite.report.backend === "cpu") draw2d();
    times.push((performance.now() - t0) / 1e3);
    steps.push(f);
    const fps = (times.length / ((performance.now() - start) / 1e3)).toFixed(1);
    $("fps").textContent = `${fps} frames per second (${times.length} frames)`;
  }
  const median = (a) => [...a].sort((x, y) => x - y)[a.length >> 1];
  const r = hermite.report;
  const seconds = (performance.now() - start) / 1e3;
  const frame = median(times);
  const solve = median(steps.map((f) => f.solve_s));
  const evaluate = median(steps.map((f) => f.evaluate_submit_s));
  const device = median(steps.map((f) => f.draw_and_device_s ?? 0));
  hermite.frames = {
    backend: r.backend, hermite_version: r.hermite_version,
    device: r.adapter ? hermite.adapter.name : "wasm (one thread)",
    splines: r.splines, points: r.points, samples_per_segment: r.samples_per_segment,
    dim: r.dim, samples: r.samples, output_bytes: r.output_bytes,
    frames, fps: frames / seconds, frame_s: frame,
    solve_s: solve, solve_knots_per_s: r.points / solve,
    evaluate_submit_s: evaluate, draw_and_device_s: device,
    samples_per_s: r.samples / frame,
    solve_fraction_of_frame: solve / frame,
  };
  $("result").textContent = JSON.stringify(hermite.frames, null, 1);
  hermite.state = "done";
}

try {
  await init();
  page = await Page.open(canvas, url.get("webgpu") !== "0");
  const why = page.no_webgpu();
  $("webgpu").textContent = why
    ? `No WebGPU (${why}): solving, evaluating and checking on the CPU in wasm, drawn on a 2-D canvas.`
    : "";
  hermite.webgpu = !why;
  const adapter = JSON.parse(page.adapter());
  if (adapter && !adapter.name && navigator.gpu) {
    // wgpu leaves the name empty on the web: the browser's own words for the adapter.
    const info = (await navigator.gpu.requestAdapter())?.info;
    if (info) adapter.name = [info.vendor, info.architecture, info.description].filter(Boolean).join(" ");
  }
  hermite.adapter = adapter;
  if (adapter) $("adapter").textContent = JSON.stringify(adapter, null, 1);
  form.onsubmit = (e) => { e.preventDefault(); run(generate); };
  $("file").onchange = (e) => e.target.files[0] && dropped(e.target.files[0]);
  const drop = $("drop");
  drop.ondragover = (e) => { e.preventDefault(); drop.classList.add("over"); };
  drop.ondragleave = () => drop.classList.remove("over");
  drop.ondrop = (e) => {
    e.preventDefault();
    drop.classList.remove("over");
    if (e.dataTransfer.files[0]) dropped(e.dataTransfer.files[0]);
  };
  $("animate").onclick = () => animate(+(url.get("frames") || 120));
  hermite.state = "ready";
  if (url.get("run") !== "0") await run(generate);
  if (url.get("frames") && hermite.state === "done") await animate(+url.get("frames"));
} catch (e) {
  fail(e);
}
