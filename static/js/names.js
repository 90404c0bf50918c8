// Near misses of names: "did you mean" for a misspelled object. Pure, for node tests.

// Folds a name as the server's name_key does for ASCII: lowercase, no spaces or punctuation.
export const keyOf = (name) => String(name).toLowerCase().replace(/[\s_\-.,;:'"()]+/g, "");

// Edit distance, a swap of two neighbours counting as one edit.
function distance(a, b, limit) {
  if (Math.abs(a.length - b.length) > limit) return limit + 1;
  let before = [];
  let row = Array.from({ length: b.length + 1 }, (_, j) => j);
  for (let i = 1; i <= a.length; ++i) {
    const next = [i];
    for (let j = 1; j <= b.length; ++j) {
      next[j] = Math.min(row[j] + 1, next[j - 1] + 1, row[j - 1] + (a[i - 1] === b[j - 1] ? 0 : 1));
      if (i > 1 && j > 1 && a[i - 1] === b[j - 2] && a[i - 2] === b[j - 1]) {
        next[j] = Math.min(next[j], before[j - 2] + 1);
      }
    }
    [before, row] = [row, next];
  }
  return row[b.length];
}

// The one of `names` nearest to `query` (within a quarter of its length, 1 to 3 edits, and no
// other as near), or null: the server's nearest_name, for the names the page already has.
export function nearestName(query, names) {
  const key = keyOf(query);
  if (!key) return null;
  const limit = Math.min(3, Math.max(1, Math.floor(key.length / 4)));
  let best = null;
  let bestDistance = limit + 1;
  let tied = false;
  for (const name of names) {
    const other = keyOf(name);
    if (other === key) return null;
    const d = distance(key, other, limit);
    if (d < bestDistance) {
      [best, bestDistance, tied] = [name, d, false];
    } else if (d === bestDistance && best !== null && keyOf(best) !== other) {
      tied = true;
    }
  }
  return best !== null && bestDistance <= limit && !tied ? best : null;
}
