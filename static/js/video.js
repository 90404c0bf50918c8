// The Video view: a video sent to POST /v1/recognize/video as NDJSON, its frames shown as they
// arrive, the segments on a timeline coloured by grasp type, and a slider that shows a frame's
// hand (its landmarks) and its fused distribution. A segment clicked is labelled: its frames
// are sent to POST /v1/annotations/video with the grasp chosen, each stored as an annotation.
import { ApiError, apiKey, askForKey, request } from "./api.js";
import { $ } from "./dom.js";
import { kHandConnections } from "./overlay.js";
import { nameOf, state } from "./state.js";


// A colour per grasp type, the same for a type wherever it appears.
export function graspColour(id) {
  let hash = 0;
  for (const c of id) hash = (hash * 31 + c.charCodeAt(0)) >>> 0;
  return `hsl(${hash % 360}, 60%, 42%)`;
}

// The NDJSON lines complete in `text`, and the rest (a line still arriving).
export function splitLines(text) {
  const end = text.lastIndexOf("\n");
  if (end < 0) return { lines: [], rest: text };
  return { lines: text.slice(0, end).split("\n").filter((l) => l.trim()), rest: text.slice(end + 1) };
}

const run = { header: null, frames: [], segments: [], file: null, chosen: -1 };

function say(text, kind = "") {
  $("video-status").textContent = text;
  $("video-status").className = "status " + kind;
}

function drawTimeline() {
  const timeline = $("video-timeline");
  const seconds = run.header ? Math.max(run.header.video.seconds, 1e-6) : 1;
  const parts = run.segments.map((segment, i) => {
    const div = document.createElement("div");
    div.className = i === run.chosen ? "segment chosen" : "segment";
    div.addEventListener("click", () => choose(i));
    div.style.left = `${(100 * segment.start) / seconds}%`;
    div.style.width = `${(100 * (segment.end - segment.start)) / seconds}%`;
    div.style.background = graspColour(segment.grasp);
    div.dataset.grasp = segment.grasp;
    div.textContent = nameOf(segment.grasp);
    div.title = `${nameOf(segment.grasp)}, ${segment.start.toFixed(2)}–${segment.end.toFixed(2)} s, ` +
      `mean p ${segment.mean_probability.toFixed(2)}`;
    return div;
  });
  const cursor = document.createElement("div");
  cursor.className = "cursor";
  const frame = run.frames[Number($("video-scrub").value)];
  cursor.style.left = frame ? `${(100 * frame.time) / seconds}%` : "0";
  timeline.replaceChildren(...parts, cursor);
}

// The time of the video's frame `index`, as the server sampled it.
function timeOf(index) {
  const frame = run.frames.find((f) => f.index === index);
  return frame ? frame.time : null;
}

function choose(i) {
  run.chosen = i;
  const segment = run.segments[i];
  const select = $("video-label-grasp");
  select.replaceChildren(...state.graspTypes.map((type) => {
    const option = document.createElement("option");
    option.value = type.id;
    option.textContent = type.name;
    return option;
  }));
  select.value = segment.grasp;
  $("video-label-segment").textContent = `frames ${segment.first_frame}–${segment.last_frame} ` +
    `(${segment.start.toFixed(2)}–${segment.end.toFixed(2)} s), read as ${nameOf(segment.grasp)}:`;
  $("video-label").hidden = false;
  drawTimeline();
}

async function labelSegment() {
  const segment = run.segments[run.chosen];
  if (!segment || !run.file) return;
  const form = new FormData();
  form.append("video", run.file, run.file.name);
  const object = $("video-object").value.trim();
  if (object) form.append("object", object);
  const fps = $("video-fps").value.trim();
  if (fps) form.append("fps", fps);
  form.append("grasp", $("video-label-grasp").value);
  form.append("from", String(timeOf(segment.first_frame) ?? segment.start));
  form.append("to", String(timeOf(segment.last_frame) ?? segment.end));
  form.append("subject", $("video-label-subject").value.trim());
  // No source: the server's is the video's own (video:<its hash>), so two files of one name
  // never relabel each other's frames, and labelling this one again relabels its own.
  say(`labelling frames ${segment.first_frame}–${segment.last_frame}…`);
  try {
    const { body } = await request("POST", "/v1/annotations/video", { body: form });
    const source = (body.annotations[0]?.source ?? "").replace(/#\d+$/, "");
    say(`stored ${body.frames} annotation${body.frames === 1 ? "" : "s"} of ` +
      `${nameOf($("video-label-grasp").value)} (source ${source}#frame)`, "ok");
  } catch (error) {
    say(error.message, "error");
  }
}

function showFrame(index) {
  const frame = run.frames[index];
  if (!frame) return;
  const canvas = $("video-hand");
  const context = canvas.getContext("2d");
  context.clearRect(0, 0, canvas.width, canvas.height);
  const video = run.header.video;
  const scale = Math.min(canvas.width / video.width, canvas.height / video.height);
  const hand = frame.hand;
  canvas.dataset.landmarks = hand ? String(hand.landmarks.length) : "0";
  if (hand) {
    const at = (i) => [hand.landmarks[i][0] * scale, hand.landmarks[i][1] * scale];
    context.strokeStyle = graspColour(frame.grasp || "");
    context.lineWidth = 2;
    for (const [a, b] of kHandConnections) {
      context.beginPath();
      context.moveTo(...at(a));
      context.lineTo(...at(b));
      context.stroke();
    }
  }
  const runs = frame.network_runs;
  $("video-frame-info").textContent = `frame ${frame.index} at ${frame.time.toFixed(2)} s: ` +
    (hand ? `${nameOf(frame.grasp)} (p ${frame.probability.toFixed(2)})` : "no hand") +
    ` · palm detector ${runs.palm_detector ?? 0}, landmark model ${runs.landmark_model ?? 0}`;
  const rows = run.header.labels.map((id, i) => ({ id, p: frame.fused[i] }))
    .sort((a, b) => b.p - a.p).slice(0, 5);
  $("video-distribution").replaceChildren(...rows.map((row) => {
    const li = document.createElement("li");
    li.textContent = `${nameOf(row.id)} ${(100 * row.p).toFixed(1)}%`;
    return li;
  }));
  drawTimeline();
}

function take(line) {
  const message = JSON.parse(line);
  if (message.error) throw new Error(message.error.message);
  if (message.type === "video") {
    run.header = message;
  } else if (message.type === "frame") {
    run.frames.push(message);
    const scrub = $("video-scrub");
    scrub.max = String(run.frames.length - 1);
    scrub.disabled = false;
    say(`${run.frames.length} of ${run.header.video.sampled_frames || "?"} frames…`);
    if (run.frames.length === 1) showFrame(0);
  } else if (message.type === "segments") {
    run.segments = message.segments;
    drawTimeline();
  }
}

async function send(file) {
  Object.assign(run, { header: null, frames: [], segments: [], file, chosen: -1 });
  $("video-label").hidden = true;
  $("video-scrub").disabled = true;
  $("video-timeline").replaceChildren();
  const form = new FormData();
  form.append("video", file, file.name);
  const object = $("video-object").value.trim();
  if (object) form.append("object", object);
  const fps = $("video-fps").value.trim();
  if (fps) form.append("fps", fps);
  const headers = { Accept: "application/x-ndjson" };
  if (apiKey()) headers.Authorization = `Bearer ${apiKey()}`;
  say(`sending ${file.name}…`);
  try {
    let response = await fetch("/v1/recognize/video", { method: "POST", body: form, headers });
    while (response.status === 401) {
      const key = await askForKey(headers.Authorization ? "refused" : "needed");
      if (!key) break;
      headers.Authorization = `Bearer ${key}`;
      response = await fetch("/v1/recognize/video", { method: "POST", body: form, headers });
    }
    if (!response.ok) {
      const body = await response.json().catch(() => null);
      const error = body && body.error;
      throw new ApiError(response.status, error ? error.code : `http_${response.status}`,
        error ? error.message : `${response.status} ${response.statusText}`, body);
    }
    const reader = response.body.getReader();
    const decoder = new TextDecoder();
    let pending = "";
    for (;;) {
      const { value, done } = await reader.read();
      pending += decoder.decode(value || new Uint8Array(), { stream: !done });
      const { lines, rest } = splitLines(done ? pending + "\n" : pending);
      pending = rest;
      lines.forEach(take);
      if (done) break;
    }
    say(`${run.frames.length} frames, ${run.segments.length} segment` +
      `${run.segments.length === 1 ? "" : "s"}`, "ok");
    document.getElementById("view-video").dataset.done = "true";
  } catch (error) {
    say(error.message, "error");
  }
}

export function initVideo() {
  $("video-file").addEventListener("change", () => {
    const file = $("video-file").files[0];
    if (file) {
      document.getElementById("view-video").dataset.done = "false";
      send(file);
    }
  });
  $("video-scrub").addEventListener("input", () => showFrame(Number($("video-scrub").value)));
  $("video-label-send").addEventListener("click", labelSegment);
}
