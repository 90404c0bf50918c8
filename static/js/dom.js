// The page's small DOM helpers, shared by its views.

export const $ = (id) => document.getElementById(id);

// An element with properties and children: el("td", { className: "n" }, "0.25").
export const el = (tag, props = {}, ...children) => {
  const node = Object.assign(document.createElement(tag), props);
  node.append(...children);
  return node;
};

// A number rounded to `digits` and shown with exactly that many.
export const fixed = (value, digits = 3) => (Math.round(value * 10 ** digits) / 10 ** digits).toFixed(digits);

// A status line's text and its kind ("ok", "error" or none).
export const say = (node, text, kind = "") => {
  node.textContent = text;
  node.className = "status " + kind;
};
