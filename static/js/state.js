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

// Above this many pixels the page sends a copy shrunk to kShrinkSide on its longer side: servers
// refuse very large images (--max-image-pixels, --max-body-mb), and hands stay large enough.
export const kShrinkAbovePixels = 16e6;
export const kShrinkSide = 4096;

// The size a bitmap of width x height is sent at: itself, or shrunk to fit kShrinkSide.
export function sentSize(width, height) {
  if (width * height <= kShrinkAbovePixels) return { width, height, shrunk: false };
  const scale = kShrinkSide / Math.max(width, height);
  return { width: Math.round(width * scale), height: Math.round(height * scale), shrunk: true };
}

async function shrink(bitmap) {
  const size = sentSize(bitmap.width, bitmap.height);
  const canvas = new OffscreenCanvas(size.width, size.height);
  canvas.getContext("2d").drawImage(bitmap, 0, 0, size.width, size.height);
  const blob = await canvas.convertToBlob({ type: "image/jpeg", quality: 0.92 });
  return { blob, bitmap: await createImageBitmap(blob) };
}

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
  let original = null;
  if (sentSize(bitmap.width, bitmap.height).shrunk) {
    original = { width: bitmap.width, height: bitmap.height };
    const small = await shrink(bitmap);
    bitmap.close();
    ({ blob, bitmap } = small);
  }
  if (mine !== choosing) {
    bitmap.close();
    return false;
  }
  if (state.image) state.image.bitmap.close();
  // original: the size the file had when the page shrank it before sending (null otherwise).
  state.image = { blob, name: name || "image", bitmap, original };
  state.result = null;
  emit("image");
  return true;
}

export function setResult(result) {
  state.result = result;
  emit("result");
}
