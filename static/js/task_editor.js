// The object editor's task tabs: beside the object's own p(g|o), one tab per task it holds
// (p(g|o,t)) and one to add a task. Each task is read and written through
// /v1/objects/{name}/tasks/{task} with its own ETag, so a stale edit gets 412 and a prompt, as the
// object's do; a write moves the object's revision too, which the editor is told of.
import { ApiError, get, objectUrl, request } from "./api.js";
import { confirmFirst } from "./confirm.js";
import { $, el, fixed, say } from "./dom.js";
import { normalize, sum, valuesForMode, withType } from "./distribution.js";
import { nameOf, state } from "./state.js";

const taskUrl = (object, task) => `${objectUrl(object)}/tasks/${encodeURIComponent(task)}`;

// The object whose tasks are shown, the task open (null: the object's own affordance), the task
// as the server last sent it (null while adding one), its ETag, and the edit in progress
// ({mode: "distribution" | "counts", values}).
const tabs = { object: null, task: null, original: null, etag: null, draft: null };
let objectChanged = async () => {};

function draftFrom(task) {
  if (!task) return { mode: "counts", values: {} };
  const mode = task.source === "distribution" ? "distribution" : "counts";
  return { mode, values: mode === "distribution" ? { ...(task.distribution || task.affordance) } : { ...task.counts } };
}

function renderTabs() {
  const names = tabs.object ? tabs.object.tasks || [] : [];
  const tab = (label, task, id) => {
    const button = el("button", { type: "button", className: "tab", textContent: label });
    if (id) button.id = id;
    button.setAttribute("role", "tab");
    button.setAttribute("aria-selected", String(tabs.task === task));
    button.dataset.task = task === null ? "" : task;
    button.addEventListener("click", () => (task === null ? showGeneral() : openTask(task)));
    return button;
  };
  const adding = tabs.task !== null && !tabs.original;
  const pending = adding && !names.includes(tabs.task) ? [tabs.task] : [];
  const add = el("button", { type: "button", className: "tab add", textContent: "+ Task", id: "task-tab-add",
    title: "Add an affordance for one task (drink, pour, hand_over, …)" });
  add.addEventListener("click", () => {
    $("task-add").hidden = false;
    $("task-new-name").focus();
  });
  $("task-tabs").replaceChildren(tab("All tasks · p(g|o)", null, "task-tab-general"),
    ...[...names, ...pending].map((name) => tab(name, name)), add);
  $("task-tabs").hidden = !tabs.object;
}

function showGeneral() {
  tabs.task = null;
  tabs.original = null;
  $("object-panel").classList.remove("task-open");
  $("task-form").hidden = true;
  renderTabs();
}

function renderRows() {
  const ids = state.graspTypes.map((t) => t.id).filter((id) => id in tabs.draft.values);
  const distribution = tabs.draft.mode === "distribution";
  const p = normalize(tabs.draft.values);
  $("task-rows").replaceChildren(...ids.map((id) => {
    const label = `${nameOf(id)} (${id})`;
    const row = el("div", { className: "grasp-row" });
    row.dataset.grasp = id;
    const number = el("input", { type: "number", min: "0", step: distribution ? "0.01" : "1",
      value: distribution ? fixed(tabs.draft.values[id]) : String(tabs.draft.values[id]), className: "value-input" });
    if (distribution) number.max = "1";
    number.setAttribute("aria-label", `${label}: ${distribution ? "probability" : "observations"} for ${tabs.task}`);
    number.addEventListener("input", () => {
      tabs.draft.values[id] = Math.max(0, Number(number.value) || 0);
      renderSummary();
    });
    const remove = el("button", { type: "button", className: "icon", textContent: "×", title: `Remove ${nameOf(id)}` });
    remove.setAttribute("aria-label", `Remove ${label} from ${tabs.task}`);
    remove.addEventListener("click", () => {
      delete tabs.draft.values[id];
      renderRows();
    });
    row.append(el("span", { className: "grasp-name", textContent: nameOf(id), title: id }), number,
      el("span", { className: "unit muted", textContent: distribution ? "" : "times seen" }),
      el("span", { className: "derived", textContent: `p ${fixed(p[id] || 0)}` }), remove);
    return row;
  }));
  const missing = state.graspTypes.filter((t) => !(t.id in tabs.draft.values));
  $("task-add-grasp").replaceChildren(el("option", { value: "", textContent: "Add a grasp type…" }),
    ...missing.map((t) => el("option", { value: t.id, textContent: `${t.name} (${t.id})` })));
  renderSummary();
}

function renderSummary() {
  const values = tabs.draft.values;
  const n = Object.keys(values).length;
  const types = `${n} grasp type${n === 1 ? "" : "s"}`;
  $("task-sum").textContent = tabs.draft.mode === "distribution"
    ? `Σ = ${fixed(sum(values))} over ${types} (scaled to 1 when saved)`
    : `${fixed(sum(values), 1)} observations over ${types}`;
  const p = normalize(values);
  for (const row of $("task-rows").children) {
    row.querySelector(".derived").textContent = `p ${fixed(p[row.dataset.grasp] || 0)}`;
  }
  const fraction = tabs.draft.mode === "counts" && Object.values(values).some((v) => !Number.isInteger(v));
  $("task-count-error").hidden = !fraction;
  $("task-save").disabled = !(sum(values) > 0) || fraction;
}

function renderTask() {
  $("object-panel").classList.add("task-open");
  $("task-form").hidden = false;
  $("task-add").hidden = true;
  $("task-title").textContent = `${tabs.object.name} · ${tabs.task}`;
  $("task-revision").textContent = tabs.original ? `r${tabs.original.revision}` : "not saved yet";
  $("task-source").textContent = !tabs.original ? "A new task: add the grasp types it is done with, then save."
    : tabs.original.source === "distribution"
      ? "p(g|o,t) from an explicit distribution; recognition with this task uses it instead of p(g|o)."
      : `p(g|o,t) from ${tabs.original.observations} observations; recognition with this task uses it instead of p(g|o).`;
  for (const radio of document.querySelectorAll("input[name=task-mode]")) radio.checked = radio.value === tabs.draft.mode;
  $("task-conflict").hidden = true;
  $("task-confirm-delete").hidden = true;
  $("task-delete").hidden = !tabs.original;
  $("task-delete-name").textContent = tabs.task;
  renderTabs();
  renderRows();
}

async function openTask(task, message = "") {
  tabs.task = task;
  try {
    const { body, etag } = await get(taskUrl(tabs.object.name, task));
    tabs.original = body;
    tabs.task = body.task;
    tabs.etag = etag;
    tabs.draft = draftFrom(body);
    renderTask();
    say($("task-status"), message);
  } catch (error) {
    if (error instanceof ApiError && error.status === 404) {
      await objectChanged();
      showGeneral();
      return say($("panel-status"), `${tabs.object.name} has no task “${task}” any more.`, "error");
    }
    say($("task-status"), `Cannot open ${task}: ${error.message}`, "error");
  }
}

function startTask(name) {
  const wanted = name.trim();
  if (!wanted) return say($("task-status"), "Name the task: drink, pour, hand_over…", "error");
  const known = (tabs.object.tasks || []).find((t) => t.toLowerCase() === wanted.toLowerCase());
  if (known) return openTask(known);
  tabs.task = wanted;
  tabs.original = null;
  tabs.etag = null;
  tabs.draft = draftFrom(null);
  $("task-new-name").value = "";
  renderTask();
  say($("task-status"), "Add the grasp types this task is done with, then save.");
  $("task-add-grasp").focus();
}

async function showConflict(error) {
  let now = "";
  if (error.status === 412) {
    try {
      const { body } = await get(taskUrl(tabs.object.name, tabs.task));
      now = tabs.original
        ? ` The server has r${body.revision}; you started from r${tabs.original.revision}.`
        : ` The server has it at r${body.revision}.`;
    } catch (again) {
      if (again.status === 404) now = " It has been deleted there.";
    }
    $("task-conflict-text").textContent = tabs.original
      ? `Someone else changed the task “${tabs.task}” of “${tabs.object.name}” since you opened it, so your ` +
        `edit was not saved.${now} Reload to take their version, then make your change again.`
      : `“${tabs.object.name}” already has a task “${tabs.task}”, so yours was not saved.${now} Reload to see it.`;
  } else {
    $("task-conflict-text").textContent = `Not saved: ${error.message}`;
  }
  $("task-conflict").hidden = false;
  $("task-reload").focus();
}

async function save(event) {
  event.preventDefault();
  const values = Object.fromEntries(Object.entries(tabs.draft.values).filter(([, v]) => v > 0));
  const body = tabs.draft.mode === "distribution" ? { affordance: normalize(values) }
    : { counts: values, ...(tabs.original && tabs.original.distribution ? { affordance: null } : {}) };
  const headers = tabs.original ? { "If-Match": tabs.etag } : { "If-None-Match": "*" };
  try {
    const { body: saved, etag } = await request("PUT", taskUrl(tabs.object.name, tabs.task), { json: body, headers });
    tabs.original = saved;
    tabs.task = saved.task;
    tabs.etag = etag;
    tabs.draft = draftFrom(saved);
    await objectChanged();
    renderTask();
    say($("task-status"), `Saved task ${saved.task} of ${tabs.object.name} (r${saved.revision}).`, "ok");
  } catch (error) {
    if (error instanceof ApiError && (error.status === 412 || error.status === 409)) return showConflict(error);
    say($("task-status"), `Not saved: ${error.message}`, "error");
  }
}

async function remove() {
  const task = tabs.task;
  try {
    await request("DELETE", taskUrl(tabs.object.name, task), { headers: { "If-Match": tabs.etag } });
    await objectChanged();
    showGeneral();
    say($("panel-status"), `Deleted the task ${task} of ${tabs.object.name}; its own affordance is as it was.`, "ok");
  } catch (error) {
    $("task-confirm-delete").hidden = true;
    if (error instanceof ApiError && (error.status === 412 || error.status === 409)) return showConflict(error);
    say($("task-status"), `Not deleted: ${error.message}`, "error");
  }
}

function wire() {
  $("task-form").addEventListener("submit", save);
  $("task-new-create").addEventListener("click", () => startTask($("task-new-name").value));
  $("task-new-name").addEventListener("keydown", (event) => {
    if (event.key !== "Enter") return;
    event.preventDefault();
    startTask($("task-new-name").value);
  });
  $("task-add-grasp").addEventListener("change", () => {
    const id = $("task-add-grasp").value;
    if (!id) return;
    tabs.draft.values = withType(tabs.draft.values, id);
    renderRows();
    const input = $("task-rows").querySelector(`[data-grasp="${id}"] input`);
    if (input) input.focus();
  });
  for (const radio of document.querySelectorAll("input[name=task-mode]")) {
    radio.addEventListener("change", () => {
      if (!radio.checked || radio.value === tabs.draft.mode) return;
      tabs.draft.mode = radio.value;
      tabs.draft.values = valuesForMode(radio.value, tabs.draft.values, tabs.original?.counts);
      renderRows();
    });
  }
  $("task-reload").addEventListener("click", () => openTask(tabs.task, "Reloaded: this is the current version."));
  confirmFirst($("task-delete"), $("task-confirm-delete"), $("task-confirm-no"), $("task-confirm-yes"), remove);
}

// onObjectChanged() re-reads the object after a task write (its revision moved) and calls
// showTasks with it.
export function initTaskEditor(onObjectChanged) {
  objectChanged = onObjectChanged;
  wire();
  return {
    // The tabs of this object (null: none open). The open task stays open while the object has it.
    showTasks(object) {
      const same = tabs.object && object && tabs.object.name === object.name;
      tabs.object = object;
      if (!same || !object) {
        showGeneral();
        $("task-add").hidden = true;
      } else {
        renderTabs();
      }
    },
  };
}
