// How sure an answer is, so the page can headline doubt as doubt. Pure, for node tests.

// Fused probabilities closer than this are shown as equal: a tie.
export const kTie = 0.001;
// Closer than this, the runner-up is named beside the answer: a close call.
export const kClose = 0.05;
// A hand whose landmarks are trusted less than this is flagged (its grasp may be a guess).
export const kLowQuality = 0.5;

// result: a POST /v1/recognize response. kind is "no-hand" (a hand model found none: the answer
// is the affordance and the prior alone), "tie", "close" or "answer".
export function answerDoubt(result) {
  const ranked = Object.entries(result.fused).sort((a, b) => b[1] - a[1]);
  const [top, second] = ranked;
  const tied = ranked.filter(([, p]) => top[1] - p < kTie).map(([id]) => id);
  const hand = result.hand;
  const quality = hand && typeof hand.quality === "number" ? hand.quality : null;
  const handless = !hand && result.model && result.model.kind !== "image_cnn";
  let kind = "answer";
  if (handless) kind = "no-hand";
  else if (tied.length > 1) kind = "tie";
  else if (second && top[1] - second[1] < kClose) kind = "close";
  return {
    kind,
    tied,
    top: top[0],
    second: second ? second[0] : null,
    quality,
    lowQuality: quality !== null && quality < kLowQuality,
  };
}

// Both numbers with the fewest digits (2 to 6) that tell them apart; equal: true when even 6
// digits do not.
export function apart(a, b) {
  for (let digits = 2; digits <= 6; ++digits) {
    const [x, y] = [a.toFixed(digits), b.toFixed(digits)];
    if (x !== y) return { a: x, b: y, equal: false };
  }
  return { a: a.toFixed(2), b: b.toFixed(2), equal: true };
}

// "A, B and C".
export function listed(names) {
  if (names.length <= 1) return names.join("");
  return `${names.slice(0, -1).join(", ")} and ${names[names.length - 1]}`;
}

// The headline's words: {name, detail} for the answer line.
export function headline(result, nameOf = (id) => id) {
  const doubt = answerDoubt(result);
  const p = (id) => result.fused[id];
  if (doubt.kind === "no-hand") {
    const guess = doubt.tied.length > 1
      ? `a tie between ${listed(doubt.tied.map(nameOf))} (${p(doubt.top).toFixed(3)} each)`
      : `${nameOf(doubt.top)} (${p(doubt.top).toFixed(3)})`;
    return { name: "No hand found",
      detail: `With no hand to see, only the object's affordance and the prior speak: ${guess}.` };
  }
  if (doubt.kind === "tie") {
    return { name: `A tie: ${listed(doubt.tied.map(nameOf))}`,
      detail: `${p(doubt.top).toFixed(3)} each; the image does not decide between them.` };
  }
  if (doubt.kind === "close") {
    const { a, b } = apart(p(doubt.top), p(doubt.second));
    return { name: `${nameOf(doubt.top)}, or ${nameOf(doubt.second)}`,
      detail: `A close call: ${a} against ${b}.` };
  }
  return { name: nameOf(doubt.top), detail: "" };
}
