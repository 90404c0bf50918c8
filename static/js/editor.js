// The affordance editor: every object by grasp type, one object's distribution or counts edited
// with sliders and numbers (a distribution stays normalized as you go), renames, aliases, deletes,
// CSV import and export. Writes carry the object's ETag, so a stale edit gets 412 and a prompt.
// Its tasks have tabs of their own (task_editor.js).
import { ApiError, get, objectUrl, request } from "./api.js";
import { confirmFirst } from "./confirm.js";
import { $, el, fixed, say } from "./dom.js";
import { normalize, rebalance, sum, valuesForMode, withType } from "./distribution.js";
import { emit, events, nameOf, state } from "./state.js";
import { initTaskEditor } from "./task_editor.js";

// Blank for zero, so the types an object allows stand out; "<.01" for a trace.
export const cellText = (p) => (p <= 0 ? "" : p < 0.005 ? "<.01" : p.toFixed(2));
const aliasText = (aliases) => aliases.join(", ");
// A saved distribution as the editor shows it: only the types with weight, summing to 1.
const positive = (values) => normalize(Object.fromEntries(Object.entries(values).filter(([, v]) => v > 0)));
const parseAliases = (text) => text.split(",").map((alias) => alias.trim()).filter(Boolean);

// "Medium Wrap 0.60 → 0.75, Tripod 0.40 → 0.25": what a save changed in p(g|o).
export function changeNote(before, after, nameOf = (id) => id) {
  const ids = [...new Set([...Object.keys(before || {}), ...Object.keys(after || {})])];
  const moved = ids.map((id) => [id, (before || {})[id] || 0, (after || {})[id] || 0])
    .filter(([, a, b]) => Math.abs(a - b) >= 0.005)
    .sort((x, y) => Math.abs(y[2] - y[1]) - Math.abs(x[2] - x[1]));
  if (moved.length === 0) return "p(g|o) is unchanged";
  const shown = moved.slice(0, 4).map(([id, a, b]) => `${nameOf(id)} ${a.toFixed(2)} → ${b.toFixed(2)}`);
  return shown.join(", ") + (moved.length > 4 ? `, and ${moved.length - 4} more` : "");
}

// Counts are whole observations: the first value of `values` that is not one, or null.
export function fractionalCount(values) {
  const found = Object.entries(values).find(([, v]) => !Number.isInteger(v));
  return found ? found : null;
}

export async function refreshObjects() {
  const { body } = await get("/v1/objects");
  state.objects = body.objects;
  state.databaseRevision = body.revision;
  emit("objects");
}

// The object being edited: as the server last sent it (null while creating), its ETag, the edit
// in progress ({name, aliases, mode: "distribution" | "counts", values: {id: number}}), and the
// server's version after a 412, for "keep mine".
const editing = { original: null, etag: null, draft: null, theirs: null };
let taskTabs = null;

const taxonomyOrder = (ids) =>
  state.graspTypes.map((t) => t.id).filter((id) => ids.includes(id));

function renderTable() {
  const filter = $("object-filter").value.trim().toLowerCase();
  const objects = state.objects.filter((o) => !filter ||
    [o.name, ...o.aliases].some((n) => n.toLowerCase().includes(filter)));
  const used = new Set(state.objects.flatMap((o) => Object.keys(o.affordance)));
  const columns = $("all-types").checked ? state.graspTypes.map((t) => t.id)
    : taxonomyOrder([...used]);
  const head = el("tr", {}, el("th", { scope: "col", className: "object-col", textContent: "Object" }),
    el("th", { scope: "col", className: "rev-col", textContent: "Rev." }),
    ...columns.map((id) => el("th", { scope: "col", className: "grasp-col", title: id },
      el("span", { textContent: nameOf(id) }))));
  const rows = objects.map((o) => {
    const open = el("button", { type: "button", className: "link", textContent: o.name });
    open.dataset.object = o.name;
    open.addEventListener("click", () => openObject(o.name));
    const name = el("th", { scope: "row", className: "object-col" }, open);
    if (o.aliases.length) name.append(el("span", { className: "aliases", textContent: aliasText(o.aliases) }));
    const row = el("tr", {}, name,
      el("td", { className: "rev-col", textContent: `r${o.revision}`, title: `source: ${o.source}` }),
      ...columns.map((id) => {
        const p = o.affordance[id] || 0;
        const cell = el("td", { className: "cell", textContent: cellText(p),
          title: `${o.name} · ${nameOf(id)}: ${p.toFixed(3)}` });
        cell.style.setProperty("--p", String(p));
        cell.dataset.grasp = id;
        return cell;
      }));
    row.dataset.object = o.name;
    if (editing.original && editing.original.name === o.name) row.classList.add("current");
    return row;
  });
  // Re-rendered on every edit: the table stays scrolled where it was, so the edited column and
  // row stay in view.
  const wrap = $("object-table").closest(".table-wrap");
  const [left, top] = wrap ? [wrap.scrollLeft, wrap.scrollTop] : [0, 0];
  $("object-table").replaceChildren(
    el("caption", { className: "visually-hidden",
      textContent: "Affordance p(g|o) of each object by grasp type" }),
    el("thead", {}, head), el("tbody", {}, ...rows));
  if (wrap) {
    wrap.scrollLeft = left;
    wrap.scrollTop = top;
  }
  const typed = $("object-filter").value.trim();
  $("create-filtered").hidden = !(typed && objects.length === 0);
  $("create-filtered").textContent = `Create “${typed}”`;
  $("db-revision").textContent = `database r${state.databaseRevision} · ${state.objects.length} objects`;
}

function draftFrom(object) {
  if (!object) return { name: "", aliases: [], mode: "distribution", values: {} };
  const mode = object.source === "distribution" ? "distribution" : "counts";
  return { name: object.name, aliases: [...object.aliases], mode,
    values: mode === "distribution" ? positive(object.distribution || object.affordance)
      : { ...object.counts } };
}

// The values as saved, in the draft's mode; null when the saved object is in the other mode.
function savedValues() {
  if (!editing.original || editing.original.source !== editing.draft.mode) return null;
  return editing.draft.mode === "distribution" ? positive(editing.original.distribution || editing.original.affordance)
    : editing.original.counts;
}

function valuesDiffer() {
  const values = savedValues();
  return !values || Object.keys(values).length !== Object.keys(editing.draft.values).length ||
    Object.entries(editing.draft.values).some(([id, v]) => Math.abs((values[id] ?? -1) - v) >= 1e-9);
}

function changed() {
  return !editing.original || editing.draft.name !== editing.original.name ||
    aliasText(editing.draft.aliases) !== aliasText(editing.original.aliases) || valuesDiffer();
}

function renderSummary() {
  const total = sum(editing.draft.values);
  const n = Object.keys(editing.draft.values).length;
  $("values-sum").textContent = editing.draft.mode === "distribution"
    ? `Σ = ${fixed(total)} over ${n} grasp type${n === 1 ? "" : "s"}`
    : `${fixed(total, 1)} observations over ${n} grasp type${n === 1 ? "" : "s"}`;
  const p = normalize(editing.draft.values);
  for (const row of $("grasp-rows").children) {
    const id = row.dataset.grasp;
    const v = editing.draft.values[id];
    if (editing.draft.mode === "distribution") {
      const slider = row.querySelector("input[type=range]");
      if (slider !== document.activeElement) slider.value = String(v);
      const number = row.querySelector("input[type=number]");
      if (number !== document.activeElement) number.value = fixed(v);
    }
    row.querySelector(".derived").textContent = `p ${fixed(p[id] || 0)}`;
  }
  $("unsaved").hidden = !changed();
  const fraction = editing.draft.mode === "counts" ? fractionalCount(editing.draft.values) : null;
  $("count-error").hidden = !fraction;
  if (fraction) {
    $("count-error").textContent = `${nameOf(fraction[0])}: ${fraction[1]} is not a whole number of ` +
      "observations. Counts are how many times the grasp was seen; for probabilities choose Distribution.";
  }
  $("save-object").disabled = !(total > 0) || Boolean(fraction);
}

function setValue(id, value) {
  editing.draft.values = editing.draft.mode === "distribution"
    ? rebalance(editing.draft.values, id, value)
    : { ...editing.draft.values, [id]: Math.max(0, Number.isFinite(value) ? value : 0) };  // kept as typed: a fraction is shown as an error
  renderSummary();
}

function graspRow(id) {
  const label = `${nameOf(id)} (${id})`;
  const row = el("div", { className: "grasp-row" });
  row.dataset.grasp = id;
  const name = el("span", { className: "grasp-name", textContent: nameOf(id), title: id });
  const controls = [];
  if (editing.draft.mode === "distribution") {
    const slider = el("input", { type: "range", min: "0", max: "1", step: "0.01",
      value: String(editing.draft.values[id]) });
    slider.setAttribute("aria-label", `${label}: probability`);
    slider.addEventListener("input", () => setValue(id, Number(slider.value)));
    const number = el("input", { type: "number", min: "0", max: "1", step: "0.01",
      value: fixed(editing.draft.values[id]), className: "value-input" });
    number.setAttribute("aria-label", `${label}: probability, 0 to 1`);
    number.addEventListener("change", () => setValue(id, Number(number.value)));
    controls.push(slider, number);
  } else {
    const number = el("input", { type: "number", min: "0", step: "1",
      value: String(editing.draft.values[id]), className: "value-input" });
    number.setAttribute("aria-label", `${label}: observations`);
    number.addEventListener("input", () => setValue(id, Number(number.value)));
    controls.push(number, el("span", { className: "unit muted", textContent: "times seen" }));
  }
  const remove = el("button", { type: "button", className: "icon", textContent: "×",
    title: `Remove ${nameOf(id)}` });
  remove.setAttribute("aria-label", `Remove ${label}`);
  remove.addEventListener("click", () => {
    const rest = { ...editing.draft.values };
    delete rest[id];
    editing.draft.values = editing.draft.mode === "distribution" ? normalize(rest) : rest;
    renderPanel();
  });
  row.append(name, ...controls, el("span", { className: "derived" }), remove);
  return row;
}

function renderPanel() {
  $("object-panel").hidden = false;
  $("panel-title").textContent = editing.original ? editing.original.name : "New object";
  $("panel-revision").textContent = editing.original ? `r${editing.original.revision}` : "not saved yet";
  $("panel-source").textContent = !editing.original ? ""
    : editing.original.source === "distribution"
      ? `Served from an explicit distribution${editing.original.observations ? ` (and ${editing.original.observations} observations kept)` : ""}.`
      : `Served from ${editing.original.observations} observations (counts).`;
  $("field-name").value = editing.draft.name;
  $("field-aliases").value = aliasText(editing.draft.aliases);
  for (const radio of document.querySelectorAll("input[name=mode]")) radio.checked = radio.value === editing.draft.mode;
  $("mode-hint").textContent = editing.draft.mode === "distribution"
    ? "Probabilities: moving one rescales the others so they still sum to 1."
    : editing.original && editing.original.distribution
      ? "Observation counts: saving in this mode removes the explicit distribution, so the counts decide."
      : "Observation counts: the affordance is the counts normalized (varied), or equal over the types seen (uniform).";
  const ids = taxonomyOrder(Object.keys(editing.draft.values));
  $("grasp-rows").replaceChildren(...ids.map(graspRow));
  const missing = state.graspTypes.filter((t) => !(t.id in editing.draft.values));
  $("add-grasp").replaceChildren(el("option", { value: "", textContent: "Add a grasp type…" }),
    ...missing.map((t) => el("option", { value: t.id, textContent: `${t.name} (${t.id})` })));
  $("delete-object").hidden = !editing.original;
  $("confirm-delete").hidden = true;
  $("conflict").hidden = true;
  $("delete-name").textContent = editing.original ? editing.original.name : "";
  renderSummary();
  renderTable();
  taskTabs.showTasks(editing.original);
}

// A task write moved the object's revision: its new ETag, so the next save of the object's own
// fields is not refused as stale, with the edit in progress kept.
async function taskWritten() {
  const name = editing.original.name;
  const { body, etag } = await get(objectUrl(name));
  const edited = changed();
  editing.original = body;
  editing.etag = etag;
  if (!edited) editing.draft = draftFrom(body);
  await refreshObjects();
  renderPanel();
  emit("affordances-changed", { name });
}

async function openObject(name, message) {
  try {
    const { body, etag: tag } = await get(objectUrl(name));
    editing.original = body;
    editing.etag = tag;
    editing.draft = draftFrom(body);
    renderPanel();
    say($("panel-status"), message || "");
    if (!message) $("field-name").focus();
  } catch (error) {
    say($("editor-status"), `Cannot open ${name}: ${error.message}`, "error");
  }
}

async function showConflict(name) {
  let now = "";
  editing.theirs = null;
  try {
    const answer = await get(objectUrl(name));
    editing.theirs = answer;
    const mine = editing.draft.mode === "distribution" ? editing.draft.values : normalize(editing.draft.values);
    now = ` The server has r${answer.body.revision}; you started from r${editing.original.revision}. ` +
      `Theirs against yours: ${changeNote(answer.body.affordance, mine, nameOf)}.`;
  } catch (error) {
    if (error.status === 404) now = " It has been deleted or renamed there.";
  }
  $("conflict-text").textContent = `Someone else changed “${name}” since you opened it, so your ` +
    `edit was not saved.${now} Reload to take their version, or keep yours over it.`;
  $("keep-mine").hidden = !editing.theirs;
  $("conflict").hidden = false;
  $("reload-object").focus();
}

async function save(event) {
  event.preventDefault();
  editing.draft.name = $("field-name").value.trim();
  editing.draft.aliases = parseAliases($("field-aliases").value);
  if (!editing.draft.name) return say($("panel-status"), "Give the object a name.", "error");
  const body = {};
  if (!editing.original || aliasText(editing.draft.aliases) !== aliasText(editing.original.aliases)) body.aliases = editing.draft.aliases;
  if (valuesDiffer()) {
    if (editing.draft.mode === "distribution") body.affordance = editing.draft.values;
    else {
      body.counts = editing.draft.values;
      if (editing.original && editing.original.distribution) body.affordance = null;
    }
  }
  if (editing.original && editing.draft.name !== editing.original.name) body.name = editing.draft.name;
  if (Object.keys(body).length === 0) return say($("panel-status"), "Nothing to save.", "");
  const url = objectUrl(editing.original ? editing.original.name : editing.draft.name);
  const headers = editing.original ? { "If-Match": editing.etag } : { "If-None-Match": "*" };
  try {
    const before = editing.original ? editing.original.affordance : {};
    const response = await request("PUT", url, { json: body, headers });
    editing.original = response.body;
    editing.etag = response.etag;
    editing.draft = draftFrom(editing.original);
    await refreshObjects();
    renderPanel();
    say($("panel-status"), `Saved ${editing.original.name} (r${editing.original.revision}): ` +
      `${changeNote(before, editing.original.affordance, nameOf)}.`, "ok");
    emit("affordances-changed", { name: editing.original.name });
  } catch (error) {
    if (error instanceof ApiError && error.status === 412 && editing.original) return showConflict(editing.original.name);
    if (error instanceof ApiError && error.status === 412) {
      return say($("panel-status"), `There is already an object called “${editing.draft.name}”: open it from the table instead.`, "error");
    }
    say($("panel-status"), `Not saved: ${error.message}`, "error");
  }
}

async function remove() {
  try {
    await request("DELETE", objectUrl(editing.original.name), { headers: { "If-Match": editing.etag } });
    const name = editing.original.name;
    editing.original = null;
    editing.draft = null;
    $("object-panel").hidden = true;
    await refreshObjects();
    say($("editor-status"), `Deleted ${name}.`, "ok");
    emit("affordances-changed", { name });
  } catch (error) {
    if (error instanceof ApiError && error.status === 412) return showConflict(editing.original.name);
    say($("panel-status"), `Not deleted: ${error.message}`, "error");
  }
}

async function importCsv(file) {
  const replace = $("csv-replace").checked;
  say($("editor-status"), `Importing ${file.name}…`, "busy");
  try {
    const text = await file.text();
    const { body } = await request("PUT", `/v1/affordances.csv${replace ? "?replace=true" : ""}`,
      { body: text, headers: { "Content-Type": "text/csv" } });
    await refreshObjects();
    say($("editor-status"), `Imported ${body.imported_objects} objects over ${body.grasp_types} grasp types ` +
      `from ${file.name}${body.replaced ? ", replacing all others" : ""} (database r${body.revision}).`, "ok");
    if (editing.original) openObject(editing.original.name, $("panel-status").textContent);
    emit("affordances-changed", {});
  } catch (error) {
    say($("editor-status"), `Not imported: ${error.message}`, "error");
  }
}

// Saving, and saving over a conflicting version.
function wireSaving() {
  $("object-form").addEventListener("submit", save);
  $("keep-mine").addEventListener("click", (event) => {
    if (!editing.theirs) return;
    // Saved over their version: against its ETag, with their version as what it changes.
    editing.etag = editing.theirs.etag;
    editing.original = editing.theirs.body;
    editing.theirs = null;
    $("conflict").hidden = true;
    save(event);
  });
}

// The draft's fields: name, aliases, mode and the grasp types it holds.
function wireDraftFields() {
  $("field-name").addEventListener("input", () => {
    editing.draft.name = $("field-name").value.trim();
    renderSummary();
  });
  $("field-aliases").addEventListener("input", () => {
    editing.draft.aliases = parseAliases($("field-aliases").value);
    renderSummary();
  });
  for (const radio of document.querySelectorAll("input[name=mode]")) {
    radio.addEventListener("change", () => {
      if (!radio.checked || radio.value === editing.draft.mode) return;
      editing.draft.mode = radio.value;
      editing.draft.values = valuesForMode(radio.value, editing.draft.values, editing.original?.counts);
      renderPanel();
    });
  }
  $("add-grasp").addEventListener("change", () => {
    const id = $("add-grasp").value;
    if (!id) return;
    editing.draft.values = withType(editing.draft.values, id);
    renderPanel();
    const row = $("grasp-rows").querySelector(`[data-grasp="${id}"] input`);
    if (row) row.focus();
  });
}

// Revert, close, delete and reload: the open object's own buttons.
function wirePanelButtons() {
  $("revert").addEventListener("click", () => {
    if (!editing.original) {
      $("object-panel").hidden = true;
      return;
    }
    editing.draft = draftFrom(editing.original);
    renderPanel();
    say($("panel-status"), "Reverted to the saved version.");
  });
  $("close-panel").addEventListener("click", () => {
    $("object-panel").hidden = true;
    editing.original = null;
    taskTabs.showTasks(null);
    renderTable();
  });
  confirmFirst($("delete-object"), $("confirm-delete"), $("confirm-delete-no"), $("confirm-delete-yes"), remove);
  $("reload-object").addEventListener("click", async () => {
    const name = editing.original.name;
    try {
      await get(objectUrl(name));
      openObject(name, `Reloaded ${name}: this is the current version; make your change again.`);
    } catch {
      editing.original = null;
      $("object-panel").hidden = true;
      say($("editor-status"), `${name} no longer exists.`, "error");
    }
    refreshObjects();
  });
}

// A new object, from the button or from a filter that matched none.
function wireCreating() {
  $("new-object").addEventListener("click", () => {
    editing.original = null;
    editing.etag = null;
    editing.draft = draftFrom(null);
    renderPanel();
    say($("panel-status"), "Name the object, add grasp types, then save.");
    $("field-name").focus();
  });
  $("create-filtered").addEventListener("click", () => {
    editing.original = null;
    editing.etag = null;
    editing.draft = draftFrom(null);
    editing.draft.name = $("object-filter").value.trim();
    renderPanel();
    say($("panel-status"), "Add grasp types, then save.");
    $("add-grasp").focus();
  });
}

// The table's filter and columns, and CSV import.
// The export links download through request(), so a server that keeps its reads behind a key
// (--read-key) gets the key the tab holds, or asks for it, as every other read does.
async function exportCsv(link) {
  try {
    const { body } = await request("GET", link.getAttribute("href"));
    const url = URL.createObjectURL(new Blob([body], { type: "text/csv" }));
    const save = el("a", { href: url, download: link.getAttribute("download") });
    document.body.append(save);
    save.click();
    save.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60_000);
  } catch (error) {
    say($("editor-status"), `Not exported: ${error.message}`, "error");
  }
}

function wireTableTools() {
  for (const link of document.querySelectorAll('#view-affordances a[download]')) {
    link.addEventListener("click", (event) => {
      event.preventDefault();
      exportCsv(link);
    });
  }
  $("object-filter").addEventListener("input", renderTable);
  $("all-types").addEventListener("change", renderTable);
  $("import-csv").addEventListener("click", () => $("csv-file").click());
  $("csv-file").addEventListener("change", () => {
    const file = $("csv-file").files[0];
    $("csv-file").value = "";
    if (file) importCsv(file);
  });
}

export function initEditor() {
  taskTabs = initTaskEditor(taskWritten);
  wireSaving();
  wireDraftFields();
  wirePanelButtons();
  wireCreating();
  wireTableTools();
  events.addEventListener("objects", renderTable);
  return { openObject };
}
