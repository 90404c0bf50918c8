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
// onMany(files), when given, hears of two or more images at once.
export function acceptImages(zone, input, onImage, onRefused = () => {}, onMany = null) {
  const take = (files, fallbackName) => {
    const images = Array.from(files || []).filter((file) => file.type.startsWith("image/"));
    if (onMany && images.length > 1) onMany(images);
    else if (images.length) onImage(images[0], images[0].name || fallbackName);
    else if (notAnImage(files)) onRefused(notAnImage(files));
  };
  input.addEventListener("change", () => {
    take(input.files, "image");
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
    take(event.dataTransfer && event.dataTransfer.files, "dropped image");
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
