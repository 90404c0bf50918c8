// The Label view: say which grasp the current image really shows and store it as an annotation
// (POST /v1/annotations), one per image. Keys 1-9 pick the likeliest types of the image's
// recognition, u undoes this image's label; several files make a queue (← and → move in it).
import { ApiError, get, request } from "./api.js";
import { likeliest } from "./distribution.js";
import { acceptImages } from "./image_source.js";
import { $ } from "./dom.js";
import { drawScene, fitScale, sizeCanvas } from "./overlay.js";
import { emit, events, nameOf, setImage, state } from "./state.js";

const kShortcuts = 9;
const kSubjectStorage = "grasp.subject";
const kPurposeStorage = "grasp.purpose";

// What each purpose does to the server, said before the label is saved.
export const purposeNotes = {
  affordance: "Counts toward the object’s affordance: one more observation of this grasp on " +
    "this object (the object is created if new), so later answers for it change. Also a " +
    "training example. The default.",
  training: "An example for training a learned head only: the object’s affordance and " +
    "today’s answers do not change.",
  evaluation: "Held out for evaluation: changes nothing, is never trained on, and is what " +
    "POST /v1/evaluate measures.",
};
const purposeWords = { affordance: "counts toward the affordance", training: "training only",
  evaluation: "held out for evaluation" };
const kListed = 25;

// "Medium Wrap", "medium-wrap" and "medium_wrap" all name medium_wrap.
export function graspIdOf(text, types) {
  const key = (s) => s.toLowerCase().replace(/[\s_-]+/g, "_").trim();
  const wanted = key(text);
  const type = types.find((t) => key(t.id) === wanted || key(t.name) === wanted ||
    (t.aliases || []).some((alias) => key(alias) === wanted));
  return type ? type.id : text.trim();
}

// The source an image's annotation is stored under: one annotation per image, relabelling
// replaces it.
export const sourceOf = (prefix, name, size) => `${prefix || "web"}:${name}:${size}`;

// The view's state: the grasps the keys 1-9 pick, the annotation saved for each image (source ->
// annotation, for undo) and a small picture of it (for the table), whether a save is in flight,
// and the files of a queue with where in it the page is.
const labelling = { choices: [], saved: new Map(), thumbnails: new Map(), busy: false, queue: [],
  at: -1, isActive: () => false };

const currentSource = () => state.image
  ? sourceOf($("label-source").value.trim(), state.image.name, state.image.blob.size) : "";
const purpose = () => document.querySelector('input[name="purpose"]:checked').value;
const showPurpose = () => { $("label-purpose-note").textContent = purposeNotes[purpose()]; };
const say = (text, kind = "") => {
  $("label-status").textContent = text;
  $("label-status").className = "status " + kind;
};

// The image shown, 48 px high, as a data URL.
function thumbnail() {
  const { bitmap } = state.image;
  const small = document.createElement("canvas");
  small.height = 48;
  small.width = Math.max(1, Math.round(48 * bitmap.width / bitmap.height));
  small.getContext("2d").drawImage(bitmap, 0, 0, small.width, small.height);
  return small.toDataURL("image/jpeg", 0.8);
}

function drawImage() {
  const canvas = $("label-scene");
  const has = Boolean(state.image);
  canvas.hidden = !has;
  $("label-hint").hidden = has;
  $("label-image-name").textContent = has ? state.image.name : "";
  if (!has) return;
  const { bitmap } = state.image;
  const zone = $("label-drop");
  const scale = fitScale(bitmap.width, bitmap.height, zone.clientWidth - 2, 360);
  const view = sizeCanvas(canvas, bitmap, scale);
  drawScene(canvas, view, { bitmap, hand: state.result ? state.result.hand : null, roi: null });
}

function choiceButton(id, index, result) {
  const button = document.createElement("button");
  button.type = "button";
  button.className = "choice";
  button.dataset.grasp = id;
  button.setAttribute("aria-keyshortcuts", String(index + 1));
  button.innerHTML = `<kbd></kbd><span class="choice-name"></span><span class="choice-p"></span>`;
  button.querySelector("kbd").textContent = String(index + 1);
  button.querySelector(".choice-name").textContent = nameOf(id);
  button.querySelector(".choice-p").textContent = result.fused[id].toFixed(2);
  button.addEventListener("click", () => annotate(id));
  return button;
}

function renderChoices() {
  const result = state.result;
  // A slot only for a type with probability: a key must never pick a type the answer rules out.
  const choices = result ? likeliest(result.fused, kShortcuts).filter((id) => result.fused[id] > 0) : [];
  labelling.choices = choices;
  $("likeliest").replaceChildren(...choices.map((id, index) => choiceButton(id, index, result)));
  $("likeliest-hint").textContent = !state.image
    ? "Choose an image first: here, or in Recognize."
    : result && choices.length ? `Press ${choices.length === 1 ? "1" : `1–${choices.length}`} for the likeliest ` +
      "types by the fused answer (only types it gives some probability), or name any other type below."
      : result ? "The answer gives no type any probability: name the type below."
      : "Recognizing the image to suggest the likeliest types…";
}

// A Delete button asked twice: the first click asks, the second deletes.
function deleteButton(id) {
  const remove = Object.assign(document.createElement("button"),
    { type: "button", className: "link danger", textContent: "Delete" });
  remove.setAttribute("aria-label", `Delete annotation ${id}`);
  remove.addEventListener("click", () => {
    if (remove.dataset.confirm !== "yes") {
      remove.dataset.confirm = "yes";
      remove.textContent = `Delete ${id}? Yes`;
      return;
    }
    removeAnnotation(id);
  });
  remove.addEventListener("blur", () => {
    remove.dataset.confirm = "";
    remove.textContent = "Delete";
  });
  return remove;
}

function annotationRow(a) {
  const row = document.createElement("tr");
  row.dataset.id = String(a.id);
  for (const text of [a.id, a.object, nameOf(a.grasp), a.subject || "", a.source || "",
    a.purpose || "affordance",
    String(a.created_at || "").replace("T", " ").replace(/\.\d+/, "")]) {
    row.append(Object.assign(document.createElement("td"), { textContent: String(text) }));
  }
  // The image, when this page labelled it: beside the object, so the columns stay put.
  if (labelling.thumbnails.has(a.source)) {
    const picture = Object.assign(document.createElement("img"),
      { src: labelling.thumbnails.get(a.source), alt: "", className: "thumbnail" });
    row.children[1].prepend(picture);
  }
  const cell = document.createElement("td");
  cell.append(deleteButton(a.id));
  row.append(cell);
  return row;
}

async function listAnnotations() {
  try {
    const { body } = await get("/v1/annotations");
    const items = [...body.annotations].sort((a, b) =>
      String(b.created_at).localeCompare(String(a.created_at)) || (b.id > a.id ? 1 : -1));
    $("annotation-count").textContent = String(body.count ?? items.length);
    $("annotation-rows").replaceChildren(...items.slice(0, kListed).map(annotationRow));
    $("annotations-missing").hidden = true;
  } catch (error) {
    if (error instanceof ApiError && error.status === 404) {
      $("annotations-missing").hidden = false;
      $("annotations-missing").textContent =
        "This server has no annotations endpoint (GET /v1/annotations answered 404): labels cannot be stored here yet.";
    }
  }
}

// The annotation's form. One annotation per image: its source names the image, and a new label
// replaces the old.
function annotationForm(grasp, object, why, source) {
  const data = new FormData();
  data.append("image", state.image.blob, state.image.name);
  data.append("object", object);
  data.append("grasp", grasp);
  const subject = $("label-subject").value.trim();
  if (subject) data.append("subject", subject);
  data.append("source", source);
  data.append("replace", "true");
  data.append("purpose", why);
  return data;
}

async function annotate(grasp) {
  if (labelling.busy) return;
  if (!state.image) return say("Choose an image to label first.", "error");
  const object = $("label-object").value.trim();
  const why = purpose();
  if (!object && why === "affordance") {
    $("label-object").focus();
    return say("Name the object in the image first: a label for the affordance counts toward it.", "error");
  }
  const source = currentSource();
  const data = annotationForm(grasp, object, why, source);
  labelling.busy = true;
  say(`Saving ${nameOf(grasp)}…`, "busy");
  try {
    const { body } = await request("POST", "/v1/annotations", { body: data });
    const replaced = labelling.saved.has(source);
    labelling.saved.set(source, body);
    labelling.thumbnails.set(source, thumbnail());
    const what = body.object || "the object";
    say(`Saved annotation ${body.id} (${purposeWords[body.purpose] || body.purpose}): ${what} grasped with ${nameOf(body.grasp)}.` +
      (replaced ? " It replaces this image's earlier label." : ""), "ok");
    $("undo-label").hidden = false;
    $("other-grasp").value = "";
    listAnnotations();
  } catch (error) {
    say(`Not saved: ${error.message}${error.status ? ` (${error.status})` : ""}`, "error");
  } finally {
    labelling.busy = false;
  }
}

async function removeAnnotation(id) {
  try {
    await request("DELETE", `/v1/annotations/${encodeURIComponent(id)}`);
    for (const [source, annotation] of labelling.saved) {
      if (annotation.id === id) labelling.saved.delete(source);
    }
    $("undo-label").hidden = !labelling.saved.has(currentSource());
    say(`Removed annotation ${id}.`, "ok");
    listAnnotations();
  } catch (error) {
    say(`Not removed: ${error.message}`, "error");
  }
}

// Undo touches only the image shown: its own label, not the last one saved anywhere.
function undo() {
  const mine = labelling.saved.get(currentSource());
  if (mine) removeAnnotation(mine.id);
}

async function show(blob, name) {
  try {
    await setImage(blob, name);
  } catch (error) {
    say(error.message, "error");
  }
}

function renderQueue() {
  const { queue, at } = labelling;
  $("label-queue").hidden = queue.length < 2;
  $("queue-position").textContent = queue.length ? `${at + 1} of ${queue.length}` : "";
  $("queue-previous").disabled = at <= 0;
  $("queue-next").disabled = at >= queue.length - 1;
  $("queue-skip").disabled = at >= queue.length - 1;
}

async function go(index, how) {
  if (index < 0 || index >= labelling.queue.length) return;
  labelling.at = index;
  renderQueue();
  // The object of the last image is not carried over unannounced: name this one's.
  $("label-object").value = "";
  state.object = "";
  await show(labelling.queue[index], labelling.queue[index].name);
  const { queue, at } = labelling;  // another move may have come meanwhile
  say(`${how} ${queue[at].name} (${at + 1} of ${queue.length}): name its object, then its grasp.`);
  $("undo-label").hidden = !labelling.saved.has(currentSource());
}

// One image, several files or a folder (its images, in name order, as the queue).
function wireImageSources() {
  acceptImages($("label-drop"), $("label-file"), (blob, name) => {
    labelling.queue = [];
    labelling.at = -1;
    renderQueue();
    show(blob, name);
  }, (message) => say(message, "error"), (files) => {
    labelling.queue = files;
    go(0, "A queue of " + files.length + " images. First:");
  });
  $("label-choose-folder").addEventListener("click", () => $("label-folder").click());
  $("label-folder").addEventListener("change", () => {
    const images = Array.from($("label-folder").files).filter((f) => f.type.startsWith("image/"))
      .sort((a, b) => (a.webkitRelativePath || a.name).localeCompare(b.webkitRelativePath || b.name));
    $("label-folder").value = "";
    if (images.length === 0) return say("That folder holds no images.", "error");
    labelling.queue = images;
    go(0, `A folder of ${images.length} image${images.length === 1 ? "" : "s"}. First:`);
  });
  $("queue-next").addEventListener("click", () => go(labelling.at + 1, "Next:"));
  $("queue-previous").addEventListener("click", () => go(labelling.at - 1, "Back to"));
  $("queue-skip").addEventListener("click", () => go(labelling.at + 1, "Skipped; next:"));
  $("label-choose").addEventListener("click", () => $("label-file").click());
}

// The label's fields: another grasp by name, undo, the object, the purpose and the subject (the
// last two remembered across visits).
function wireFields() {
  $("label-other").addEventListener("submit", (event) => {
    event.preventDefault();
    const text = $("other-grasp").value.trim();
    if (!text) return say("Name a grasp type, or press one of the number keys.", "error");
    annotate(graspIdOf(text, state.graspTypes));
  });
  $("undo-label").addEventListener("click", undo);
  $("label-object").addEventListener("change", () => {
    state.object = $("label-object").value.trim();
    emit("object-chosen");
  });
  const remembered = localStorage.getItem(kPurposeStorage);
  const radio = document.querySelector(`input[name="purpose"][value="${remembered}"]`);
  if (radio) radio.checked = true;
  showPurpose();
  for (const input of document.querySelectorAll('input[name="purpose"]')) {
    input.addEventListener("change", () => {
      localStorage.setItem(kPurposeStorage, purpose());
      showPurpose();
    });
  }
  $("label-subject").value = localStorage.getItem(kSubjectStorage) || "";
  $("label-subject").addEventListener("change", () =>
    localStorage.setItem(kSubjectStorage, $("label-subject").value.trim()));
}

// The keys work wherever the focus is: Escape leaves a field; a digit is a grasp even in the
// object field (never typed into it); in the other fields letters and digits are text.
function onKey(event) {
  if (!labelling.isActive() || event.ctrlKey || event.metaKey || event.altKey) return;
  const target = event.target;
  const inField = target.closest && target.closest("input, textarea, select");
  if (target.closest && target.closest("dialog")) return;
  if (event.key === "Escape" && inField) {
    target.blur();
    return;
  }
  const digit = /^[1-9]$/.test(event.key);
  if (inField && !(digit && target.id === "label-object")) return;
  const { choices, queue, at } = labelling;
  if (digit) {
    event.preventDefault();
    if (choices[Number(event.key) - 1]) annotate(choices[Number(event.key) - 1]);
  } else if (event.key === "u") {
    event.preventDefault();
    undo();
  } else if (event.key === "ArrowRight" && queue.length > 1) {
    event.preventDefault();
    go(at + 1, "Next:");
  } else if (event.key === "ArrowLeft" && queue.length > 1) {
    event.preventDefault();
    go(at - 1, "Back to");
  }
}

export function initLabel(isActive) {
  labelling.isActive = isActive;
  wireImageSources();
  wireFields();
  document.addEventListener("keydown", onKey);
  events.addEventListener("image", () => {
    drawImage();
    renderChoices();
  });
  events.addEventListener("result", () => {
    drawImage();
    renderChoices();
  });
  events.addEventListener("object-chosen", () => {
    $("label-object").value = state.object;
  });
  return {
    show() {
      $("label-object").value = state.object || $("label-object").value;
      drawImage();
      renderChoices();
      listAnnotations();
    },
  };
}
