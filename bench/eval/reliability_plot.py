"""The reliability plot of p(g|i): one panel per model, accuracy against confidence per bin, drawn
with OpenCV (Debian's python3-opencv) and written as PNG."""

import math


def write_reliability_png(path, panels):
    """`panels`: [(title, bins, ece)] with bins as grasp_metrics.calibration_bins returns them.
    Returns None when written, else why not (no OpenCV)."""
    try:
        import cv2
        import numpy as np
    except ImportError as e:
        return "python3-opencv is not installed (%s)" % e
    size, margin, top = 360, 60, 50
    width = len(panels) * (size + 2 * margin)
    height = size + top + 2 * margin + 20
    image = np.full((height, width, 3), 255, np.uint8)
    font = cv2.FONT_HERSHEY_SIMPLEX
    black, grey, blue, red = (0, 0, 0), (200, 200, 200), (180, 110, 30), (40, 40, 220)
    for k, (title, bins, ece) in enumerate(panels):
        x0 = k * (size + 2 * margin) + margin
        y0 = top + margin + size  # the origin, bottom left

        def at(cx, cy):
            return int(round(x0 + cx * size)), int(round(y0 - cy * size))

        for tick in range(11):
            t = tick / 10
            cv2.line(image, at(t, 0), at(t, 1), grey, 1)
            cv2.line(image, at(0, t), at(1, t), grey, 1)
            if tick % 2 == 0:
                cv2.putText(image, "%.1f" % t, (at(t, 0)[0] - 12, y0 + 18), font, 0.4, black, 1)
                cv2.putText(image, "%.1f" % t, (x0 - 32, at(0, t)[1] + 4), font, 0.4, black, 1)
        for b in bins:
            if not b["count"]:
                continue
            left, right = at(b["low"], 0)[0] + 2, at(b["high"], 0)[0] - 2
            cv2.rectangle(image, (left, at(0, b["accuracy"])[1]), (right, y0), blue, -1)
            if not math.isnan(b["confidence"]):
                y = at(0, b["confidence"])[1]
                cv2.line(image, (left, y), (right, y), red, 2)
            cv2.putText(image, "%d" % b["count"], (left, at(0, b["accuracy"])[1] - 4), font, 0.35,
                        black, 1)
        cv2.line(image, at(0, 0), at(1, 1), black, 1)
        cv2.rectangle(image, at(0, 1), at(1, 0), black, 1)
        cv2.putText(image, title, (x0, top - 20), font, 0.55, black, 1)
        cv2.putText(image, "ECE %.3f (%d bins)" % (ece, len(bins)), (x0, top + 5), font, 0.45,
                    black, 1)
        cv2.putText(image, "confidence (top p(g|i))", (x0 + 90, y0 + 40), font, 0.45, black, 1)
        cv2.putText(image, "accuracy", (x0 - 55, top + margin - 12), font, 0.45, black, 1)
    cv2.putText(image, "bars: accuracy per bin (photos counted above); red: mean confidence",
                (margin, height - 10), font, 0.45, black, 1)
    if not cv2.imwrite(path, image):
        return "cannot write %s" % path
    return None
