"""The default model's p(g|i) recalibrated out of fold: what calibration alone does to fusion.

The default head was calibrated on synthetic hands; on real photos it may be over- or
under-confident. Here, for each fold, a temperature T and a prior mix m are fitted by
log-likelihood on the OTHER folds' photos (the training part) and applied to the fold's own:

    p'(g|i) = (1 - m) * p(g|i)^(1/T) / Z + m * p(g)

over the dataset's types (each distribution restricted to them, as every metric here is), and the
fused answer is taken again as the server takes it: p(g|i,o) ∝ p'(g|i) * p(g|o) / p(g). Nothing
of this is in the server or committed (the photos have no licence); it is a measurement, so that
the report can say what the default head's calibration costs or gains (pure Python).
"""

import math

TEMPERATURES = [0.5 * 100.0 ** (i / 59) for i in range(60)]  # 0.5 ... 50, log-spaced
MIXES = [i / 20 for i in range(19)]  # 0 ... 0.9
FLOOR = 1e-12


def calibrate(restricted, temperature, mix, prior):
    """p' of one restricted distribution (None stays None)."""
    if restricted is None:
        return None
    powered = [max(p, 1e-300) ** (1.0 / temperature) for p in restricted]
    total = math.fsum(powered)
    return [(1.0 - mix) * v / total + mix * q for v, q in zip(powered, prior)]


def fuse(classifier, affordance, prior):
    """p(g|i,o) ∝ p(g|i) p(g|o) / p(g), renormalized; None without mass."""
    if classifier is None or affordance is None:
        return None
    values = [c * a / q for c, a, q in zip(classifier, affordance, prior)]
    total = math.fsum(values)
    return [v / total for v in values] if total > 0.0 else None


def fit(rows, truths):
    """(T, m) with the least mean -log p'(truth) over `rows` (restricted distributions with
    their prior) and `truths` (indices of the true type); rows without a distribution are
    skipped."""
    pairs = [(r, t) for r, t in zip(rows, truths) if r["classifier"] is not None]

    def loss(temperature, mix):
        return math.fsum(-math.log(max(calibrate(r["classifier"], temperature, mix,
                                                 r["prior"])[t], FLOOR)) for r, t in pairs)
    return min(((t, m) for t in TEMPERATURES for m in MIXES), key=lambda g: loss(*g))


def fit_folds(fit_rows, truths, fold_of, folds):
    """[(T, m)] per fold, each fitted on `fit_rows`' photos ({photo index: row}) of the other
    folds (`truths`: {photo index: true type index}); None for a fold with nothing to fit on."""
    params = []
    for fold in range(folds):
        others = [i for i in fit_rows if fold_of[i] != fold and i in truths]
        params.append(fit([fit_rows[i] for i in others], [truths[i] for i in others])
                      if others else None)
    return params


def recalibrated(predictions, params, fold_of):
    """`predictions` ({photo index: row}, rows as run_eval.record gives them, with "prior") with
    "classifier" and "fused" recalibrated by their fold's (T, m) of `params` (fit_folds)."""
    out = {}
    for i, row in predictions.items():
        chosen = params[fold_of[i]]
        if chosen is None:
            out[i] = row
            continue
        new = dict(row)
        new["classifier"] = calibrate(row["classifier"], chosen[0], chosen[1], row["prior"])
        new["fused"] = fuse(new["classifier"], row["affordance"], row["prior"])
        out[i] = new
    return out
