// The Recognize view: an image in, the hand drawn on it, and the three distributions with what
// the affordance changed, in words.
import { request, ApiError } from "./api.js";
import { chartRows } from "./distribution.js";
import { answerDoubt, headline } from "./doubt.js";
import { nearestName } from "./names.js";
import { $ } from "./dom.js";
import { explainFusion } from "./explain.js";
import { renderChart } from "./charts.js";
import { acceptImages, Webcam } from "./image_source.js";
import { clampZoom, drawScene, fitScale, kWholeImage, sizeCanvas, zoomAbout } from "./overlay.js";
import { emit, events, nameOf, setImage, setResult, state } from "./state.js";

const kRowsShown = 8;

export function parseRoi(text) {
  const parts = text.split(",").map((part) => Number(part.trim()));
  if (parts.length !== 4 || parts.some((n) => !Number.isFinite(n)) || parts[2] <= 0 || parts[3] <= 0) {
    return null;
  }
  const [x, y, width, height] = parts;
  return { x, y, width, height };
}

// What the canvas shows: its scale (set when the image is drawn), the region, the zoom
// (overlay.js's zoomAbout: which part of the image is shown), a drag or pan in progress, whether
// a finger draws a region, and whether every row of the charts is shown.
const scene = { view: null, roi: null, zoom: kWholeImage, dragStart: null, panFrom: null,
  drawing: false, showAll: false };
// The requests: a sequence number so that only the newest answer is shown, the object of the last
// (so leaving the field unchanged re-asks nothing), and the question in flight with its image (so
// a repeat of it is not sent again).
const asking = { sequence: 0, sentObject: null, asked: null, askedImage: null };
let webcam = null;

const canvas = () => $("scene");
const say = (text, kind = "") => {
  $("recognize-status").textContent = text;
  $("recognize-status").className = "status " + kind;
};

function redraw(pending) {
  if (!state.image) return;
  const { bitmap } = state.image;
  const width = $("drop-zone").clientWidth - 2;
  // On a phone the image leaves room for the answer under it.
  const share = window.innerWidth <= 860 ? 0.42 : 0.62;
  const scale = fitScale(bitmap.width, bitmap.height, width, Math.max(200, window.innerHeight * share));
  scene.view = sizeCanvas(canvas(), bitmap, scale);
  const hand = state.result ? state.result.hand : null;
  const overlay = { show: $("overlay-on").checked, opacity: Number($("overlay-opacity").value) };
  const drawn = drawScene(canvas(), scene.view,
    { bitmap, hand, roi: pending || scene.roi, zoom: scene.zoom, overlay });
  canvas().dataset.landmarks = String(drawn);
  canvas().dataset.zoom = scene.zoom.zoom.toFixed(2);
  $("zoom-fit").disabled = scene.zoom.zoom === 1;
  canvas().dataset.box = hand && hand.box ? "drawn" : "none";
  canvas().setAttribute("aria-label", `${state.image.name}, ${bitmap.width} by ${bitmap.height} pixels` +
    (hand ? `, ${hand.handedness || ""} hand outlined with ${drawn} landmarks` : ""));
}

function showImageChrome() {
  const has = Boolean(state.image);
  canvas().hidden = !has;
  $("drop-hint").hidden = has;
  $("image-actions").hidden = !has;
  $("view-tools").hidden = !has;
  const original = has && state.image.original;
  $("image-name").textContent = !has ? "" : original
    ? `${state.image.name} · ${original.width}×${original.height}, sent shrunk to ` +
      `${state.image.bitmap.width}×${state.image.bitmap.height}`
    : `${state.image.name} · ${state.image.bitmap.width}×${state.image.bitmap.height}`;
}

async function useImage(blob, name) {
  try {
    scene.roi = null;
    $("roi").value = "";
    if (await setImage(blob, name) && !$("object").value.trim()) {
      $("object").focus();  // what to do next: name the object (Enter sends)
    }
  } catch (error) {
    say(error.message, "error");
  }
}

// The request's form: the image, the object, the affordance kind, smoothing and the region.
function recognizeForm(image, region) {
  const data = new FormData();
  data.append("image", image.blob, image.name);
  asking.sentObject = $("object").value.trim();
  data.append("object", asking.sentObject);
  const task = $("task").value.trim();
  if (task) data.append("task", task);
  const instruction = $("instruction").value.trim();
  if (instruction) data.append("instruction", instruction);
  data.append("affordance", $("affordance-kind").value);
  const smoothing = Number($("smoothing").value);
  if (smoothing > 0) data.append("smoothing", String(smoothing));
  if (region) data.append("roi", [region.x, region.y, region.width, region.height].map(Math.round).join(","));
  return data;
}

async function recognize() {
  if (!state.image) {
    say("Choose, drop or paste an image first.", "error");
    return;
  }
  const region = parseRoi($("roi").value);
  if ($("roi").value.trim() && !region) {
    say("The region must be four numbers x,y,width,height in pixels (width and height above 0), " +
      "or empty for the whole image.", "error");
    $("roi").focus();
    return;
  }
  const form = $("recognize-form");
  // One question, one request: Enter in the object field both changes it and submits.
  const question = JSON.stringify([$("object").value.trim(), $("task").value.trim(),
    $("instruction").value.trim(), $("affordance-kind").value,
    $("smoothing").value, $("roi").value.trim()]);
  if (state.image === asking.askedImage && question === asking.asked && form.hasAttribute("aria-busy")) return;
  asking.asked = question;
  asking.askedImage = state.image;
  const mine = ++asking.sequence;
  const image = state.image;  // the answer belongs to this image, or to none
  const data = recognizeForm(image, region);
  say("Recognizing…", "busy");
  form.setAttribute("aria-busy", "true");
  $("result-area").classList.add("pending");  // what is shown is the previous question's
  try {
    const { body } = await request("POST", "/v1/recognize", { body: data });
    if (mine !== asking.sequence || image !== state.image) return;  // a newer request is on its way
    setResult(body);
    say("");
  } catch (error) {
    if (mine !== asking.sequence || image !== state.image) return;
    // No answer to this question: the previous one must not pass for it.
    setResult(null);
    say(error instanceof ApiError ? `${error.message} (${error.status})` : error.message, "error");
  } finally {
    if (mine === asking.sequence) $("result-area").classList.remove("pending");
    if (mine === asking.sequence) form.removeAttribute("aria-busy");
  }
}

function handCaption(result) {
  const hand = result.hand;
  if (hand) {
    const parts = [`${hand.handedness || "a"} hand, detector score ${hand.score.toFixed(2)}`];
    if (typeof hand.quality === "number") {
      parts.push(`landmark quality ${hand.quality.toFixed(2)}` + (answerDoubt(result).lowQuality
        ? " (low: the landmarks, and with them the grasp, may be wrong)" : ""));
    }
    if (hand.hands_found > 1) parts.push(`${hand.hands_found} hands found`);
    if (hand.selection) parts.push(hand.selection);
    return parts.join("; ");
  }
  if (result.model.kind === "image_cnn") {
    return `${result.model.name} classifies the whole image; it does not locate hands.`;
  }
  return "No hand found in this image.";
}

// The answer in words: the grasp, its probability, the doubt, the explanation and the notes.
function renderAnswer(result) {
  $("result").dataset.object = result.object.query;
  $("result").dataset.image = state.image.name;
  const doubt = answerDoubt(result);
  const words = headline(result, nameOf);
  $("result").dataset.doubt = doubt.kind;
  $("result").classList.toggle("doubtful", doubt.kind !== "answer" || doubt.lowQuality);
  $("answer-name").textContent = words.name;
  $("answer-id").textContent = doubt.kind === "answer" || doubt.kind === "close" ? result.grasp : "";
  $("answer-p").textContent = result.probability.toFixed(3);
  $("answer-p-line").hidden = doubt.kind !== "answer" && doubt.kind !== "close";
  $("answer-doubt").textContent = words.detail;
  $("explanation").textContent = explainFusion(result, nameOf);
  $("notes").replaceChildren(...result.notes.map((note) =>
    Object.assign(document.createElement("li"), { textContent: note })));
  $("hand-caption").textContent = handCaption(result);
}

// The object as the server read it: the nearest known name for a misspelled one, or its edit link.
function renderObjectLinks(result) {
  const meant = result.object.known || !result.object.query ? null
    : nearestName(result.object.query, state.objects.flatMap((o) => [o.name, ...o.aliases]));
  $("did-you-mean").hidden = !meant;
  $("did-you-mean").textContent = meant ? `Did you mean “${meant}”?` : "";
  $("did-you-mean").dataset.name = meant || "";
  $("edit-object").hidden = !result.object.known;
  $("edit-object").textContent = result.object.known ? `edit ${result.object.name}` : "";
}

// The three distributions, their scope, and the model's timings.
function renderCharts(result) {
  const labels = Object.keys(result.fused).length;
  const rows = chartRows(result, scene.showAll ? 0 : kRowsShown);
  for (const name of ["classifier", "affordance", "fused"]) {
    renderChart($(`chart-${name}`).querySelector("ol"), { distribution: result[name], rows, nameOf });
  }
  const task = result.affordance_source && result.affordance_source.task;
  $("affordance-caption").textContent = result.affordance_used
    ? `· ${result.object.name}${task ? ` for ${task}` : ""}` : "· the prior (no affordance)";
  $("chart-scope").textContent = `Over the model's ${labels} grasp types` +
    (rows.length < labels ? `; showing ${rows.length}` : "") + ".";
  const toggle = $("show-all-rows");
  toggle.hidden = labels <= kRowsShown;
  toggle.textContent = scene.showAll ? `Show the top ${kRowsShown}` : `Show all ${labels}`;
  $("model-line").textContent = `Model ${result.model.name} (${result.model.kind}) · ` +
    Object.entries(result.timings_ms).map(([stage, ms]) => `${stage} ${ms.toFixed(1)} ms`).join(" · ");
}

function render() {
  const result = state.result;
  redraw();
  $("result").hidden = !result;
  // Charts and captions belong to a result: with none, none are shown.
  $("result-area").hidden = !result;
  if (!result) {
    $("hand-caption").textContent = "";
    return;
  }
  renderAnswer(result);
  renderCharts(result);
  renderObjectLinks(result);
}

function imagePoint(event) {
  const box = canvas().getBoundingClientRect();
  const { zoom, view } = scene;
  const x = zoom.x + (event.clientX - box.left) / (view.cssScale * zoom.zoom);
  const y = zoom.y + (event.clientY - box.top) / (view.cssScale * zoom.zoom);
  const { width, height } = state.image.bitmap;
  return [Math.min(width, Math.max(0, x)), Math.min(height, Math.max(0, y))];
}

function regionBetween(a, b) {
  return { x: Math.min(a[0], b[0]), y: Math.min(a[1], b[1]),
    width: Math.abs(a[0] - b[0]), height: Math.abs(a[1] - b[1]) };
}

// A mouse drag always draws a region; a finger or a pen only in the drawing mode, so that on a
// phone a swipe over the image scrolls the page.
function setDrawing(on) {
  scene.drawing = on;
  canvas().classList.toggle("drawing", on);
  $("draw-region").setAttribute("aria-pressed", String(on));
  $("draw-region").textContent = on ? "Drag on the image…" : "Draw a region";
}

function zoomBy(factor, clientX, clientY) {
  if (!scene.view || !state.image) return;
  const box = canvas().getBoundingClientRect();
  const cx = ((clientX ?? box.left + box.width / 2) - box.left) / scene.view.cssScale;
  const cy = ((clientY ?? box.top + box.height / 2) - box.top) / scene.view.cssScale;
  scene.zoom = zoomAbout(scene.zoom, factor, cx, cy, state.image.bitmap.width, state.image.bitmap.height);
  redraw();
}

function wireZoom() {
  canvas().addEventListener("wheel", (event) => {
    if (!scene.view) return;
    event.preventDefault();
    zoomBy(event.deltaY < 0 ? 1.25 : 0.8, event.clientX, event.clientY);
  }, { passive: false });
  $("zoom-in").addEventListener("click", () => zoomBy(1.5));
  $("zoom-out").addEventListener("click", () => zoomBy(1 / 1.5));
  $("zoom-fit").addEventListener("click", () => {
    scene.zoom = kWholeImage;
    redraw();
  });
  for (const id of ["overlay-on", "overlay-opacity"]) $(id).addEventListener("input", () => redraw());
}

// Zoomed in, a mouse drag pans (a region is drawn in the drawing mode then).
function onPointerDown(event) {
  if (!scene.view) return;
  if (event.pointerType === "mouse" && scene.zoom.zoom > 1 && !scene.drawing) {
    scene.panFrom = { clientX: event.clientX, clientY: event.clientY, x: scene.zoom.x, y: scene.zoom.y };
    return;
  }
  if (event.pointerType !== "mouse" && !scene.drawing) return;
  scene.dragStart = imagePoint(event);
  try {
    canvas().setPointerCapture(event.pointerId);
  } catch {
    // A pointer the browser no longer tracks: the drag still works while over the image.
  }
}

function onPointerMove(event) {
  const { panFrom } = scene;
  if (panFrom) {
    const per = scene.view.cssScale * scene.zoom.zoom;
    scene.zoom = clampZoom({ zoom: scene.zoom.zoom, x: panFrom.x - (event.clientX - panFrom.clientX) / per,
      y: panFrom.y - (event.clientY - panFrom.clientY) / per },
    state.image.bitmap.width, state.image.bitmap.height);
    redraw();
    return;
  }
  if (scene.dragStart) redraw(regionBetween(scene.dragStart, imagePoint(event)));
}

function onPointerUp(event) {
  if (scene.panFrom) {
    scene.panFrom = null;
    return;
  }
  if (!scene.dragStart) return;
  const region = regionBetween(scene.dragStart, imagePoint(event));
  scene.dragStart = null;
  const per = scene.view.cssScale * scene.zoom.zoom;
  if (region.width * per < 6 || region.height * per < 6) {
    redraw();
    return;
  }
  scene.roi = region;
  $("roi").value = [region.x, region.y, region.width, region.height].map(Math.round).join(",");
  setDrawing(false);
  recognize();
}

function wireRegion() {
  $("draw-region").addEventListener("click", () => setDrawing(!scene.drawing));
  canvas().addEventListener("pointerdown", onPointerDown);
  canvas().addEventListener("pointermove", onPointerMove);
  canvas().addEventListener("pointerup", onPointerUp);
  $("clear-roi").addEventListener("click", () => {
    scene.roi = null;
    $("roi").value = "";
    recognize();
  });
  $("roi").addEventListener("change", () => {
    scene.roi = parseRoi($("roi").value);
    recognize();
  });
}

function cameraButtons(on) {
  $("webcam").hidden = !on;
  $("take-frame").hidden = !on;
  $("stop-camera").hidden = !on;
  for (const id of ["webcam-start", "webcam-again"]) $(id).hidden = on;
  if (on) {
    canvas().hidden = true;
    $("drop-hint").hidden = true;
  } else {
    showImageChrome();
  }
}

async function startCamera() {
  const reason = Webcam.unavailableReason();
  if (reason) return say(`No webcam: ${reason}.`, "error");
  try {
    cameraButtons(true);
    await webcam.start();
    $("take-frame").focus();
  } catch (error) {
    cameraButtons(false);
    say(`The camera did not start: ${error.message}`, "error");
  }
}

// Where images come from: a file, a drop or paste, or a frame of the webcam.
function wireImageSources() {
  acceptImages($("drop-zone"), $("file"), useImage, (message) => say(message, "error"));
  $("choose-image").addEventListener("click", () => $("file").click());
  $("choose-another").addEventListener("click", () => $("file").click());
  $("webcam-start").addEventListener("click", startCamera);
  $("webcam-again").addEventListener("click", startCamera);
  $("take-frame").addEventListener("click", async () => {
    try {
      const blob = await webcam.frame();
      webcam.stop();
      cameraButtons(false);
      await useImage(blob, `webcam-${new Date().toISOString().slice(11, 19).replaceAll(":", "")}.jpg`);
    } catch (error) {
      say(error.message, "error");
    }
  });
  $("stop-camera").addEventListener("click", () => {
    webcam.stop();
    cameraButtons(false);
  });
}

// The question's fields, and the links of the answer that change it.
function wireQuestion() {
  $("recognize-form").addEventListener("submit", (event) => {
    event.preventDefault();
    recognize();
  });
  $("object").addEventListener("change", () => {
    state.object = $("object").value.trim();
    if (state.image && state.object !== asking.sentObject) recognize();
  });
  $("affordance-kind").addEventListener("change", () => state.image && recognize());
  $("smoothing").addEventListener("input", () => {
    $("smoothing-value").textContent = Number($("smoothing").value).toFixed(2);
  });
  $("smoothing").addEventListener("change", () => state.image && recognize());
  $("did-you-mean").addEventListener("click", () => {
    $("object").value = $("did-you-mean").dataset.name;
    state.object = $("object").value;
    recognize();
  });
  $("edit-object").addEventListener("click", () => {
    if (state.result && state.result.object.known) emit("edit-object", { name: state.result.object.name });
  });
  $("show-all-rows").addEventListener("click", () => {
    scene.showAll = !scene.showAll;
    render();
  });
}

// What the rest of the page changes: a new image, a result, an edited affordance, a chosen object.
function wirePageEvents() {
  events.addEventListener("image", () => {
    scene.zoom = kWholeImage;
    showImageChrome();
    render();
    recognize();
  });
  events.addEventListener("result", render);
  // An edit in the affordance editor changes what the same image and object give.
  events.addEventListener("affordances-changed", () => state.image && recognize());
  events.addEventListener("object-chosen", () => {
    if ($("object").value.trim() === state.object) return;
    $("object").value = state.object;
    if (state.image) recognize();
  });
  new ResizeObserver(() => redraw()).observe($("drop-zone"));
}

export function initRecognize() {
  webcam = new Webcam($("webcam"));
  wireZoom();
  wireRegion();
  wireImageSources();
  wireQuestion();
  wirePageEvents();
  return { useImage, recognize };
}
