// Says in words what the object's affordance did to the classifier's answer. Pure, for node tests.
import { apart } from "./doubt.js";
import { argmax } from "./distribution.js";

const p = (value) => value.toFixed(2);

// result: a POST /v1/recognize response; nameOf: grasp id -> display name.
export function explainFusion(result, nameOf = (id) => id) {
  const fromClassifier = argmax(result.classifier);
  const answer = result.grasp;
  const name = (id) => nameOf(id);
  const { query, name: objectName, known } = result.object;

  if (!result.affordance_used) {
    const why = !query
      ? "No object was given"
      : !known
        ? `“${query}” is not in the affordance database`
        : `The ${objectName}'s affordance puts no weight on this model's labels`;
    return `${why}, so the answer is the classifier's: ${name(answer)} (${p(result.fused[answer])}).`;
  }
  // An alias is the database's own; anything else was found through the dictionary.
  const dictionary = ["wordnet_synonym", "wordnet_hypernym", "head_noun"].includes(result.object.method);
  const owner = `the ${objectName}'s affordance` +
    (query && query.toLowerCase() !== objectName.toLowerCase()
      ? (dictionary ? ` (“${query}” by a dictionary match)` : ` (“${query}” is an alias)`) : "");
  const Owner = owner[0].toUpperCase() + owner.slice(1);
  if (result.affordance_conflict) {
    return `${Owner} allows only grasp types the classifier rules out, so the answer falls back ` +
      `to the classifier's: ${name(answer)} (${p(result.fused[answer])}).`;
  }
  if (fromClassifier !== answer) {
    // Numbers with the digits it takes to differ: "0.03 to 0.03" explains nothing.
    const chose = apart(result.classifier[fromClassifier], result.classifier[answer]);
    const gives = apart(result.affordance[answer], result.affordance[fromClassifier]);
    const preferred = chose.equal
      ? `The classifier could not tell ${name(fromClassifier)} from ${name(answer)} (${chose.a} each)`
      : `The classifier preferred ${name(fromClassifier)} (${chose.a} to ${chose.b})`;
    return `${Owner} moved ${name(answer)} above ${name(fromClassifier)}. ${preferred}, but the ` +
      `affordance gives ${name(answer)} ${gives.a} and ${name(fromClassifier)} ${gives.b}; ` +
      `fused, ${name(answer)} has ${p(result.fused[answer])}.`;
  }
  const before = result.classifier[answer];
  const after = result.fused[answer];
  if (Math.abs(after - before) < 0.005) {
    return `${Owner} left the classifier's answer as it was: ${name(answer)} (${p(after)}).`;
  }
  if (after > before) {
    const moved = apart(before, after);
    return `${Owner} agrees with the classifier and raised ${name(answer)} from ${moved.a} ` +
      `to ${moved.b}.`;
  }
  const runnerUp = argmax(Object.fromEntries(
    Object.entries(result.fused).filter(([id]) => id !== answer)));
  const moved = apart(before, after);
  return `${Owner} lowered ${name(answer)} from ${moved.a} to ${moved.b}, not enough to ` +
    `change the answer` + (runnerUp ? ` (next: ${name(runnerUp)}, ${p(result.fused[runnerUp])}).` : ".");
}
