// Pure helpers for grasp distributions: maps from grasp id to a number. No DOM here, so node
// can test them (tests/web/unit).

export function sum(values) {
  return Object.values(values).reduce((total, v) => total + v, 0);
}

// The id with the largest value; ties go to the first in insertion order. null when empty.
export function argmax(values) {
  let best = null;
  for (const [id, v] of Object.entries(values)) {
    if (best === null || v > values[best]) best = id;
  }
  return best;
}

// The id of the largest value when no other equals it; null on a tie or when empty.
export function uniqueMax(values) {
  const best = argmax(values);
  if (best === null) return null;
  const top = Object.values(values).filter((v) => v === values[best]).length;
  return top === 1 ? best : null;
}

// Scales to sum 1; an all-zero or empty map is returned as it is (there is nothing to scale).
export function normalize(values) {
  const total = sum(values);
  if (!(total > 0)) return { ...values };
  return Object.fromEntries(Object.entries(values).map(([id, v]) => [id, v / total]));
}

// Sets `id` to `value` (clamped to [0, 1]) and rescales the others so the whole still sums to 1,
// keeping their proportions. When the others are all zero they share the rest equally; a single
// type always holds 1.
export function rebalance(values, id, value) {
  const others = Object.keys(values).filter((key) => key !== id);
  if (others.length === 0) return { [id]: 1 };
  const v = Math.min(1, Math.max(0, Number.isFinite(value) ? value : 0));
  const rest = 1 - v;
  const othersTotal = others.reduce((total, key) => total + values[key], 0);
  const out = {};
  for (const key of Object.keys(values)) {
    if (key === id) out[key] = v;
    else out[key] = othersTotal > 0 ? (values[key] * rest) / othersTotal : rest / others.length;
  }
  return out;
}

// Drops `id` and rescales the rest to sum 1 (left empty when nothing with weight remains).
export function without(values, id) {
  const rest = { ...values };
  delete rest[id];
  return normalize(rest);
}

// A draft's values with type `id` added: weight 1 when it is the first, else 0 until edited.
export function withType(values, id) {
  return { ...values, [id]: Object.keys(values).length === 0 ? 1 : 0 };
}

// A draft's values on switching to `mode`: a distribution is the values normalized; counts are
// the saved counts when there are some, else the distribution read as percentages.
export function valuesForMode(mode, values, savedCounts) {
  if (mode === "distribution") return normalize(values);
  if (savedCounts && Object.keys(savedCounts).length) return { ...savedCounts };
  return Object.fromEntries(Object.entries(values).map(([id, p]) => [id, Math.round(p * 100)]));
}

// The ids to draw, in one order shared by every chart: by fused probability, then classifier.
// Keeps at most `limit` rows but never hides the winner of any chart.
export function chartRows(result, limit) {
  const ids = Object.keys(result.fused);
  ids.sort((a, b) => result.fused[b] - result.fused[a] || result.classifier[b] - result.classifier[a]);
  if (!limit || ids.length <= limit) return ids;
  const keep = new Set(ids.slice(0, limit));
  for (const chart of [result.classifier, result.affordance, result.fused]) keep.add(argmax(chart));
  return ids.filter((id) => keep.has(id));
}

// The `count` ids with the highest fused probability, for the Label view's shortcuts.
export function likeliest(fused, count) {
  return Object.entries(fused)
    .sort((a, b) => b[1] - a[1])
    .slice(0, count)
    .map(([id]) => id);
}
