// The page's pure logic, run by node's own test runner (no browser, no npm packages).
import assert from "node:assert/strict";
import test from "node:test";

import {
  chartRows, likeliest, normalize, rebalance, sum, uniqueMax, valuesForMode, withType, without,
} from "../../../static/js/distribution.js";
import { cellText, changeNote, fractionalCount } from "../../../static/js/editor.js";
import { forPeople } from "../../../static/js/api.js";
import { nearestName } from "../../../static/js/names.js";
import { answerDoubt, apart, headline, listed } from "../../../static/js/doubt.js";
import { notAnImage } from "../../../static/js/image_source.js";
import { sentSize } from "../../../static/js/state.js";
import { explainFusion } from "../../../static/js/explain.js";
import { graspIdOf } from "../../../static/js/label.js";
import { clampZoom, fingerOf, fitScale, kHandConnections, kMaxZoom, zoomAbout } from "../../../static/js/overlay.js";
import { parseRoi } from "../../../static/js/recognize.js";

const close = (actual, expected) => {
  for (const [id, v] of Object.entries(expected)) assert.ok(Math.abs(actual[id] - v) < 1e-12, `${id}: ${actual[id]} != ${v}`);
  assert.deepEqual(Object.keys(actual).sort(), Object.keys(expected).sort());
};

test("rebalance keeps the sum at 1 and the others' proportions", () => {
  const out = rebalance({ a: 0.5, b: 0.3, c: 0.2 }, "a", 0.8);
  close(out, { a: 0.8, b: 0.12, c: 0.08 });
  assert.ok(Math.abs(sum(out) - 1) < 1e-12);
});

test("rebalance shares the rest equally when the others are all zero", () => {
  close(rebalance({ a: 1, b: 0, c: 0 }, "a", 0.4), { a: 0.4, b: 0.3, c: 0.3 });
});

test("rebalance clamps to [0, 1], and a lone type holds 1", () => {
  close(rebalance({ a: 0.5, b: 0.5 }, "a", 7), { a: 1, b: 0 });
  close(rebalance({ a: 0.5, b: 0.5 }, "a", -1), { a: 0, b: 1 });
  close(rebalance({ a: 0.5, b: 0.5 }, "a", NaN), { a: 0, b: 1 });
  close(rebalance({ a: 1 }, "a", 0.2), { a: 1 });
});

test("normalize and without", () => {
  close(normalize({ a: 2, b: 6 }), { a: 0.25, b: 0.75 });
  close(normalize({ a: 0 }), { a: 0 });
  close(without({ a: 0.5, b: 0.25, c: 0.25 }, "a"), { b: 0.5, c: 0.5 });
});

test("uniqueMax marks nothing on a tie", () => {
  assert.equal(uniqueMax({ a: 0.25, b: 0.25 }), null);
  assert.equal(uniqueMax({ a: 0.2, b: 0.8 }), "b");
  assert.equal(uniqueMax({}), null);
});

test("chartRows orders by fused and never hides a chart's winner", () => {
  const result = {
    fused: { a: 0.5, b: 0.3, c: 0.15, d: 0.05 },
    classifier: { a: 0.1, b: 0.1, c: 0.1, d: 0.7 },
    affordance: { a: 0.6, b: 0.3, c: 0.1, d: 0 },
  };
  assert.deepEqual(chartRows(result, 0), ["a", "b", "c", "d"]);
  assert.deepEqual(chartRows(result, 2), ["a", "b", "d"]);
  assert.deepEqual(likeliest(result.fused, 2), ["a", "b"]);
});

const base = {
  grasp: "medium_wrap",
  classifier: { power_sphere: 0.45, medium_wrap: 0.3, tripod: 0.25 },
  affordance: { power_sphere: 0.05, medium_wrap: 0.7, tripod: 0.25 },
  fused: { power_sphere: 0.09, medium_wrap: 0.81, tripod: 0.1 },
  object: { query: "mug", name: "mug", known: true },
  affordance_used: true,
  affordance_conflict: false,
};
const names = (id) => ({ medium_wrap: "Medium Wrap", power_sphere: "Power Sphere" })[id] || id;

test("explainFusion says which type the affordance moved above which", () => {
  assert.match(explainFusion(base, names), /^The mug's affordance moved Medium Wrap above Power Sphere\. /);
  assert.match(explainFusion(base, names), /fused, Medium Wrap has 0\.81\.$/);
});

test("explainFusion for agreement, a drop that keeps the answer, and an alias", () => {
  const agree = { ...base, classifier: { power_sphere: 0.2, medium_wrap: 0.6, tripod: 0.2 } };
  assert.match(explainFusion(agree, names), /agrees with the classifier and raised Medium Wrap from 0\.60 to 0\.81/);
  const lowered = { ...agree, fused: { power_sphere: 0.3, medium_wrap: 0.5, tripod: 0.2 } };
  assert.match(explainFusion(lowered, names), /lowered Medium Wrap from 0\.60 to 0\.50, not enough .* \(next: Power Sphere, 0\.30\)/);
  const alias = { ...base, object: { query: "cup", name: "mug", known: true } };
  assert.match(explainFusion(alias, names), /^The mug's affordance \(“cup” is an alias\) moved/);
});

test("explainFusion calls a dictionary match one, not an alias", () => {
  const found = { ...base, object: { query: "mustard_bottle", name: "bottle", known: true, method: "head_noun" } };
  assert.match(explainFusion(found, names), /^The bottle's affordance \(“mustard_bottle” by a dictionary match\) moved/);
  const alias = { ...base, object: { query: "cup", name: "mug", known: true, method: "alias" } };
  assert.match(explainFusion(alias, names), /\(“cup” is an alias\)/);
});

test("explainFusion when no affordance was used", () => {
  const without = { ...base, affordance_used: false, fused: base.classifier, grasp: "power_sphere" };
  assert.match(explainFusion({ ...without, object: { query: "", name: null, known: false } }, names),
    /^No object was given, so the answer is the classifier's: Power Sphere \(0\.45\)\.$/);
  assert.match(explainFusion({ ...without, object: { query: "vase", name: null, known: false } }, names),
    /^“vase” is not in the affordance database/);
  assert.match(explainFusion(without, names), /^The mug's affordance puts no weight on this model's labels/);
  assert.match(explainFusion({ ...base, affordance_conflict: true }, names), /rules out/);
});

test("graspIdOf resolves display names, ids and aliases forgivingly", () => {
  const types = [{ id: "lateral", name: "Lateral", aliases: ["Lateral pinch", "Key pinch"] },
    { id: "medium_wrap", name: "Medium Wrap", aliases: [] }];
  assert.equal(graspIdOf("medium wrap", types), "medium_wrap");
  assert.equal(graspIdOf("Medium-Wrap", types), "medium_wrap");
  assert.equal(graspIdOf("key pinch", types), "lateral");
  assert.equal(graspIdOf(" nonsense ", types), "nonsense");
});

test("the hand skeleton joins all 21 landmarks; fingers are numbered thumb to pinky", () => {
  assert.equal(kHandConnections.length, 21);
  const joined = new Set(kHandConnections.flat());
  assert.deepEqual([...joined].sort((a, b) => a - b), Array.from({ length: 21 }, (_, i) => i));
  assert.deepEqual([0, 1, 4, 5, 8, 17, 20].map(fingerOf), [-1, 0, 0, 1, 1, 4, 4]);
  assert.equal(fitScale(640, 480, 320, 1000), 0.5);
  assert.equal(fitScale(640, 480, 1000, 240), 0.5);
});

test("parseRoi and cellText", () => {
  assert.deepEqual(parseRoi("10, 20,30,40"), { x: 10, y: 20, width: 30, height: 40 });
  assert.equal(parseRoi("10,20,0,40"), null);
  assert.equal(parseRoi("a,b,c,d"), null);
  assert.equal(parseRoi(""), null);
  assert.deepEqual([0, 0.004, 0.005, 0.5].map(cellText), ["", "<.01", "0.01", "0.50"]);
});

test("apart gives two numbers the digits it takes to differ, or says they are equal", () => {
  assert.deepEqual(apart(0.031, 0.034), { a: "0.031", b: "0.034", equal: false });
  assert.deepEqual(apart(0.5, 0.25), { a: "0.50", b: "0.25", equal: false });
  assert.deepEqual(apart(0.1, 0.1), { a: "0.10", b: "0.10", equal: true });
  assert.equal(listed(["A", "B", "C"]), "A, B and C");
});

const handModel = { kind: "mediapipe_hands" };
const someHand = (quality) => ({ box: {}, score: 0.9, quality });

test("answerDoubt: ties, close calls, no hand and low quality", () => {
  const tie = { fused: { a: 0.107, b: 0.107, c: 0.107, d: 0.107, e: 0.05 }, hand: someHand(0.22), model: handModel };
  assert.equal(answerDoubt(tie).kind, "tie");
  assert.deepEqual(answerDoubt(tie).tied, ["a", "b", "c", "d"]);
  assert.equal(answerDoubt(tie).lowQuality, true);
  assert.match(headline(tie).name, /^A tie: a, b, c and d$/);
  const noHand = { fused: { a: 0.3, b: 0.3, c: 0.4 }, hand: null, model: handModel };
  assert.equal(answerDoubt(noHand).kind, "no-hand");
  assert.equal(headline(noHand).name, "No hand found");
  const cnn = { fused: { a: 0.9, b: 0.1 }, hand: null, model: { kind: "image_cnn" } };
  assert.equal(answerDoubt(cnn).kind, "answer", "an image CNN finds no hands and needs none");
  const close = { fused: { a: 0.52, b: 0.48 }, hand: someHand(0.9), model: handModel };
  assert.equal(answerDoubt(close).kind, "close");
  assert.equal(headline(close).detail, "A close call: 0.52 against 0.48.");
  assert.equal(answerDoubt(close).lowQuality, false);
  const clear = { fused: { a: 0.8, b: 0.2 }, hand: someHand(null), model: handModel };
  assert.equal(answerDoubt(clear).kind, "answer");
  assert.equal(answerDoubt(clear).quality, null);
});

test("explainFusion never compares two numbers that print the same", () => {
  const near = { ...base, classifier: { power_sphere: 0.0312, medium_wrap: 0.0304, tripod: 0.01 } };
  const text = explainFusion(near, names);
  assert.match(text, /preferred Power Sphere \(0\.031 to 0\.030\)/);
  const same = { ...base, classifier: { power_sphere: 0.03, medium_wrap: 0.03, tripod: 0.01 } };
  assert.match(explainFusion(same, names), /could not tell Power Sphere from Medium Wrap \(0\.03 each\)/);
});

test("forPeople drops what only the server's operator can act on", () => {
  assert.equal(forPeople(413, "the request body is over 32 MiB; raise it with --max-body-mb"),
    "the request body is over 32 MiB (choose a smaller file, or ask whoever runs the server)");
  assert.equal(forPeople(400, "no \"image\" file part"), "no \"image\" file part");
  assert.equal(forPeople(401, "this write needs the header with the --api-key"), "This needs the server's API key.");
});

test("notAnImage and sentSize", () => {
  assert.equal(notAnImage([{ name: "notes.pdf", type: "application/pdf" }]),
    "notes.pdf is not an image: choose a photo (JPEG, PNG, WebP or BMP).");
  assert.equal(notAnImage([{ name: "a.png", type: "image/png" }]), null);
  assert.equal(notAnImage([]), null);
  assert.deepEqual(sentSize(640, 480), { width: 640, height: 480, shrunk: false });
  assert.deepEqual(sentSize(6000, 4500), { width: 4096, height: 3072, shrunk: true });
});

test("zoomAbout keeps the point under the cursor and the view inside the image", () => {
  const whole = { zoom: 1, x: 0, y: 0 };
  const twice = zoomAbout(whole, 2, 320, 240, 640, 480);  // about the centre
  assert.deepEqual(twice, { zoom: 2, x: 160, y: 120 });
  const corner = zoomAbout(whole, 2, 0, 0, 640, 480);
  assert.deepEqual(corner, { zoom: 2, x: 0, y: 0 });
  assert.equal(zoomAbout(whole, 0.5, 10, 10, 640, 480).zoom, 1, "never smaller than the whole image");
  assert.equal(zoomAbout({ zoom: 10, x: 0, y: 0 }, 4, 0, 0, 640, 480).zoom, kMaxZoom);
  assert.deepEqual(clampZoom({ zoom: 2, x: 500, y: -5 }, 640, 480), { zoom: 2, x: 320, y: 0 });
});

test("changeNote lists what a save moved, largest first; fractionalCount finds a half observation", () => {
  assert.equal(changeNote({ a: 0.6, b: 0.4 }, { a: 0.75, b: 0.25 }), "a 0.60 → 0.75, b 0.40 → 0.25");
  assert.equal(changeNote({ a: 0.5 }, { a: 0.5 }), "p(g|o) is unchanged");
  assert.equal(changeNote({}, { c: 1 }), "c 0.00 → 1.00");
  assert.deepEqual(fractionalCount({ a: 2, b: 0.5 }), ["b", 0.5]);
  assert.equal(fractionalCount({ a: 2, b: 3 }), null);
});

test("nearestName suggests a near miss, and nothing when two are as near or none is", () => {
  const names = ["mustard bottle", "bottle", "mug", "cup", "pitcher"];
  assert.equal(nearestName("musturd bottle", names), "mustard bottle");
  assert.equal(nearestName("pitchr", names), "pitcher");
  assert.equal(nearestName("botlte", names), "bottle", "a swap of neighbours is one edit");
  assert.equal(nearestName("mug", names), null, "a known name needs no suggestion");
  assert.equal(nearestName("mux", ["mug", "mud"]), null, "a tie suggests nothing");
  assert.equal(nearestName("xylophone", names), null);
});

test("a draft's added type and its values on switching mode", () => {
  assert.deepEqual(withType({}, "tripod"), { tripod: 1 });
  assert.deepEqual(withType({ tripod: 1 }, "power_sphere"), { tripod: 1, power_sphere: 0 });
  close(valuesForMode("distribution", { a: 3, b: 1 }, { a: 3, b: 1 }), { a: 0.75, b: 0.25 });
  assert.deepEqual(valuesForMode("counts", { a: 0.75, b: 0.25 }, { a: 6, b: 2 }), { a: 6, b: 2 });
  assert.deepEqual(valuesForMode("counts", { a: 0.756, b: 0.244 }, {}), { a: 76, b: 24 });
  assert.deepEqual(valuesForMode("counts", { a: 0.5, b: 0.5 }, undefined), { a: 50, b: 50 });
});
