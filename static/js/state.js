// What the views share: the current image, the object name, the last recognition, the taxonomy.
// Views listen for "image", "result", "objects" and "affordances-changed" events on `events`.

export const events = new EventTarget();

export const state = {
  image: null,  // {blob, name, bitmap}
  object: "",
  result: null,  // the last POST /v1/recognize response for state.image
  graspTypes: [],  // GET /v1/grasp-types' list, in taxonomy order
  objects: [],  // GET /v1/objects' list
};

export function emit(name, detail) {
  events.dispatchEvent(new CustomEvent(name, { detail }));
}

export function nameOf(id) {
  const type = state.graspTypes.find((t) => t.id === id);
  return type ? type.name : id;
}

let choosing = 0;  // counts setImage calls: only the latest one chosen becomes current

// Decodes first so a file the browser cannot read is refused before it becomes current. An image
// chosen while an earlier, larger one still decodes wins: the earlier one is dropped when it
// finishes, so it can never appear over the later one's answer. Resolves false when dropped.
export async function setImage(blob, name) {
  const mine = ++choosing;
  let bitmap;
  try {
    bitmap = await createImageBitmap(blob, { imageOrientation: "from-image" });
  } catch {
    if (mine !== choosing) return false;
    throw new Error(`${name || "this file"} is not an image this browser can read`);
  }
  if (mine !== choosing) {
    bitmap.close();
    return false;
  }
  if (state.image) state.image.bitmap.close();
  state.image = { blob, name: name || "image", bitmap };
  state.result = null;
  emit("image");
  return true;
}

export function setResult(result) {
  state.result = result;
  emit("result");
}
