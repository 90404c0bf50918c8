// Draws the image with what the model found on it: the hand box, the 21 landmarks and the
// skeleton joining them (MediaPipe's order: wrist, then four points per finger from thumb to
// pinky), and the region of interest. Coordinates arrive in image pixels.

export const kHandConnections = [
  [0, 1], [1, 2], [2, 3], [3, 4],
  [0, 5], [5, 6], [6, 7], [7, 8],
  [5, 9], [9, 10], [10, 11], [11, 12],
  [9, 13], [13, 14], [14, 15], [15, 16],
  [13, 17], [17, 18], [18, 19], [19, 20], [0, 17],
];

const kFingerColours = ["#f28e2b", "#4e79a7", "#59a14f", "#b07aa1", "#e15759"];
const kPalmColour = "#d8d8d8";

// Which finger a landmark belongs to (0 thumb .. 4 pinky), or -1 for the wrist.
export function fingerOf(index) {
  return index === 0 ? -1 : Math.floor((index - 1) / 4);
}

const kPalm = new Set(["0-5", "5-9", "9-13", "13-17", "0-17"]);

function colourOf(a, b) {
  return kPalm.has(`${a}-${b}`) ? kPalmColour : kFingerColours[fingerOf(b)];
}

// The scale that fits an image of iw x ih into at most maxWidth x maxHeight (never zero).
export function fitScale(iw, ih, maxWidth, maxHeight) {
  return Math.max(0.01, Math.min(maxWidth / iw, maxHeight / ih));
}

// Sizes the canvas to the image at `scale` CSS pixels per image pixel, sharp on HiDPI screens.
export function sizeCanvas(canvas, bitmap, scale) {
  const dpr = window.devicePixelRatio || 1;
  const cssWidth = Math.round(bitmap.width * scale);
  const cssHeight = Math.round(bitmap.height * scale);
  canvas.style.width = `${cssWidth}px`;
  canvas.style.height = `${cssHeight}px`;
  canvas.width = Math.round(cssWidth * dpr);
  canvas.height = Math.round(cssHeight * dpr);
  return { scale: scale * dpr, cssScale: scale };
}

function outlinedLine(context, from, to, colour, width) {
  context.beginPath();
  context.moveTo(from[0], from[1]);
  context.lineTo(to[0], to[1]);
  context.strokeStyle = "rgba(0, 0, 0, 0.55)";
  context.lineWidth = width + 2.5;
  context.stroke();
  context.strokeStyle = colour;
  context.lineWidth = width;
  context.stroke();
}

function labelTag(context, text, x, y, unit) {
  context.font = `600 ${Math.round(12 * unit)}px system-ui, sans-serif`;
  const width = context.measureText(text).width + 10 * unit;
  const height = 18 * unit;
  const top = Math.max(0, y - height);
  context.fillStyle = "rgba(20, 20, 20, 0.8)";
  context.fillRect(x, top, width, height);
  context.fillStyle = "#ffd400";
  context.textBaseline = "middle";
  context.fillText(text, x + 5 * unit, top + height / 2);
}

// A zoom of the image: `zoom` (1 = the whole image fits) about the image point (x, y) shown at
// the canvas's top left. Pure, for node tests.
export const kMaxZoom = 12;

// The zoom after multiplying it by `factor` about the canvas point (cx, cy) in image pixels of
// the current view, kept inside the image. iw, ih: the image's size.
export function zoomAbout(zoomView, factor, cx, cy, iw, ih) {
  const zoom = Math.min(kMaxZoom, Math.max(1, zoomView.zoom * factor));
  // The image point under (cx, cy) stays under it.
  const px = zoomView.x + cx / zoomView.zoom;
  const py = zoomView.y + cy / zoomView.zoom;
  return clampZoom({ zoom, x: px - cx / zoom, y: py - cy / zoom }, iw, ih);
}

export function clampZoom(zoomView, iw, ih) {
  const w = iw / zoomView.zoom;
  const h = ih / zoomView.zoom;
  return { zoom: zoomView.zoom, x: Math.min(iw - w, Math.max(0, zoomView.x)),
    y: Math.min(ih - h, Math.max(0, zoomView.y)) };
}

export const kWholeImage = { zoom: 1, x: 0, y: 0 };

// scene: {bitmap, hand (the response's `hand` or null), roi ({x, y, width, height}) or null,
// zoom (see zoomAbout; the whole image when absent), overlay ({show, opacity}; shown when absent)}.
// Returns how many landmarks it drew, so a caller (or a test) can tell.
export function drawScene(canvas, view, scene) {
  const context = canvas.getContext("2d");
  const zoom = scene.zoom || kWholeImage;
  const s = view.scale * zoom.zoom;
  const unit = view.scale / view.cssScale;  // device pixels per CSS pixel: strokes stay the same
  context.clearRect(0, 0, canvas.width, canvas.height);
  const { width: iw, height: ih } = scene.bitmap;
  context.drawImage(scene.bitmap, zoom.x, zoom.y, iw / zoom.zoom, ih / zoom.zoom,
    0, 0, canvas.width, canvas.height);
  const at = (point) => [(point[0] - zoom.x) * s, (point[1] - zoom.y) * s];
  let drawn = 0;
  const overlay = scene.overlay || { show: true, opacity: 1 };
  const hand = overlay.show ? scene.hand : null;
  context.save();
  context.globalAlpha = overlay.opacity;
  if (hand && hand.box) {
    const { width, height } = hand.box;
    const [x, y] = at([hand.box.x, hand.box.y]);
    context.strokeStyle = "rgba(0, 0, 0, 0.6)";
    context.lineWidth = 4 * unit;
    context.strokeRect(x, y, width * s, height * s);
    context.strokeStyle = "#ffd400";
    context.lineWidth = 2 * unit;
    context.strokeRect(x, y, width * s, height * s);
    const score = typeof hand.score === "number" ? ` ${hand.score.toFixed(2)}` : "";
    labelTag(context, `${hand.handedness || "hand"}${score}`, x, y, unit);
  }
  if (hand && Array.isArray(hand.landmarks) && hand.landmarks.length === 21) {
    for (const [a, b] of kHandConnections) {
      outlinedLine(context, at(hand.landmarks[a]), at(hand.landmarks[b]), colourOf(a, b), 3 * unit);
    }
    hand.landmarks.forEach((point, index) => {
      const [px, py] = at(point);
      context.beginPath();
      context.arc(px, py, (index === 0 ? 5 : 3.5) * unit, 0, 2 * Math.PI);
      context.fillStyle = "#ffffff";
      context.fill();
      context.lineWidth = 1.5 * unit;
      context.strokeStyle = index === 0 ? "#333" : kFingerColours[fingerOf(index)];
      context.stroke();
      drawn += 1;
    });
  }
  context.restore();
  if (scene.roi) {
    const { width, height } = scene.roi;
    const [x, y] = at([scene.roi.x, scene.roi.y]);
    context.save();
    context.setLineDash([6 * unit, 4 * unit]);
    context.strokeStyle = "#00d0ff";
    context.lineWidth = 2 * unit;
    context.strokeRect(x, y, width * s, height * s);
    context.restore();
  }
  return drawn;
}
