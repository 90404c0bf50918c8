// The page's entry point: loads what every view needs, switches views by the URL's #hash,
// routes pasted images, and asks for the API key when a request is refused.
import { apiKey, forgetKey, get, onKeyChange, setKeyPrompt } from "./js/api.js";
import { initEditor, refreshObjects } from "./js/editor.js";
import { $ } from "./js/dom.js";
import { imageFromPaste } from "./js/image_source.js";
import { initLabel } from "./js/label.js";
import { initRecognize } from "./js/recognize.js";
import { initVideo } from "./js/video.js";
import { events, setImage, state } from "./js/state.js";

const kViews = ["recognize", "affordances", "label", "video"];
let current = "recognize";

function askForKey(reason) {
  const dialog = $("key-dialog");
  $("key-reason").textContent = {
    refused: "The server refused the key you gave. Check it and try again.",
    read: "This server shows its data only with a key: ask whoever runs it for the read key " +
      "or the API key.",
  }[reason] || "This server accepts changes only with its API key: ask whoever runs it.";
  $("key-input").value = "";
  dialog.returnValue = "";
  dialog.showModal();
  $("key-input").focus();
  return new Promise((resolve) => {
    dialog.addEventListener("close", () => {
      const key = $("key-input").value.trim();
      resolve(dialog.returnValue === "ok" && key ? key : null);
    }, { once: true });
  });
}

function showKeyStatus() {
  $("key-status").hidden = !apiKey();
}

function fillDatalists() {
  const names = state.objects.flatMap((o) => [o.name, ...o.aliases]);
  $("object-list").replaceChildren(...names.map((name) => new Option(name)));
  $("grasp-type-list").replaceChildren(...state.graspTypes.map((t) => new Option(t.id, t.name)));
}

function showView(name) {
  current = kViews.includes(name) ? name : "recognize";
  for (const view of kViews) {
    $(`view-${view}`).hidden = view !== current;
    const link = document.querySelector(`nav a[href="#${view}"]`);
    if (view === current) link.setAttribute("aria-current", "page");
    else link.removeAttribute("aria-current");
  }
  if (current === "label") label.show();
  if (current === "affordances") refreshObjects().catch(() => {});
  events.dispatchEvent(new CustomEvent("view", { detail: current }));
}

setKeyPrompt(askForKey);
onKeyChange(showKeyStatus);
$("forget-key").addEventListener("click", () => {
  forgetKey();
  showKeyStatus();
});

initRecognize();
const editor = initEditor();
// "Edit this object" from a result: the editor, opened on it.
events.addEventListener("edit-object", (event) => {
  location.hash = "#affordances";
  editor.openObject(event.detail.name);
});
const label = initLabel(() => current === "label");
initVideo();

document.addEventListener("paste", async (event) => {
  if (current === "affordances") return;
  const file = imageFromPaste(event);
  if (!file) return;
  event.preventDefault();
  try {
    await setImage(file, file.name && file.name !== "image.png" ? file.name : "pasted image");
  } catch (error) {
    const status = $(current === "label" ? "label-status" : "recognize-status");
    status.textContent = error.message;
    status.className = "status error";
  }
});
window.addEventListener("hashchange", () => showView(location.hash.slice(1)));
events.addEventListener("objects", fillDatalists);

async function start() {
  showKeyStatus();
  try {
    const [{ body: types }, { body: models }] = await Promise.all([
      get("/v1/grasp-types"), get("/v1/models"), refreshObjects()]);
    state.graspTypes = types.grasp_types;
    const model = models.models.find((m) => m.name === models.active) || models.models[0];
    $("model-name").textContent = model ? `model: ${model.name}` : "no model loaded";
    $("model-name").title = model ? model.description : "";
    fillDatalists();
  } catch (error) {
    $("model-name").textContent = `server not ready: ${error.message}`;
  }
  showView(location.hash.slice(1));
  document.body.dataset.ready = "true";
}

start();
