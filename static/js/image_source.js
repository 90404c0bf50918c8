// Where an image can come from: a dropped or chosen file, the clipboard, or a webcam frame.

export function firstImage(files) {
  return Array.from(files || []).find((file) => file.type.startsWith("image/")) || null;
}

// What to say when files were given but none is an image.
export function notAnImage(files) {
  const list = Array.from(files || []);
  if (list.length === 0 || firstImage(list)) return null;
  const name = list[0].name || "that file";
  return `${name} is not an image: choose a photo (JPEG, PNG, WebP or BMP).`;
}

// Wires a drop zone and a file input to onImage(blob, name); onRefused(message) hears of files
// that are not images.
export function acceptImages(zone, input, onImage, onRefused = () => {}) {
  input.addEventListener("change", () => {
    const file = firstImage(input.files);
    if (file) onImage(file, file.name);
    else if (notAnImage(input.files)) onRefused(notAnImage(input.files));
    input.value = "";
  });
  for (const type of ["dragenter", "dragover"]) {
    zone.addEventListener(type, (event) => {
      event.preventDefault();
      zone.classList.add("dragging");
    });
  }
  zone.addEventListener("dragleave", () => zone.classList.remove("dragging"));
  zone.addEventListener("drop", (event) => {
    event.preventDefault();
    zone.classList.remove("dragging");
    const files = event.dataTransfer && event.dataTransfer.files;
    const file = firstImage(files);
    if (file) onImage(file, file.name || "dropped image");
    else if (notAnImage(files)) onRefused(notAnImage(files));
  });
}

export function imageFromPaste(event) {
  const data = event.clipboardData;
  if (!data) return null;
  const file = firstImage(data.files) ||
    Array.from(data.items || []).filter((i) => i.kind === "file").map((i) => i.getAsFile())
      .find((f) => f && f.type.startsWith("image/"));
  return file || null;
}

// getUserMedia needs a secure context: https, or the page opened on localhost.
export class Webcam {
  constructor(video) {
    this.video = video;
    this.stream = null;
  }

  static unavailableReason() {
    if (!window.isSecureContext) {
      return "the webcam needs the page on https or on localhost (browsers refuse it elsewhere)";
    }
    if (!navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) {
      return "this browser gives no access to a camera";
    }
    return null;
  }

  async start() {
    this.stream = await navigator.mediaDevices.getUserMedia({ video: true, audio: false });
    this.video.srcObject = this.stream;
    await this.video.play();
  }

  async frame() {
    const canvas = document.createElement("canvas");
    canvas.width = this.video.videoWidth;
    canvas.height = this.video.videoHeight;
    canvas.getContext("2d").drawImage(this.video, 0, 0);
    return new Promise((resolve, reject) => canvas.toBlob(
      (blob) => (blob ? resolve(blob) : reject(new Error("the camera gave no frame"))),
      "image/jpeg", 0.92));
  }

  stop() {
    if (this.stream) this.stream.getTracks().forEach((track) => track.stop());
    this.stream = null;
    this.video.srcObject = null;
  }
}
