// The one place that talks to the server: JSON decoding, the error shape, and the API key.
// A request that gets 401 (a write, or a read on a server started with --read-key) asks for the
// key once (through the prompt the page installs), keeps it in sessionStorage for this tab, and
// is retried with "Authorization: Bearer KEY", which every later request carries.

const kKeyStorage = "grasp.apiKey";

// The server's message as a page user can act on it: the parts that name a server flag
// ("raise it with --max-body-mb") are for whoever runs the server, not for the person here.
export function forPeople(status, message) {
  const kept = String(message || "").split(/;\s*/).filter((part) => !/--[a-z]/.test(part));
  if (kept.length > 0 && kept.join("").trim()) {
    let text = kept.join("; ");
    if (status === 413) text += " (choose a smaller file, or ask whoever runs the server)";
    return text;
  }
  if (status === 413) return "This is larger than the server accepts: choose a smaller file.";
  if (status === 401) return "This needs the server's API key.";
  return `The server refused this (${status}).`;
}

export class ApiError extends Error {
  constructor(status, code, message, body) {
    super(forPeople(status, message));
    this.serverMessage = message;
    this.status = status;
    this.code = code;
    this.body = body;
  }
}

let keyPrompt = null;
let pendingPrompt = null;
const keyListeners = new Set();

// prompt(reason) resolves to the key the person typed, or null when they cancel.
// reason is "needed" (no key yet, for a change), "read" (no key yet, for a read) or "refused"
// (the kept key got 401).
export function setKeyPrompt(prompt) {
  keyPrompt = prompt;
}

export function apiKey() {
  return sessionStorage.getItem(kKeyStorage);
}

export function forgetKey() {
  sessionStorage.removeItem(kKeyStorage);
  keyListeners.forEach((listener) => listener(null));
}

export function onKeyChange(listener) {
  keyListeners.add(listener);
}

// Several requests failing at once share one question.
export function askForKey(reason) {
  if (!pendingPrompt) {
    pendingPrompt = Promise.resolve(keyPrompt ? keyPrompt(reason) : null).finally(() => {
      pendingPrompt = null;
    });
  }
  return pendingPrompt.then((key) => {
    if (key) {
      sessionStorage.setItem(kKeyStorage, key);
      keyListeners.forEach((listener) => listener(key));
    }
    return key;
  });
}

export function revisionOf(etag) {
  const match = /r(\d+)/.exec(etag || "");
  return match ? Number(match[1]) : null;
}

async function decode(response) {
  const type = response.headers.get("Content-Type") || "";
  let body = null;
  if (response.status !== 204 && response.status !== 304) {
    body = type.includes("json") ? await response.json().catch(() => null) : await response.text();
  }
  if (!response.ok && response.status !== 304) {
    const error = body && body.error;
    throw new ApiError(response.status, error ? error.code : "http_" + response.status,
      error ? error.message : `${response.status} ${response.statusText}`, body);
  }
  return { status: response.status, etag: response.headers.get("ETag"), body };
}

// options: json (sent as JSON), body (FormData, Blob or text), headers.
export async function request(method, url, options = {}) {
  const send = (key) => {
    const headers = new Headers(options.headers || {});
    let body = options.body;
    if (options.json !== undefined) {
      headers.set("Content-Type", "application/json");
      body = JSON.stringify(options.json);
    }
    if (key) headers.set("Authorization", `Bearer ${key}`);
    return fetch(url, { method, headers, body });
  };
  let key = apiKey();
  let response = await send(key);
  while (response.status === 401) {
    // Another request may have been given a key while this one was on its way without it.
    const kept = apiKey();
    key = kept && kept !== key ? kept
      : await askForKey(key ? "refused" : method === "GET" ? "read" : "needed");
    if (!key) break;
    response = await send(key);
  }
  return decode(response);
}

export const get = (url) => request("GET", url);

export const objectUrl = (name) => `/v1/objects/${encodeURIComponent(name)}`;
