"""The benchmark's metrics, as pure functions over distributions and labels.

Distributions are dicts from grasp id to probability (the server's JSON). Metrics are taken over
the dataset's own types only: a distribution is restricted to them and renormalized, and its
argmax there is the prediction. A distribution with no mass on any of them predicts NONE (counted
wrong: the method's answer lies outside the dataset's types). Ties go to the type listed first.
"""

import math

NONE = "none"
NLL_FLOOR = 1e-12  # a probability of 0 for the truth counts as this in the log-likelihood
NAN = float("nan")


def restrict(distribution, types):
    """The distribution over `types`, renormalized (a list in `types` order); None when it gives
    them no mass."""
    values = [max(0.0, float(distribution.get(t, 0.0))) for t in types]
    total = math.fsum(values)
    if not total > 0.0:
        return None
    return [v / total for v in values]


def predict(restricted, types):
    """(the argmax type or NONE, whether another type ties it within 1e-12)."""
    if restricted is None:
        return NONE, False
    best = max(range(len(types)), key=lambda i: (restricted[i], -i))
    tied = sum(1 for v in restricted if abs(v - restricted[best]) <= 1e-12) > 1
    return types[best], tied


def accuracy(truths, predictions):
    if not truths:
        return NAN
    return sum(1 for t, p in zip(truths, predictions) if t == p) / len(truths)


def per_type(truths, predictions, types):
    """{type: {"precision", "recall", "support", "predicted"}}: precision is NaN for a type never
    predicted, recall NaN for one with no photo."""
    out = {}
    for t in types:
        support = sum(1 for x in truths if x == t)
        predicted = sum(1 for p in predictions if p == t)
        hits = sum(1 for x, p in zip(truths, predictions) if x == t and p == t)
        out[t] = {"precision": hits / predicted if predicted else NAN,
                  "recall": hits / support if support else NAN,
                  "support": support, "predicted": predicted}
    return out


def confusion(truths, predictions, types):
    """Rows: true type in `types` order; columns: predicted type in `types` order, then NONE."""
    columns = list(types) + [NONE]
    matrix = [[0] * len(columns) for _ in types]
    for t, p in zip(truths, predictions):
        matrix[types.index(t)][columns.index(p)] += 1
    return matrix


def negative_log_likelihood(true_probabilities):
    """Mean -log p(truth), each p floored at NLL_FLOOR; NaN for no photos."""
    if not true_probabilities:
        return NAN
    return math.fsum(-math.log(max(p, NLL_FLOOR)) for p in true_probabilities) / len(
        true_probabilities)


def brier_score(restricted_rows, truths, types):
    """Mean over photos of the squared distance to the one-hot truth (sum over types)."""
    if not truths:
        return NAN
    total = 0.0
    for row, truth in zip(restricted_rows, truths):
        total += math.fsum((p - (1.0 if t == truth else 0.0)) ** 2 for p, t in zip(row, types))
    return total / len(truths)


def calibration_bins(confidences, correct, bins=10):
    """Top-label reliability over `bins` equal-width bins of [0, 1]: bin b holds confidences in
    (b/bins, (b+1)/bins], bin 0 also 0. A list of {"low", "high", "count", "confidence",
    "accuracy"} (confidence and accuracy NaN when empty)."""
    counts = [0] * bins
    sums = [0.0] * bins
    hits = [0] * bins
    for c, ok in zip(confidences, correct):
        b = min(bins - 1, max(0, math.ceil(c * bins) - 1))
        counts[b] += 1
        sums[b] += c
        hits[b] += 1 if ok else 0
    return [{"low": b / bins, "high": (b + 1) / bins, "count": counts[b],
             "confidence": sums[b] / counts[b] if counts[b] else NAN,
             "accuracy": hits[b] / counts[b] if counts[b] else NAN} for b in range(bins)]


def expected_calibration_error(confidences, correct, bins=10):
    """Top-label ECE: the count-weighted mean of |accuracy - confidence| over the bins."""
    n = len(confidences)
    if n == 0:
        return NAN
    return math.fsum(b["count"] / n * abs(b["accuracy"] - b["confidence"])
                     for b in calibration_bins(confidences, correct, bins) if b["count"])


def majority(labels, types):
    """The most frequent label (ties: first in `types`)."""
    return max(types, key=lambda t: (sum(1 for x in labels if x == t), -types.index(t)))
