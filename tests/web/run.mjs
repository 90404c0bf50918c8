#!/usr/bin/env node
// Drives Debian's Chromium (through playwright-core) against the built grasp-server serving
// static/, the way a person uses the page: recognize, edit affordances, import CSV, label.
//
// Usage: node run.mjs --server BUILD/grasp-server --static static --python /usr/bin/python3
//          --make-model tools/make_test_model.py --artifacts BUILD/web-artifacts
//          [--docs docs/screenshots] [--default-model BUILD/models/default] [--shared ../shared]
//          [--make-video BUILD/tests/make_test_video]
// Exits 0 when every check passed, 1 when one failed, 77 (ctest's SKIP_RETURN_CODE) when the
// browser or playwright-core cannot be had.
import { spawn, spawnSync } from "node:child_process";
import fs from "node:fs";
import net from "node:net";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { parseArgs } from "node:util";

import { ensureNpmPackage } from "../support/npm_package.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));
// Debian's Chromium; GRASP_CHROMIUM points elsewhere (or at nothing, to see the skip).
const kChromium = process.env.GRASP_CHROMIUM || "/usr/bin/chromium";
const kSkip = 77;
const kApiKey = "web-test-key";
const kTotalBudgetMs = 280_000;
const kCheckBudgetMs = 60_000;
const kWaitMs = 15_000;

const { values: args } = parseArgs({
  options: {
    server: { type: "string" },
    static: { type: "string" },
    python: { type: "string", default: "/usr/bin/python3" },
    "make-model": { type: "string" },
    artifacts: { type: "string" },
    docs: { type: "string" },
    "default-model": { type: "string" },
    shared: { type: "string" },
    "make-video": { type: "string" },
  },
});
for (const required of ["server", "static", "make-model", "artifacts"]) {
  if (!args[required]) {
    console.error(`run.mjs: --${required} is required`);
    process.exit(2);
  }
}

let temporary = null;  // the run's scratch directory, removed however the run ends

function skip(message) {
  console.log(`SKIP: ${message}`);
  if (temporary) fs.rmSync(temporary, { recursive: true, force: true });
  process.exit(kSkip);
}

// ---- What the run needs, or a clear skip ----

if (!fs.existsSync(kChromium)) {
  skip(`${kChromium} is not installed. \`make test\` installs it from tools/debian-packages-test.txt; ` +
    "or run: sudo apt-get install chromium");
}

const missing = ensureNpmPackage(here, "playwright-core");
if (missing) skip(missing);
const { chromium } = await import("playwright-core");

// ---- Processes, cleaned up however the run ends ----

const children = new Set();
temporary = fs.mkdtempSync(path.join(os.tmpdir(), "grasp-web-"));
let context = null;

function killChildren(signal) {
  for (const child of children) {
    if (child.exitCode === null && child.signalCode === null) child.kill(signal);
  }
}

async function cleanUp() {
  if (context) await Promise.race([context.close().catch(() => {}), sleep(5000)]);
  context = null;
  killChildren("SIGTERM");
  const deadline = Date.now() + 3000;
  while ([...children].some((c) => c.exitCode === null && c.signalCode === null) && Date.now() < deadline) {
    await sleep(50);
  }
  killChildren("SIGKILL");
  fs.rmSync(temporary, { recursive: true, force: true });
}

process.on("exit", () => killChildren("SIGKILL"));
for (const signal of ["SIGINT", "SIGTERM"]) {
  process.on(signal, async () => {
    console.log(`\nStopped by ${signal}.`);
    await cleanUp();
    process.exit(1);
  });
}
const watchdog = setTimeout(async () => {
  console.log(`FAIL: the whole run took over ${kTotalBudgetMs / 1000} s; stopping.`);
  await cleanUp();
  process.exit(1);
}, kTotalBudgetMs);

function sleep(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

function freePort() {
  return new Promise((resolve, reject) => {
    const server = net.createServer();
    server.on("error", reject);
    server.listen(0, "127.0.0.1", () => {
      const { port } = server.address();
      server.close(() => resolve(port));
    });
  });
}

fs.mkdirSync(args.artifacts, { recursive: true });
for (const old of fs.readdirSync(args.artifacts)) {
  if (old.startsWith("failed-")) fs.rmSync(path.join(args.artifacts, old));
}

// Starts the built binary as a user would and waits (bounded) until /health says 200.
async function startServer(name, models, waitMs, extra = []) {
  for (let attempt = 1; ; attempt++) {
    const port = await freePort();
    const logPath = path.join(args.artifacts, `server-${name}.log`);
    const log = fs.openSync(logPath, "w");
    const child = spawn(args.server, [
      "--host", "127.0.0.1", "--port", String(port), "--db", path.join(temporary, `${name}.db`),
      "--models", models, "--static", args.static, "--api-key", kApiKey, ...extra,
    ], { stdio: ["ignore", log, log] });
    children.add(child);
    const base = `http://127.0.0.1:${port}`;
    const deadline = Date.now() + waitMs;
    while (Date.now() < deadline && child.exitCode === null) {
      try {
        const response = await fetch(`${base}/health`, { signal: AbortSignal.timeout(1000) });
        if (response.status === 200) return { base, child, logPath };
      } catch {
        // not listening yet
      }
      await sleep(100);
    }
    const text = fs.readFileSync(logPath, "utf8");
    child.kill("SIGKILL");
    if (attempt < 3 && /cannot listen/.test(text)) continue;  // the port was taken meanwhile
    throw new Error(`the ${name} server did not become healthy within ${waitMs / 1000} s; ` +
      `its log (${logPath}) ends:\n${text.trim().split("\n").slice(-10).join("\n")}`);
  }
}

// ---- The API, called directly, to compare the page with ----

async function api(base, method, url, { body, headers = {}, key = false } = {}) {
  const response = await fetch(base + url, {
    method, body, signal: AbortSignal.timeout(kWaitMs),
    headers: { ...headers, ...(key ? { Authorization: `Bearer ${kApiKey}` } : {}) },
  });
  const text = await response.text();
  let json = null;
  try {
    json = JSON.parse(text);
  } catch {
    // not JSON (CSV, empty 204)
  }
  return { status: response.status, etag: response.headers.get("ETag"), json, text };
}

async function recognizeByApi(base, imagePath, object) {
  const form = new FormData();
  form.append("image", new Blob([fs.readFileSync(imagePath)]), path.basename(imagePath));
  form.append("object", object);
  const response = await api(base, "POST", "/v1/recognize", { body: form });
  assert(response.status === 200, `POST /v1/recognize answered ${response.status}: ${response.text}`);
  return response.json;
}

// ---- Checks ----

class CheckSkipped extends Error {}

function assert(condition, message) {
  if (!condition) throw new Error(message);
}

function argmax(values) {
  return Object.entries(values).reduce((best, entry) => (entry[1] > best[1] ? entry : best))[0];
}

async function screenshot(page, name, docsName) {
  await page.evaluate(() => document.activeElement && document.activeElement.blur());
  const file = path.join(args.artifacts, `${name}.png`);
  await page.screenshot({ path: file, fullPage: true });
  if (args.docs && docsName) {
    fs.mkdirSync(args.docs, { recursive: true });
    fs.copyFileSync(file, path.join(args.docs, `${docsName}.png`));
  }
}

// Waits until the page shows the answer for this image (a file name, or its start) and object.
async function waitForResult(page, { image, object, grasp = "" }) {
  await page.waitForFunction(([wantedImage, wantedObject, wantedGrasp]) => {
    const result = document.getElementById("result");
    const form = document.getElementById("recognize-form");
    return !result.hidden && result.dataset.object === wantedObject &&
      (result.dataset.image || "").startsWith(wantedImage) && !form.hasAttribute("aria-busy") &&
      (!wantedGrasp || document.getElementById("answer-id").textContent === wantedGrasp);
  }, [image, object, grasp], { timeout: kWaitMs }).catch(async () => {
    const shown = await page.evaluate(() => ({
      image: document.getElementById("result").dataset.image,
      object: document.getElementById("result").dataset.object,
      grasp: document.getElementById("answer-id").textContent,
      status: document.getElementById("recognize-status").textContent,
    }));
    throw new Error(`the page did not show the result for ${image} and object '${object}'` +
      (grasp ? ` with grasp ${grasp}` : "") + `; it shows ${JSON.stringify(shown)}`);
  });
}

// Every bar of the three charts against the API's answer for the same image and object.
async function expectBarsMatch(page, expected) {
  const charts = await page.evaluate(() => Object.fromEntries(
    ["classifier", "affordance", "fused"].map((name) => [name,
      [...document.querySelectorAll(`#chart-${name} li.bar`)].map((row) => ({
        grasp: row.dataset.grasp, p: Number(row.dataset.p),
        text: row.querySelector(".value").textContent,
        width: parseFloat(row.querySelector(".fill").style.width),
        winner: row.classList.contains("winner"),
      }))])));
  const labels = Object.keys(expected.fused);
  for (const [name, rows] of Object.entries(charts)) {
    const want = expected[name];
    assert(rows.length > 0 && rows.length <= labels.length && (labels.length > 8 || rows.length === labels.length),
      `${name} chart has ${rows.length} rows for ${labels.length} labels`);
    for (const row of rows) {
      assert(row.grasp in want, `${name} chart shows ${row.grasp}, which the API did not return`);
      assert(row.p === want[row.grasp],
        `${name} ${row.grasp}: bar holds ${row.p}, the API said ${want[row.grasp]}`);
      assert(row.text === want[row.grasp].toFixed(3),
        `${name} ${row.grasp}: bar reads ${row.text}, the API said ${want[row.grasp].toFixed(3)}`);
      assert(Math.abs(row.width - want[row.grasp] * 100) < 0.05,
        `${name} ${row.grasp}: bar is ${row.width}% long for p = ${want[row.grasp]}`);
    }
    const winners = rows.filter((row) => row.winner).map((row) => row.grasp);
    const top = Object.keys(want).filter((id) => want[id] === Math.max(...Object.values(want)));
    const marked = top.length === 1 ? top : [];  // a tie marks nothing
    assert(winners.join() === marked.join(),
      `${name} chart marks ${winners.join(",") || "nothing"} as highest, the API's highest is ${top.join(",")}`);
  }
  const order = charts.fused.map((row) => row.grasp);
  for (const name of ["classifier", "affordance"]) {
    assert(charts[name].map((row) => row.grasp).join() === order.join(),
      `${name} chart's rows are not in the fused chart's order`);
  }
  const answer = await page.textContent("#answer-id");
  assert(answer === expected.grasp, `the page's answer is ${answer}, the API's ${expected.grasp}`);
  const name = await page.textContent("#answer-name");
  assert(name === expected.grasp_name, `the answer reads '${name}', not '${expected.grasp_name}'`);
}

async function explanation(page) {
  return (await page.textContent("#explanation")).trim();
}

// A solid-colour PNG made by the browser itself, written where the checks can upload it.
async function colourPng(page, colour, name) {
  const base64 = await page.evaluate(async (fill) => {
    const canvas = document.createElement("canvas");
    canvas.width = 64;
    canvas.height = 48;
    const context = canvas.getContext("2d");
    context.fillStyle = fill;
    context.fillRect(0, 0, 64, 48);
    return canvas.toDataURL("image/png").split(",")[1];
  }, colour);
  const file = path.join(temporary, name);
  fs.writeFileSync(file, Buffer.from(base64, "base64"));
  return file;
}

// Hands a file to the page the way a drop or a paste does (a DataTransfer holding a File).
async function deliverFile(page, file, how) {
  await page.evaluate(async ([base64, name, kind]) => {
    const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
    const transfer = new DataTransfer();
    transfer.items.add(new File([bytes], name, { type: "image/png" }));
    if (kind === "drop") {
      const zone = document.getElementById("drop-zone");
      zone.dispatchEvent(new DragEvent("dragover", { dataTransfer: transfer, bubbles: true, cancelable: true }));
      zone.dispatchEvent(new DragEvent("drop", { dataTransfer: transfer, bubbles: true, cancelable: true }));
    } else {
      document.body.dispatchEvent(new ClipboardEvent("paste", { clipboardData: transfer, bubbles: true, cancelable: true }));
    }
  }, [fs.readFileSync(file).toString("base64"), path.basename(file), how]);
}

async function setObject(page, name) {
  await page.fill("#object", name);
  await page.dispatchEvent("#object", "change");
}

async function answerKeyPrompt(page) {
  await page.waitForSelector("#key-dialog[open]", { timeout: kWaitMs });
  await page.fill("#key-input", kApiKey);
  await page.press("#key-input", "Enter");
  await page.waitForSelector("#key-dialog:not([open])", { state: "attached", timeout: kWaitMs });
}

async function expectNoKeyPrompt(page) {
  assert(!(await page.isVisible("#key-dialog")), "the API key was asked for again");
}

async function openView(page, view) {
  await page.click(`nav a[href="#${view}"]`);
  await page.waitForSelector(`#view-${view}:not([hidden])`, { timeout: kWaitMs });
}

async function openObjectInEditor(page, name) {
  await openView(page, "affordances");
  if (await page.isVisible("#object-panel")) await page.click("#close-panel");
  await page.click(`#object-table button[data-object="${name}"]`);
  await page.waitForFunction((wanted) => document.getElementById("panel-title").textContent === wanted,
    name, { timeout: kWaitMs });
}

async function panelStatus(page, kind) {
  await page.waitForSelector(`#panel-status.${kind}`, { timeout: kWaitMs });
  return page.textContent("#panel-status");
}

// ---- The run ----

const shared = args.shared && fs.existsSync(path.join(args.shared, "data")) ? args.shared : null;
const apple = shared && path.join(shared, "data/images/apple_grasp.jpg");
const referenceCsv = shared && path.join(shared, "data/affordance/arr_gtr_varied_affordance.csv");
const results = { passed: 0, failed: 0, skipped: 0 };
const pageErrors = [];

async function check(page, name, body) {
  const started = Date.now();
  let timer;
  try {
    await Promise.race([body(), new Promise((_, reject) => {
      timer = setTimeout(() => reject(new Error(`took over ${kCheckBudgetMs / 1000} s`)), kCheckBudgetMs);
    })]);
    if (pageErrors.length) throw new Error(`the page threw: ${pageErrors.splice(0).join("; ")}`);
    results.passed += 1;
    console.log(`PASS ${name} (${((Date.now() - started) / 1000).toFixed(1)} s)`);
  } catch (error) {
    if (error instanceof CheckSkipped) {
      results.skipped += 1;
      console.log(`SKIP ${name}: ${error.message}`);
      return;
    }
    results.failed += 1;
    // Playwright's messages end in a long call log; the first lines say what went wrong.
    console.log(`FAIL ${name}: ${error.message.split("\n").slice(0, 3).join("\n     ")}`);
    if (page) {
      const file = path.join(args.artifacts, `failed-${name.replace(/\W+/g, "-").slice(0, 60)}.png`);
      await page.screenshot({ path: file, fullPage: true }).catch(() => {});
      console.log(`     screenshot: ${file}`);
    }
  } finally {
    clearTimeout(timer);
  }
}

async function newPage(base) {
  const page = await context.newPage();
  page.setDefaultTimeout(kWaitMs);
  page.on("pageerror", (error) => pageErrors.push(error.message));
  page.on("console", (message) => {
    if (message.type() === "error") fs.appendFileSync(path.join(args.artifacts, "console.log"), `${message.text()}\n`);
  });
  await page.goto(base + "/", { timeout: 2 * kWaitMs });
  await page.waitForSelector("body[data-ready=true]", { timeout: 2 * kWaitMs });
  return page;
}

async function main() {
  fs.writeFileSync(path.join(args.artifacts, "console.log"), "");
  const colourModel = path.join(temporary, "colour");
  const build = spawnSync(args.python, [args["make-model"], colourModel], { encoding: "utf8", timeout: 60_000 });
  if (build.status !== 0 && /No module named/.test(build.stderr || "")) {
    skip(`${args.python} cannot build the tiny test model (apt-get install python3-onnx python3-numpy): ` +
      build.stderr.trim().split("\n").pop());
  }
  assert(build.status === 0, `make_test_model.py failed: ${build.stderr || build.error}`);
  const server = await startServer("colour", colourModel, 30_000);
  console.log(`grasp-server on ${server.base} with the tiny colour model; Chromium ${kChromium}`);

  context = await chromium.launchPersistentContext(path.join(temporary, "profile"), {
    executablePath: kChromium,
    headless: true,
    viewport: { width: 1280, height: 900 },
    args: ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
      "--disable-component-update", "--disable-sync",
      // A synthetic camera, for the webcam check; it asks no one.
      "--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream"],
  });
  const page = await newPage(server.base);
  const base = server.base;
  const red = await colourPng(page, "#ff0000", "red.png");
  const blue = await colourPng(page, "#0000ff", "blue.png");
  const photo = apple || red;
  if (!apple) console.log("note: ../shared is absent: the checks upload a red PNG instead of apple_grasp.jpg");

  await check(page, "recognize: the bars show the API's numbers for an uploaded photo", async () => {
    await setObject(page, "apple");
    await page.setInputFiles("#file", photo);
    const expected = await recognizeByApi(base, photo, "apple");
    await waitForResult(page, { image: path.basename(photo), object: "apple", grasp: expected.grasp });
    await expectBarsMatch(page, expected);
    const words = await explanation(page);
    assert(words.includes(expected.grasp_name), `the explanation does not name the answer: '${words}'`);
    const classifierBest = argmax(expected.classifier);
    if (classifierBest !== expected.grasp) {
      assert(/moved .* above /.test(words), `the answer changed but the explanation says '${words}'`);
    }
    await screenshot(page, "recognize", "recognize");
  });

  await check(page, "recognize: a dropped red PNG is medium_wrap, a pasted blue one lateral_tripod", async () => {
    await setObject(page, "");
    await deliverFile(page, red, "drop");
    await waitForResult(page, { image: "red.png", object: "", grasp: "medium_wrap" });
    assert((await page.textContent("#image-name")).startsWith("red.png"), "the dropped file's name is not shown");
    await expectBarsMatch(page, await recognizeByApi(base, red, ""));
    const words = await explanation(page);
    assert(/No object was given/.test(words), `no object, yet the explanation says '${words}'`);
    await deliverFile(page, blue, "paste");
    await waitForResult(page, { image: "blue.png", object: "", grasp: "lateral_tripod" });
  });

  await check(page, "recognize: a webcam frame becomes the image", async () => {
    await page.click("#webcam-again");
    await page.waitForFunction(() => document.getElementById("webcam").readyState >= 2, null, { timeout: kWaitMs });
    await page.click("#take-frame");
    await page.waitForFunction(() => document.getElementById("image-name").textContent.startsWith("webcam-"),
      null, { timeout: kWaitMs });
    await waitForResult(page, { image: "webcam-", object: "" });
    assert(await page.isHidden("#webcam"), "the camera view is still shown after taking the frame");
  });

  await check(page, "recognize: the hand overlay follows the response's hand (stubbed hand, contract shape)", async () => {
    // The tiny model finds no hand; this feeds the page a `hand` in the shape the default model
    // sends, to check the drawing itself. The real model's check comes last.
    // An open right hand on the 64x48 image: wrist at the bottom, thumb to the left, four fingers up.
    const landmarks = [[32, 44, 0], [26, 40, 0], [21, 36, 0], [17, 32, 0], [14, 29, 0]];
    for (const [i, x] of [22, 29, 36, 43].entries()) {
      for (const step of [0, 1, 2, 3]) landmarks.push([x + (i - 1.5) * step, 28 - step * 5 - (i === 1 ? step : 0), 0]);
    }
    await page.route("**/v1/recognize", async (route) => {
      const response = await route.fetch();
      const body = await response.json();
      body.hand = { box: { x: 5, y: 4, width: 52, height: 40 }, score: 0.93, handedness: "right",
        handedness_score: 0.9, landmarks, world_landmarks: landmarks, hands_found: 2,
        selection: "the larger of 2 hands" };
      await route.fulfill({ response, json: body });
    });
    try {
      await setObject(page, "");
      await deliverFile(page, red, "drop");
      await waitForResult(page, { image: "red.png", object: "", grasp: "medium_wrap" });
      const drawn = await page.evaluate((points) => {
        const canvas = document.getElementById("scene");
        const scale = canvas.width / 64;
        const pixel = (x, y) => Array.from(canvas.getContext("2d").getImageData(Math.round(x * scale), Math.round(y * scale), 1, 1).data);
        return { count: canvas.dataset.landmarks, box: canvas.dataset.box,
          atPoint: pixel(points[12][0], points[12][1]), background: pixel(62, 46) };
      }, landmarks);
      assert(drawn.count === "21" && drawn.box === "drawn", `drew ${drawn.count} landmarks and box ${drawn.box}`);
      const [r, g, b] = drawn.atPoint;
      assert(r > 200 && g > 200 && b > 200, `no landmark dot at landmark 12 (pixel ${drawn.atPoint})`);
      assert(drawn.background[1] < 60, `the image is not drawn under the overlay (pixel ${drawn.background})`);
      const caption = await page.textContent("#hand-caption");
      assert(/right hand/.test(caption) && /2 hands found/.test(caption), `hand caption reads '${caption}'`);
      await screenshot(page, "recognize-overlay-stubbed");

      // Small hands: the overlay can be hidden or faded, and the image zoomed and panned.
      await page.uncheck("#overlay-on");
      assert(await page.getAttribute("#scene", "data-landmarks") === "0", "the overlay did not hide");
      await page.check("#overlay-on");
      await page.fill("#overlay-opacity", "0.3");
      await page.dispatchEvent("#overlay-opacity", "input");
      assert(await page.getAttribute("#scene", "data-landmarks") === "21", "the overlay did not come back");
      const box = await page.locator("#scene").boundingBox();
      await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
      await page.mouse.wheel(0, -100);
      await page.waitForFunction(() => Number(document.getElementById("scene").dataset.zoom) > 1, null, { timeout: kWaitMs });
      const zoomed = Number(await page.getAttribute("#scene", "data-zoom"));
      assert(Math.abs(zoomed - 1.25) < 1e-6, `one wheel step zoomed to ${zoomed}`);
      // Zoomed in, a mouse drag pans and draws no region.
      await page.mouse.move(box.x + box.width * 0.6, box.y + box.height * 0.6);
      await page.mouse.down();
      await page.mouse.move(box.x + box.width * 0.3, box.y + box.height * 0.3, { steps: 4 });
      await page.mouse.up();
      assert(await page.inputValue("#roi") === "", "a drag while zoomed drew a region instead of panning");
      await page.click("#zoom-fit");
      assert(await page.getAttribute("#scene", "data-zoom") === "1.00", "Whole image did not zoom out");
      await page.fill("#overlay-opacity", "1");
      await page.dispatchEvent("#overlay-opacity", "input");
    } finally {
      await page.unroute("**/v1/recognize");
    }
  });

  await check(page, "recognize: doubt is shown as doubt (a stubbed tie, no hand, a close call, low quality)", async () => {
    // The tiny model's answers are clear; these stubs give the page the doubtful ones real photos
    // give, in the response's own shape.
    let stub = () => {};
    await page.route("**/v1/recognize", async (route) => {
      const response = await route.fetch();
      const body = await response.json();
      const ids = Object.keys(body.fused);
      stub(body, ids);
      await route.fulfill({ response, json: body });
    });
    const show = async (name, change) => {
      stub = change;
      await setObject(page, name);
      await waitForResult(page, { image: "blue.png", object: name });
      return page.evaluate(() => ({
        doubt: document.getElementById("result").dataset.doubt,
        name: document.getElementById("answer-name").textContent,
        id: document.getElementById("answer-id").textContent,
        detail: document.getElementById("answer-doubt").textContent,
        explanation: document.getElementById("explanation").textContent,
        caption: document.getElementById("hand-caption").textContent,
      }));
    };
    const handOf = (quality) => ({ box: { x: 5, y: 4, width: 52, height: 40 }, score: 0.9, quality,
      handedness: "right", handedness_score: 0.9, landmarks: [], world_landmarks: [], hands_found: 1,
      selection: "the only hand found" });
    try {
      await deliverFile(page, blue, "drop");
      await waitForResult(page, { image: "blue.png", object: "" });
      const tie = await show("tie-a", (body, ids) => {
        for (const id of ids) body.fused[id] = id === ids[0] || id === ids[1] ? 0.5 : 0;
        body.model.kind = "mediapipe_hands";
        body.hand = handOf(0.22);
      });
      assert(tie.doubt === "tie" && /^A tie: .+ and .+/.test(tie.name) && tie.id === "",
        `a two-way tie is headlined '${tie.name}' (${tie.doubt}, id '${tie.id}')`);
      assert(/0\.500 each/.test(tie.detail), `the tie's detail reads '${tie.detail}'`);
      assert(/landmark quality 0\.22 \(low/.test(tie.caption), `a low-quality hand is captioned '${tie.caption}'`);
      const handless = await show("no-hand", (body) => {
        body.model.kind = "mediapipe_hands";
        body.hand = null;
      });
      assert(handless.doubt === "no-hand" && handless.name === "No hand found" && handless.id === "",
        `with no hand the headline is '${handless.name}' (${handless.doubt})`);
      assert(/only the object's affordance and the prior speak/.test(handless.detail), `no-hand detail '${handless.detail}'`);
      const close = await show("close", (body, ids) => {
        for (const id of ids) body.fused[id] = 0;
        body.fused[ids[0]] = 0.51;
        body.fused[ids[1]] = 0.49;
        body.grasp = ids[0];
        body.model.kind = "mediapipe_hands";
        body.hand = handOf(0.9);
      });
      assert(close.doubt === "close" && / or /.test(close.name) && /A close call: 0\.51 against 0\.49/.test(close.detail),
        `a close call reads '${close.name}' / '${close.detail}'`);
      assert(!/\(low/.test(close.caption), `a good hand is captioned '${close.caption}'`);
    } finally {
      await page.unroute("**/v1/recognize");
    }
  });

  await check(page, "recognize: a failed request clears the answer, and the file chosen last is the one shown", async () => {
    await openView(page, "recognize");
    await setObject(page, "");
    await deliverFile(page, red, "drop");
    await waitForResult(page, { image: "red.png", object: "", grasp: "medium_wrap" });
    await page.route("**/v1/recognize", (route) => route.fulfill({ status: 503,
      contentType: "application/json", headers: { "Retry-After": "1" },
      body: JSON.stringify({ error: { code: "unavailable", message: "the model is still loading", status: 503 } }) }));
    try {
      await deliverFile(page, blue, "drop");
      await page.waitForSelector("#recognize-status.error", { timeout: kWaitMs });
      const after = await page.evaluate(() => ({
        result: document.getElementById("result").hidden,
        charts: document.getElementById("result-area").hidden,
        status: document.getElementById("recognize-status").textContent,
      }));
      assert(after.result && after.charts, `after a 503 the previous answer is still shown (${JSON.stringify(after)})`);
      assert(/still loading \(503\)/.test(after.status), `the error reads '${after.status}'`);
    } finally {
      await page.unroute("**/v1/recognize");
    }
    // A large image still decoding when a small one is chosen must not take its place.
    const large = await page.evaluate(async () => {
      const canvas = document.createElement("canvas");
      canvas.width = 6000;
      canvas.height = 4500;
      const context = canvas.getContext("2d");
      context.fillStyle = "#ff0000";
      context.fillRect(0, 0, canvas.width, canvas.height);
      for (let i = 0; i < 2000; ++i) {
        context.fillStyle = `hsl(${i % 360} 80% 50%)`;
        context.fillRect((i * 37) % 6000, (i * 53) % 4500, 40, 40);
      }
      return canvas.toDataURL("image/png").split(",")[1];
    });
    const largeFile = path.join(temporary, "large.png");
    fs.writeFileSync(largeFile, Buffer.from(large, "base64"));
    await deliverFile(page, largeFile, "drop");
    await deliverFile(page, blue, "drop");
    await waitForResult(page, { image: "blue.png", object: "", grasp: "lateral_tripod" });
    await new Promise((resolve) => setTimeout(resolve, 1500));  // time for the large one to finish
    const shown = await page.evaluate(() => ({ name: document.getElementById("image-name").textContent,
      result: document.getElementById("result").dataset.image }));
    assert(shown.name.startsWith("blue.png") && shown.result === "blue.png",
      `after choosing large.png then blue.png the page shows ${JSON.stringify(shown)}`);
  });

  await check(page, "recognize: bad input gets a message a page user can act on; Enter sends one request", async () => {
    await openView(page, "recognize");
    await setObject(page, "");
    // A file that is not an image.
    await page.evaluate(() => {
      const transfer = new DataTransfer();
      transfer.items.add(new File(["%PDF-1.4"], "notes.pdf", { type: "application/pdf" }));
      document.getElementById("drop-zone").dispatchEvent(new DragEvent("drop", { dataTransfer: transfer, bubbles: true, cancelable: true }));
    });
    await page.waitForFunction(() => /notes\.pdf is not an image/.test(document.getElementById("recognize-status").textContent),
      null, { timeout: kWaitMs });
    // Focus lands on the object field once a file is chosen, and Enter there sends one request.
    let sent = 0;
    const counter = (request) => { if (request.url().endsWith("/v1/recognize")) sent += 1; };
    page.on("request", counter);
    try {
      await page.setInputFiles("#file", red);
      await waitForResult(page, { image: "red.png", object: "", grasp: "medium_wrap" });
      const focused = await page.evaluate(() => document.activeElement && document.activeElement.id);
      assert(focused === "object", `after choosing a file the focus is on '${focused}'`);
      sent = 0;
      await page.keyboard.type("mug");
      await page.keyboard.press("Enter");
      await waitForResult(page, { image: "red.png", object: "mug" });
      await new Promise((resolve) => setTimeout(resolve, 300));
      assert(sent === 1, `typing an object and Enter sent ${sent} requests`);
    } finally {
      page.off("request", counter);
    }
    // A malformed region is said so, and nothing is sent.
    await page.fill("#roi", "10,20,abc");
    await page.dispatchEvent("#roi", "change");
    await page.waitForFunction(() => /region must be four numbers/.test(document.getElementById("recognize-status").textContent),
      null, { timeout: kWaitMs });
    await page.fill("#roi", "");
    // A misspelled object: the nearest known name is offered, and taking it asks again.
    await setObject(page, "musg");
    await page.waitForSelector("#did-you-mean:not([hidden])", { timeout: kWaitMs });
    assert(await page.textContent("#did-you-mean") === "Did you mean “mug”?", "no suggestion for 'musg'");
    await page.click("#did-you-mean");
    await waitForResult(page, { image: "red.png", object: "mug" });
    assert(await page.isHidden("#did-you-mean"), "the suggestion stays once taken");
        // A refusal that names a server flag is told without it.
    await page.route("**/v1/recognize", (route) => route.fulfill({ status: 413, contentType: "application/json",
      body: JSON.stringify({ error: { code: "too_large", status: 413,
        message: "the request body is over 32 MiB; raise it with --max-body-mb" } }) }));
    try {
      await setObject(page, "apple");
      await page.waitForSelector("#recognize-status.error", { timeout: kWaitMs });
      const said = await page.textContent("#recognize-status");
      assert(!/--/.test(said) && /over 32 MiB/.test(said) && /choose a smaller file/.test(said),
        `a 413 reads '${said}'`);
    } finally {
      await page.unroute("**/v1/recognize");
    }
  });

  await check(page, "recognize: a very large image is shrunk before it is sent, and the page says so", async () => {
    const large = await page.evaluate(async () => {
      const canvas = new OffscreenCanvas(6000, 4500);
      const context = canvas.getContext("2d");
      context.fillStyle = "#ff0000";
      context.fillRect(0, 0, 6000, 4500);
      const blob = await canvas.convertToBlob({ type: "image/png" });
      const bytes = new Uint8Array(await blob.arrayBuffer());
      let text = "";
      for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
      return btoa(text);
    });
    const file = path.join(temporary, "huge-red.png");
    fs.writeFileSync(file, Buffer.from(large, "base64"));
    await setObject(page, "");
    await page.setInputFiles("#file", file);
    await waitForResult(page, { image: "huge-red.png", object: "", grasp: "medium_wrap" });
    const name = await page.textContent("#image-name");
    assert(/6000×4500, sent shrunk to 4096×3072/.test(name), `the image line reads '${name}'`);
  });

  await check(page, "editor: a distribution edit (asking for the API key once) changes the fused answer", async () => {
    await openView(page, "recognize");
    await setObject(page, "mug");
    await deliverFile(page, red, "drop");
    await waitForResult(page, { image: "red.png", object: "mug", grasp: "medium_wrap" });

    await openObjectInEditor(page, "mug");
    await page.check("input[name=mode][value=distribution]");
    await page.selectOption("#add-grasp", "power_sphere");
    const number = '#grasp-rows [data-grasp="power_sphere"] input[type=number]';
    await page.fill(number, "0.99");
    await page.press(number, "Tab");
    const shown = await page.evaluate(() => Object.fromEntries([...document.querySelectorAll("#grasp-rows .grasp-row")]
      .map((row) => [row.dataset.grasp, row.querySelector("input[type=number]").value])));
    // The mug's counts 2, 4, 1, 2, 1 normalized, then scaled into the 0.01 power_sphere left over.
    const want = { large_diameter: "0.002", medium_wrap: "0.004", tripod: "0.001", fixed_hook: "0.002",
      lateral: "0.001", power_sphere: "0.990" };
    assert(JSON.stringify(shown) === JSON.stringify(Object.fromEntries(Object.keys(shown).map((k) => [k, want[k]]))) &&
      Object.keys(shown).length === 6, `rows read ${JSON.stringify(shown)}, expected ${JSON.stringify(want)}`);
    const total = await page.textContent("#values-sum");
    assert(total.startsWith("Σ = 1.000"), `the sum reads '${total}'`);

    await page.click("#save-object");
    await answerKeyPrompt(page);
    const saved = await panelStatus(page, "ok");
    assert(/Saved mug \(r2\)/.test(saved), `after saving the panel says '${saved}'`);
    const stored = await api(base, "GET", "/v1/objects/mug");
    assert(stored.etag === '"r2"' && Math.abs(stored.json.distribution.power_sphere - 0.99) < 1e-9,
      `the server holds ${stored.etag} ${JSON.stringify(stored.json.distribution)}`);
    await screenshot(page, "editor", "editor");

    await openView(page, "recognize");
    await waitForResult(page, { image: "red.png", object: "mug", grasp: "power_sphere" });
    await expectBarsMatch(page, await recognizeByApi(base, red, "mug"));
    const words = await explanation(page);
    assert(/mug's affordance moved Power Sphere above Medium Wrap/.test(words), `the explanation says '${words}'`);
    await expectNoKeyPrompt(page);
  });

  await check(page, "editor: a stale save gets 412 and a prompt to reload", async () => {
    await openObjectInEditor(page, "mug");
    await page.waitForFunction(() => document.getElementById("panel-revision").textContent === "r2", null, { timeout: kWaitMs });
    const behind = await api(base, "PUT", "/v1/objects/mug", {
      key: true, headers: { "Content-Type": "application/json", "If-Match": '"r2"' },
      body: JSON.stringify({ aliases: ["coffee mug", "cup", "beaker"] }),
    });
    assert(behind.status === 200 && behind.etag === '"r3"', `the edit behind the page got ${behind.status} ${behind.etag}`);
    await page.fill("#field-aliases", "coffee mug, cup, tankard");
    await page.click("#save-object");
    await page.waitForSelector("#conflict:not([hidden])", { timeout: kWaitMs });
    const text = await page.textContent("#conflict-text");
    assert(/changed “mug”/.test(text) && /r3/.test(text) && /r2/.test(text), `the conflict prompt reads '${text}'`);
    assert(await page.evaluate(() => document.activeElement.id) === "reload-object", "the Reload button has no focus");
    await page.keyboard.press("Enter");
    await page.waitForFunction(() => document.getElementById("panel-revision").textContent === "r3", null, { timeout: kWaitMs });
    assert(await page.isHidden("#conflict"), "the conflict prompt stays after reloading");
    const aliases = await page.inputValue("#field-aliases");
    assert(aliases.split(", ").sort().join() === "beaker,coffee mug,cup", `after reloading the aliases read '${aliases}'`);
    await expectNoKeyPrompt(page);
  });

  await check(page, "editor: keep mine after a conflict, before → after, whole counts, create what the filter misses, from a result", async () => {
    // A conflict offers "keep mine" with the difference shown, and keeping it saves over theirs.
    await openObjectInEditor(page, "mug");
    const start = await api(base, "GET", "/v1/objects/mug");
    const theirs = await api(base, "PUT", "/v1/objects/mug", {
      key: true, headers: { "Content-Type": "application/json", "If-Match": start.etag },
      body: JSON.stringify({ affordance: { medium_wrap: 0.5, power_sphere: 0.5 } }),
    });
    assert(theirs.status === 200, `the edit behind the page got ${theirs.status}`);
    if (await page.isChecked('input[name=mode][value="counts"]')) await page.check('input[name=mode][value="distribution"]');
    await page.fill('#grasp-rows [data-grasp="medium_wrap"] input[type=number]', "0.9");
    await page.press('#grasp-rows [data-grasp="medium_wrap"] input[type=number]', "Tab");
    await page.click("#save-object");
    await page.waitForSelector("#conflict:not([hidden])", { timeout: kWaitMs });
    const text = await page.textContent("#conflict-text");
    assert(/Theirs against yours: .*Medium Wrap 0\.50 → 0\.90/.test(text), `the conflict reads '${text}'`);
    assert(await page.isVisible("#keep-mine"), "no Keep mine beside Reload");
    await page.click("#keep-mine");
    const saved = await panelStatus(page, "ok");
    assert(/Saved mug \(r\d+\): .*Medium Wrap 0\.50 → 0\.90/.test(saved), `after keeping mine the page says '${saved}'`);
    const kept = await api(base, "GET", "/v1/objects/mug");
    assert(Math.abs(kept.json.affordance.medium_wrap - 0.9) < 1e-6, `the server holds ${kept.text}`);

    // Counts are whole observations: 0.5 in counts mode is refused before saving.
    await page.check('input[name=mode][value="counts"]');
    const first = await page.getAttribute("#grasp-rows .grasp-row", "data-grasp");
    await page.fill(`#grasp-rows [data-grasp="${first}"] input[type=number]`, "0.5");
    await page.waitForSelector("#count-error:not([hidden])", { timeout: kWaitMs });
    assert(await page.isDisabled("#save-object"), "a fractional count can still be saved");
    assert(/not a whole number of observations/.test(await page.textContent("#count-error")), "no word on the fraction");
    assert(/times seen/.test(await page.textContent("#grasp-rows")), "counts rows do not say what the number is");
    await page.click("#revert");

    // A filter that finds nothing offers to create that object, named.
    await page.click("#close-panel");
    await page.fill("#object-filter", "sugar_box");
    await page.waitForSelector("#create-filtered:not([hidden])", { timeout: kWaitMs });
    assert(await page.textContent("#create-filtered") === "Create “sugar_box”", "no create button for the filter");
    await page.click("#create-filtered");
    assert(await page.inputValue("#field-name") === "sugar_box", "the new object is not named after the filter");
    await page.click("#close-panel");
    await page.fill("#object-filter", "");
    await page.dispatchEvent("#object-filter", "input");

    // From a result, its object opens in the editor.
    await openView(page, "recognize");
    await setObject(page, "mug");
    await deliverFile(page, red, "drop");
    await waitForResult(page, { image: "red.png", object: "mug" });
    await page.click("#edit-object");
    await page.waitForFunction(() => !document.getElementById("view-affordances").hidden &&
      document.getElementById("panel-title").textContent === "mug", null, { timeout: kWaitMs });
    await expectNoKeyPrompt(page);
  });

  await check(page, "editor: add, rename with aliases, refuse a taken name, delete", async () => {
    await openView(page, "affordances");
    await page.click("#new-object");
    await page.fill("#field-name", "test tray");
    await page.selectOption("#add-grasp", "power_disk");
    await page.selectOption("#add-grasp", "lateral");
    await page.fill('#grasp-rows [data-grasp="lateral"] input[type=number]', "0.25");
    await page.press('#grasp-rows [data-grasp="lateral"] input[type=number]', "Tab");
    await page.click("#save-object");
    await panelStatus(page, "ok");
    const created = await api(base, "GET", "/v1/objects/test%20tray");
    assert(created.status === 200 && Math.abs(created.json.affordance.power_disk - 0.75) < 1e-9,
      `the new object reads ${created.status} ${created.text}`);

    await page.fill("#field-name", "serving tray");
    await page.fill("#field-aliases", "tray, platter");
    await page.click("#save-object");
    await page.waitForFunction(() => /Saved serving tray/.test(document.getElementById("panel-status").textContent), null, { timeout: kWaitMs });
    const renamed = await api(base, "GET", "/v1/objects/platter");
    assert(renamed.status === 200 && renamed.json.name === "serving tray" &&
      [...renamed.json.aliases].sort().join() === "platter,tray", `after renaming: ${renamed.status} ${renamed.text}`);
    assert((await api(base, "GET", "/v1/objects/test%20tray")).status === 404, "the old name still answers");
    assert(await page.isVisible('#object-table button[data-object="serving tray"]'), "the table has no row for serving tray");

    await page.fill("#field-name", "mug");
    await page.click("#save-object");
    const refused = await panelStatus(page, "error");
    assert(/Not saved/.test(refused), `renaming onto mug gave '${refused}'`);
    await page.click("#revert");

    await page.click("#delete-object");
    await page.click("#confirm-delete-yes");
    await page.waitForFunction(() => /Deleted serving tray/.test(document.getElementById("editor-status").textContent), null, { timeout: kWaitMs });
    assert((await api(base, "GET", "/v1/objects/serving%20tray")).status === 404, "the deleted object still answers");
    assert(!(await page.isVisible('#object-table button[data-object="serving tray"]')), "the deleted row is still in the table");
    await expectNoKeyPrompt(page);
  });

  await check(page, "editor: a task tab adds a task, edits it under its ETag, shows a stale edit, deletes it", async () => {
    // This check asks for the key itself, as a first write in a new tab would.
    await page.evaluate(() => sessionStorage.removeItem("grasp.apiKey"));
    await openObjectInEditor(page, "mug");
    const before = await api(base, "GET", "/v1/objects/mug");
    assert(before.json.tasks.length === 0, `the mug starts with tasks ${JSON.stringify(before.json.tasks)}`);
    await page.click("#task-tab-add");
    await page.fill("#task-new-name", "drink");
    await page.press("#task-new-name", "Enter");
    await page.waitForSelector("#task-form:not([hidden])", { timeout: kWaitMs });
    assert(await page.isHidden("#save-object"), "the object's own Save shows on a task tab");
    await page.selectOption("#task-add-grasp", "medium_wrap");
    await page.selectOption("#task-add-grasp", "lateral");
    await page.fill('#task-rows [data-grasp="medium_wrap"] input[type=number]', "3");
    await page.fill('#task-rows [data-grasp="lateral"] input[type=number]', "1");
    await page.click("#task-save");
    await answerKeyPrompt(page);
    await page.waitForSelector("#task-status.ok", { timeout: kWaitMs });
    const created = await api(base, "GET", "/v1/objects/mug/tasks/drink");
    assert(created.status === 200 && Object.keys(created.json.counts).length === 2 &&
      created.json.counts.medium_wrap === 3 && created.json.counts.lateral === 1,
      `after adding, the server serves ${created.status} ${created.text}`);
    assert(await page.getAttribute('#task-tabs [data-task="drink"]', "aria-selected") === "true", "no selected drink tab");
    // The object moved with its task: the general editor holds its new revision.
    const object = await api(base, "GET", "/v1/objects/mug");
    assert(await page.textContent("#panel-revision") === `r${object.json.revision}`,
      `the panel shows ${await page.textContent("#panel-revision")}, the object is r${object.json.revision}`);

    // An edit as a distribution, sent with the task's ETag.
    await page.check('input[name=task-mode][value="distribution"]');
    await page.fill('#task-rows [data-grasp="lateral"] input[type=number]', "0.5");
    await page.fill('#task-rows [data-grasp="medium_wrap"] input[type=number]', "0.5");
    await page.click("#task-save");
    await page.waitForFunction(() => /explicit distribution/.test(document.getElementById("task-source").textContent),
      null, { timeout: kWaitMs });
    const edited = await api(base, "GET", "/v1/objects/mug/tasks/drink");
    assert(edited.json.source === "distribution" && Math.abs(edited.json.affordance.lateral - 0.5) < 1e-9 &&
      edited.etag !== created.etag, `after the edit the server serves ${edited.etag} ${edited.text}`);

    // Changed behind the page: the stale save is refused with 412 and said so.
    const behind = await api(base, "PUT", "/v1/objects/mug/tasks/drink", {
      key: true, headers: { "Content-Type": "application/json", "If-Match": edited.etag },
      body: JSON.stringify({ counts: { power_sphere: 7 }, affordance: null }),
    });
    assert(behind.status === 200, `the edit behind the page got ${behind.status} ${behind.text}`);
    await page.fill('#task-rows [data-grasp="lateral"] input[type=number]', "0.9");
    await page.click("#task-save");
    await page.waitForSelector("#task-conflict:not([hidden])", { timeout: kWaitMs });
    const text = await page.textContent("#task-conflict-text");
    assert(/changed the task “drink” of “mug”/.test(text) && new RegExp(`r${behind.json.revision}`).test(text),
      `the conflict reads '${text}'`);
    const kept = await api(base, "GET", "/v1/objects/mug/tasks/drink");
    assert(Object.keys(kept.json.counts).length === 1 && kept.json.counts.power_sphere === 7,
      `the stale save wrote ${kept.text}`);
    await page.click("#task-reload");
    await page.waitForSelector('#task-rows [data-grasp="power_sphere"]', { timeout: kWaitMs });
    assert(await page.isHidden("#task-conflict"), "the conflict stays after reloading");

    // Deleted from its tab: gone from the server and the tabs, the object's own affordance kept.
    await page.click("#task-delete");
    await page.click("#task-confirm-yes");
    await page.waitForFunction(() => /Deleted the task drink/.test(document.getElementById("panel-status").textContent),
      null, { timeout: kWaitMs });
    assert((await api(base, "GET", "/v1/objects/mug/tasks/drink")).status === 404, "the deleted task still answers");
    assert(!(await page.isVisible('#task-tabs [data-task="drink"]')), "the deleted task keeps its tab");
    assert(await page.isVisible("#save-object"), "the object's own editor is not back");
    const after = await api(base, "GET", "/v1/objects/mug");
    assert(JSON.stringify(after.json.affordance) === JSON.stringify(before.json.affordance),
      `the mug's own affordance changed: ${JSON.stringify(after.json.affordance)}`);
    await expectNoKeyPrompt(page);
  });

  await check(page, "editor: import a CSV in the reference layout, then export", async () => {
    let csv = referenceCsv;
    if (!csv) {
      csv = path.join(temporary, "affordance.csv");
      fs.writeFileSync(csv, ",TestBowl,TestSpatula\nMediumWrap,0.2,0.0\nPowerSphere,0.8,0.3\nAdductedThumb,0.0,0.7\n");
    }
    const columns = fs.readFileSync(csv, "utf8").split(/\r?\n/)[0].split(",").slice(1);
    await openView(page, "affordances");
    await page.setInputFiles("#csv-file", csv);
    await page.waitForFunction(() => /Imported|Not imported/.test(document.getElementById("editor-status").textContent),
      null, { timeout: kWaitMs });
    const said = await page.textContent("#editor-status");
    assert(new RegExp(`Imported ${columns.length} objects`).test(said), `after importing: '${said}'`);
    const first = await api(base, "GET", `/v1/objects/${encodeURIComponent(columns[0])}`);
    assert(first.status === 200 && first.json.source === "distribution", `${columns[0]} reads ${first.status} ${first.text}`);
    const cells = await page.evaluate((name) => {
      const row = document.querySelector(`#object-table tr[data-object="${name}"]`);
      return row && Object.fromEntries([...row.querySelectorAll("td.cell")].map((c) => [c.dataset.grasp, c.textContent]));
    }, first.json.name);
    assert(cells, `the table has no row for ${first.json.name}`);
    for (const [grasp, p] of Object.entries(first.json.affordance)) {
      const want = p <= 0 ? "" : p < 0.005 ? "<.01" : p.toFixed(2);
      assert(cells[grasp] === want, `${first.json.name} ${grasp}: cell '${cells[grasp]}', API ${p}`);
    }
    const exported = await page.evaluate(async () => {
      const link = document.querySelector('a[download="affordances_varied.csv"]');
      return (await fetch(link.href)).text();
    });
    const byApi = await api(base, "GET", "/v1/affordances.csv?affordance=varied");
    assert(exported === byApi.text && exported.split("\n")[0].split(",").includes(first.json.name),
      `the export link gives '${exported.slice(0, 80)}…', not GET /v1/affordances.csv`);
    await expectNoKeyPrompt(page);
  });

  await check(page, "label: number keys store an annotation, another type by name, u undoes", async () => {
    await openView(page, "recognize");
    await setObject(page, "apple");
    await page.setInputFiles("#file", photo);
    await waitForResult(page, { image: path.basename(photo), object: "apple" });
    await openView(page, "label");
    assert(await page.inputValue("#label-object") === "apple", "the Label view did not take the object over");
    await page.waitForSelector("#likeliest .choice", { timeout: kWaitMs });
    const first = await page.getAttribute('#likeliest .choice[aria-keyshortcuts="1"]', "data-grasp");
    await page.fill("#label-subject", "tester");
    await page.dispatchEvent("#label-subject", "change");
    await page.locator("h2.h3").first().click();  // focus out of the text fields, as a person would
    await page.keyboard.press("1");
    await page.waitForSelector("#label-status.ok, #label-status.error", { timeout: kWaitMs });
    const said = await page.textContent("#label-status");
    const saved = /Saved annotation (\d+) \(counts toward the affordance\):/.exec(said);
    assert(saved, `after pressing 1 the page says '${said}'`);
    const listed = await api(base, "GET", "/v1/annotations");
    assert(listed.status === 200, `GET /v1/annotations answered ${listed.status}`);
    const stored = listed.json.annotations.find((a) => String(a.id) === saved[1]);
    assert(stored && stored.grasp === first && stored.object === "apple" && stored.subject === "tester" &&
      /^web:/.test(stored.source) && /^[0-9a-f]{64}$/.test(stored.image_sha256),
      `annotation ${saved[1]} is stored as ${JSON.stringify(stored)}`);
    await page.waitForSelector(`#annotation-rows tr[data-id="${saved[1]}"]`, { timeout: kWaitMs });

    await page.fill("#other-grasp", "Lateral pinch");
    await page.press("#other-grasp", "Enter");
    await page.waitForFunction(() => /Saved annotation .* Lateral\./.test(document.getElementById("label-status").textContent), null, { timeout: kWaitMs });
    const second = /Saved annotation (\d+) /.exec(await page.textContent("#label-status"))[1];
    await screenshot(page, "label", "label");
    await page.locator("h2.h3").first().click();
    await page.keyboard.press("u");
    await page.waitForFunction((id) => document.getElementById("label-status").textContent === `Removed annotation ${id}.`, second, { timeout: kWaitMs });
    // One annotation per image: the second label replaced the first, and undo took it back.
    const after = await api(base, "GET", "/v1/annotations");
    const ids = after.json.annotations.map((a) => String(a.id));
    assert(!ids.includes(saved[1]) && !ids.includes(second), `after relabel and undo the server lists ${ids.join(",")}`);
    assert(Number(second) > Number(saved[1]), "the replacing annotation has an older id");
    await expectNoKeyPrompt(page);
  });

  await check(page, "label: a queue of images, n of N, one label per image, undo for the image shown", async () => {
    await openView(page, "label");
    await page.setInputFiles("#label-file", [red, blue]);
    await page.waitForFunction(() => document.getElementById("queue-position").textContent === "1 of 2",
      null, { timeout: kWaitMs });
    assert(await page.inputValue("#label-object") === "", "the object was carried into the queue");
    // A digit typed in the object field is a grasp, never text.
    await page.fill("#label-object", "widget");
    await page.waitForSelector("#likeliest .choice", { timeout: kWaitMs });
    await page.focus("#label-object");
    await page.keyboard.press("1");
    await page.waitForFunction(() => /Saved annotation \d+ /.test(document.getElementById("label-status").textContent),
      null, { timeout: kWaitMs });
    assert(await page.inputValue("#label-object") === "widget", "the digit was typed into the object field");
    const firstId = /Saved annotation (\d+) /.exec(await page.textContent("#label-status"))[1];
    // Escape leaves the field; → moves on, and the object is asked for again.
    await page.keyboard.press("Escape");
    await page.keyboard.press("ArrowRight");
    await page.waitForFunction(() => document.getElementById("queue-position").textContent === "2 of 2",
      null, { timeout: kWaitMs });
    assert(await page.inputValue("#label-object") === "", "the object was carried to the next image");
    await page.waitForFunction(() => /blue\.png \(2 of 2\): name its object/.test(
      document.getElementById("label-status").textContent), null, { timeout: kWaitMs });
    assert(await page.isHidden("#undo-label"), "undo offered for an image with no label");
    await page.fill("#label-object", "widget");
    await page.fill("#other-grasp", "tripod");
    await page.press("#other-grasp", "Enter");
    await page.waitForFunction(() => /Saved annotation \d+ .*Tripod/.test(document.getElementById("label-status").textContent),
      null, { timeout: kWaitMs });
    // Back to the first: undo there removes its label only.
    await page.click("#queue-previous");
    await page.waitForFunction(() => document.getElementById("queue-position").textContent === "1 of 2",
      null, { timeout: kWaitMs });
    await page.click("#undo-label");
    await page.waitForFunction((id) => document.getElementById("label-status").textContent === `Removed annotation ${id}.`,
      firstId, { timeout: kWaitMs });
    const listed = await api(base, "GET", "/v1/annotations?object=widget");
    assert(listed.json.count === 1 && listed.json.annotations[0].grasp === "tripod",
      `after undo on the first image the server holds ${listed.text}`);
    const thumb = page.locator(`#annotation-rows tr[data-id="${listed.json.annotations[0].id}"] img.thumbnail`);
    assert(await thumb.count() === 1, "the table shows no thumbnail of the labelled image");
    // A misspelled grasp type is refused with the nearest one named.
    await page.fill("#label-object", "widget");
    await page.fill("#other-grasp", "tripdo");
    await page.press("#other-grasp", "Enter");
    await page.waitForFunction(() => /did you mean 'tripod'\?/.test(document.getElementById("label-status").textContent),
      null, { timeout: kWaitMs });
    await page.fill("#other-grasp", "");
        // Deleting from the table asks first.
    const row = page.locator(`#annotation-rows tr[data-id="${listed.json.annotations[0].id}"] button`);
    await row.click();
    assert(/\? Yes/.test(await row.textContent()), "a delete did not ask first");
    await row.click();
    await page.waitForFunction(() => /Removed annotation/.test(document.getElementById("label-status").textContent),
      null, { timeout: kWaitMs });
    await expectNoKeyPrompt(page);
  });

  await check(page, "label: a label held out for evaluation says so and changes no affordance", async () => {
    await openView(page, "label");
    const note = await page.textContent("#label-purpose-note");
    assert(/Counts toward the object’s affordance/.test(note), `the default purpose is explained as '${note}'`);
    await page.check('input[name="purpose"][value="evaluation"]');
    const held = await page.textContent("#label-purpose-note");
    assert(/Held out for evaluation: changes nothing/.test(held), `evaluation is explained as '${held}'`);
    const before = await api(base, "GET", "/v1/objects");
    await page.fill("#label-object", "coffee_can");
    await page.fill("#other-grasp", "tripod");
    await page.press("#other-grasp", "Enter");
    await page.waitForFunction(() => /Saved annotation \d+ \(held out for evaluation\): coffee_can/.test(
      document.getElementById("label-status").textContent), null, { timeout: kWaitMs });
    const id = /Saved annotation (\d+) /.exec(await page.textContent("#label-status"))[1];
    const after = await api(base, "GET", "/v1/objects");
    assert(JSON.stringify(after.json) === JSON.stringify(before.json),
      "a held-out label changed the objects");
    assert((await api(base, "GET", "/v1/objects/coffee_can")).status === 404, "a held-out label created coffee_can");
    const row = page.locator(`#annotation-rows tr[data-id="${id}"]`);
    await row.waitFor({ timeout: kWaitMs });
    assert(/evaluation/.test(await row.textContent()), "the table does not show the purpose");
    // Remembered for the next label, and put back for the checks that follow.
    await page.reload();
    await openView(page, "label");
    assert(await page.isChecked('input[name="purpose"][value="evaluation"]'), "the purpose was not remembered");
    await page.check('input[name="purpose"][value="affordance"]');
    await expectNoKeyPrompt(page);
  });

  await check(page, "phone: the answer is in view under the image, and a finger draws only in the drawing mode", async () => {
    await page.setViewportSize({ width: 390, height: 844 });
    try {
      await openView(page, "recognize");
      await setObject(page, "");
      await page.fill("#roi", "");
      await page.setInputFiles("#file", red);
      await waitForResult(page, { image: "red.png", object: "", grasp: "medium_wrap" });
      await page.evaluate(() => window.scrollTo(0, 0));
      const answer = await page.locator("#answer-name").boundingBox();
      assert(answer && answer.y + answer.height <= 844, `the answer is at ${JSON.stringify(answer)} in an 844 px screen`);
      const touchAction = await page.$eval("#scene", (c) => getComputedStyle(c).touchAction);
      assert(/pan-y|manipulation|auto/.test(touchAction), `the image takes touch-action '${touchAction}': a swipe cannot scroll`);
      const swipe = (kind) => page.evaluate((pointerType) => {
        const canvas = document.getElementById("scene");
        const box = canvas.getBoundingClientRect();
        const at = (fx, fy) => ({ clientX: box.left + box.width * fx, clientY: box.top + box.height * fy,
          pointerId: 7, pointerType, bubbles: true, isPrimary: true });
        canvas.dispatchEvent(new PointerEvent("pointerdown", at(0.2, 0.2)));
        canvas.dispatchEvent(new PointerEvent("pointermove", at(0.7, 0.8)));
        canvas.dispatchEvent(new PointerEvent("pointerup", at(0.7, 0.8)));
        return document.getElementById("roi").value;
      }, kind);
      assert(await swipe("touch") === "", "a finger's swipe drew a region");
      await page.click("#draw-region");
      assert(await page.getAttribute("#draw-region", "aria-pressed") === "true", "the drawing mode did not start");
      const drawn = await swipe("touch");
      assert(/^\d+,\d+,\d+,\d+$/.test(drawn), `in the drawing mode a finger drew '${drawn}'`);
      assert(await page.getAttribute("#draw-region", "aria-pressed") === "false", "the drawing mode did not end with the region");
      await waitForResult(page, { image: "red.png", object: "" });
      await page.click("#clear-roi");
    } finally {
      await page.setViewportSize({ width: 1280, height: 900 });
    }
  });

  await check(page, "recognize: the instruction and the task go with the image, and the caption names the task", async () => {
    const task = await api(base, "PUT", "/v1/objects/bottle/tasks/hang", {
      key: true, headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ counts: { medium_wrap: 1 } }),
    });
    assert(task.status === 201 || task.status === 200, `PUT the bottle's task answered ${task.status}: ${task.text}`);
    await openView(page, "recognize");
    await setObject(page, "");
    await page.fill("#instruction", "pick up the water bottle and hang it on the hook");
    await deliverFile(page, red, "drop");
    // The object the page shows is the one the server read from the instruction.
    await waitForResult(page, { image: "red.png", object: "water bottle" });
    const caption = await page.textContent("#affordance-caption");
    assert(caption.includes("bottle for hang"), `the caption does not name the task: '${caption}'`);
    await page.fill("#instruction", "");
    await page.fill("#task", "hang");
    await setObject(page, "bottle");
    await deliverFile(page, blue, "drop");
    await waitForResult(page, { image: "blue.png", object: "bottle" });
    const byTask = await page.textContent("#affordance-caption");
    assert(byTask.includes("bottle for hang"), `the task field was not used: '${byTask}'`);
    await page.fill("#task", "");
    await api(base, "DELETE", "/v1/objects/bottle/tasks/hang", { key: true });
  });

  await check(page, "narrow screen: every view fits 390 px without sideways scrolling", async () => {
    await page.setViewportSize({ width: 390, height: 844 });
    try {
      for (const view of ["recognize", "affordances", "label"]) {
        await openView(page, view);
        if (view === "affordances") await page.click('#object-table button[data-object="mug"]');
        await page.waitForTimeout(150);
        const width = await page.evaluate(() => document.documentElement.scrollWidth);
        await screenshot(page, `narrow-${view}`);
        assert(width <= 390, `the ${view} view is ${width} px wide at 390 px`);
      }
    } finally {
      await page.setViewportSize({ width: 1280, height: 900 });
    }
  });

  await check(null, "read key: the page asks for a key before its first read, then loads, lists and exports", async () => {
    const readKey = "web-test-read-key";
    const guarded = await startServer("read-key", colourModel, 30_000, ["--read-key", readKey]);
    const refused = await api(guarded.base, "GET", "/v1/grasp-types");
    assert(refused.status === 401, `a read with no key answered ${refused.status}`);
    const tab = await context.newPage();
    try {
      tab.setDefaultTimeout(kWaitMs);
      tab.on("pageerror", (error) => pageErrors.push(error.message));
      await tab.goto(guarded.base + "/", { timeout: 2 * kWaitMs });
      await tab.waitForSelector("#key-dialog[open]", { timeout: kWaitMs });
      const reason = await tab.textContent("#key-reason");
      assert(/shows its data only with a key/.test(reason), `the dialog says '${reason}'`);
      await tab.fill("#key-input", readKey);
      await tab.press("#key-input", "Enter");
      await tab.waitForSelector("body[data-ready=true]", { timeout: 2 * kWaitMs });
      const model = await tab.textContent("#model-name");
      assert(model.startsWith("model: "), `the page says '${model}'`);
      assert(!(await tab.isVisible("#key-dialog")), "the key was asked for once per read");
      await openView(tab, "affordances");
      await tab.waitForSelector("#object-table tr[data-object]", { timeout: kWaitMs });
      const [download] = await Promise.all([
        tab.waitForEvent("download", { timeout: kWaitMs }),
        tab.click('a[download="affordances_varied.csv"]'),
      ]);
      const saved = fs.readFileSync(await download.path(), "utf8");
      const byApi = await api(guarded.base, "GET", "/v1/affordances.csv?affordance=varied", { key: true });
      assert(byApi.status === 200 && saved === byApi.text,
        `the export saved '${saved.slice(0, 80)}…', the API answered ${byApi.status}`);
    } finally {
      await tab.close();
      guarded.child.kill("SIGTERM");
    }
  });

  await check(null, "default model: the hand and its 21 landmarks drawn on apple_grasp.jpg", async () => {
    const dir = args["default-model"];
    if (!dir || !fs.existsSync(path.join(dir, "model.json"))) {
      throw new CheckSkipped(`no default model at ${dir || "(none given)"} (tools/prepare_default_model.sh ` +
        "assembles it; `make models`), so the real hand overlay is not checked");
    }
    if (!apple) throw new CheckSkipped("../shared/data/images/apple_grasp.jpg is absent");
    const real = await startServer("default", dir, 90_000);
    const expected = await recognizeByApi(real.base, apple, "apple");
    assert(expected.hand && expected.hand.landmarks.length === 21,
      `the default model found no hand: ${JSON.stringify(expected.notes)}`);
    const page2 = await newPage(real.base);
    await page2.fill("#object", "apple");
    await page2.setInputFiles("#file", apple);
    await waitForResult(page2, { image: "apple_grasp.jpg", object: "apple", grasp: expected.grasp });
    await expectBarsMatch(page2, expected);
    const count = await page2.getAttribute("#scene", "data-landmarks");
    assert(count === "21", `the page drew ${count} landmarks`);
    await screenshot(page2, "recognize-default-model", "recognize");

    // The Label view on the same photo, for README: the likeliest types by the real model.
    await openView(page2, "label");
    await page2.waitForSelector("#likeliest .choice", { timeout: kWaitMs });
    await page2.locator("h2.h3").first().click();
    await page2.keyboard.press("1");
    await answerKeyPrompt(page2);  // a new tab: sessionStorage starts empty
    await page2.waitForSelector("#label-status.ok", { timeout: kWaitMs });
    await page2.waitForSelector("#annotation-rows tr", { timeout: kWaitMs });
    await screenshot(page2, "label-default-model", "label");
    await page2.close();
  });

  await check(null, "video: the frames stream in, the timeline shows the segment, the slider shows a frame's hand, a segment is labelled", async () => {
    const dir = args["default-model"];
    if (!dir || !fs.existsSync(path.join(dir, "model.json"))) {
      throw new CheckSkipped(`no default model at ${dir || "(none given)"}, so the video view is not checked`);
    }
    if (!apple) throw new CheckSkipped("../shared/data/images/apple_grasp.jpg is absent");
    if (!args["make-video"]) throw new CheckSkipped("no --make-video tool to write the clip with");
    const clip = path.join(temporary, "clip.avi");
    const made = spawnSync(args["make-video"], [clip, apple, "12"], { encoding: "utf8" });
    assert(made.status === 0, `make_test_video failed: ${made.stderr}`);
    const real = await startServer("video", dir, 90_000);
    const expected = await api(real.base, "POST", "/v1/recognize/video?fps=all&object=apple", {
      body: fs.readFileSync(clip), headers: { "Content-Type": "video/x-msvideo" },
    });
    const page3 = await newPage(real.base);
    await openView(page3, "video");
    await page3.fill("#video-object", "apple");
    await page3.fill("#video-fps", "all");
    await page3.setInputFiles("#video-file", clip);
    await page3.waitForSelector('#view-video[data-done="true"]', { timeout: 60_000 });
    const shown = await page3.locator("#video-timeline .segment").evaluateAll(
      (divs) => divs.map((d) => d.dataset.grasp));
    assert(expected.status === 200, `the API answered ${expected.status}: ${expected.text}`);
    const wanted = expected.json.segments.map((s) => s.grasp);
    assert(JSON.stringify(shown) === JSON.stringify(wanted),
      `the timeline shows ${JSON.stringify(shown)}, the API ${JSON.stringify(wanted)}`);
    await page3.locator("#video-scrub").evaluate((el) => {
      el.value = "5";
      el.dispatchEvent(new Event("input"));
    });
    const info = await page3.textContent("#video-frame-info");
    assert(info.includes("frame 5 ") && info.includes("palm detector 0"), `frame 5 reads: ${info}`);
    const count = await page3.getAttribute("#video-hand", "data-landmarks");
    assert(count === "21", `the page drew ${count} landmarks for frame 5`);
    const top = await page3.textContent("#video-distribution li");
    const fused5 = expected.json.frames[5].fused;
    const percent = `${(100 * fused5[argmax(fused5)]).toFixed(1)}%`;
    assert(top.endsWith(percent), `the top row reads "${top}", the API's largest fused is ${percent}`);
    await screenshot(page3, "video-default-model", null);
    // A segment clicked and labelled: its frames become annotations, as the API stored them.
    await page3.click("#video-timeline .segment >> nth=0");
    await page3.waitForSelector("#video-label:not([hidden])");
    assert(await page3.inputValue("#video-label-grasp") === wanted[0],
      `the grasp offered is ${await page3.inputValue("#video-label-grasp")}, the segment's ${wanted[0]}`);
    await page3.selectOption("#video-label-grasp", "medium_wrap");
    await page3.fill("#video-label-subject", "web-video");
    await page3.click("#video-label-send");
    await answerKeyPrompt(page3);  // a write: the page asks for the key once
    await page3.waitForSelector("#video-status.ok >> text=stored", { timeout: 60_000 });
    const first = expected.json.segments[0];
    const listed = await api(real.base, "GET", "/v1/annotations?subject=web-video");
    assert(listed.json.count === first.last_frame - first.first_frame + 1,
      `${listed.json.count} annotations stored for frames ${first.first_frame}-${first.last_frame}`);
    assert(listed.json.annotations.every((a) => a.grasp === "medium_wrap" && a.object === "apple"),
      `the annotations read ${JSON.stringify(listed.json.annotations.map((a) => [a.grasp, a.object]))}`);
    await page3.close();
  });
}

let crashed = null;
try {
  await main();
} catch (error) {
  crashed = error;
  console.log(`FAIL setting up: ${error.message}`);
}
clearTimeout(watchdog);
await cleanUp();
console.log(`Artifacts (screenshots, server logs): ${args.artifacts}`);
console.log(`${results.passed} passed, ${results.failed + (crashed ? 1 : 0)} failed, ${results.skipped} skipped`);
process.exit(results.failed || crashed ? 1 : 0);
