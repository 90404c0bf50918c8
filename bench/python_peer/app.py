"""The benchmark's peer: the same two ONNX networks behind Flask, as a straightforward Python
deployment of MediaPipe Hands would serve them. Per request: decode, palm detection (letterbox,
forward, anchors, sigmoid, NMS), a rotated crop per palm, a landmark forward, JSON.

Serve it as a user would, one worker per core, e.g. (GRASP_MODELS: a mediapipe_hands model.json):

    GRASP_MODELS=build/models/default gunicorn -w $(nproc) -b 127.0.0.1:8090 \
        --chdir bench/python_peer app:app

Requests: POST /v1/recognize with a raw image body (?object=NAME) or multipart `image` + `object`.
"""

import json
import math
import os
import time

import cv2
import numpy as np
from flask import Flask, jsonify, request

PALM_SIZE = 192
LANDMARK_SIZE = 224
MIN_PALM_SCORE = 0.5
NMS_IOU = 0.3
MIN_PRESENCE = 0.5
MAX_HANDS = 2


def load_networks(directory):
    with open(os.path.join(directory, "model.json")) as f:
        meta = json.load(f)
    palm = cv2.dnn.readNetFromONNX(os.path.join(directory, meta["palm_detector"]))
    landmark = cv2.dnn.readNetFromONNX(os.path.join(directory, meta["landmark_model"]))
    return palm, landmark


def palm_anchors(size):
    anchors = []
    for stride, per_cell in ((8, 2), (16, 6)):
        cells = (size + stride - 1) // stride
        for y in range(cells):
            for x in range(cells):
                anchors.extend([((x + 0.5) / cells, (y + 0.5) / cells)] * per_cell)
    return np.array(anchors, dtype=np.float32)


app = Flask(__name__)
PALM_NET, LANDMARK_NET = load_networks(os.environ.get("GRASP_MODELS", "build/models/default"))
ANCHORS = palm_anchors(PALM_SIZE)


def letterbox(image, size):
    h, w = image.shape[:2]
    scale = size / max(h, w)
    resized = cv2.resize(image, (round(w * scale), round(h * scale)))
    top = (size - resized.shape[0]) // 2
    left = (size - resized.shape[1]) // 2
    boxed = cv2.copyMakeBorder(resized, top, size - resized.shape[0] - top, left,
                               size - resized.shape[1] - left, cv2.BORDER_CONSTANT, value=0)
    return boxed, scale, left, top


def detect_palms(image):
    boxed, scale, left, top = letterbox(image, PALM_SIZE)
    PALM_NET.setInput(cv2.dnn.blobFromImage(boxed, 1 / 255.0, swapRB=True))
    regressors, logits = PALM_NET.forward(["regressors", "classificators"])
    regressors = regressors.reshape(-1, 18)
    scores = 1 / (1 + np.exp(-np.clip(logits.reshape(-1), -100, 100)))
    keep = scores >= MIN_PALM_SCORE
    r, s, a = regressors[keep], scores[keep], ANCHORS[keep]
    if len(s) == 0:
        return []
    cx = a[:, 0] + r[:, 0] / PALM_SIZE
    cy = a[:, 1] + r[:, 1] / PALM_SIZE
    w = r[:, 2] / PALM_SIZE
    h = r[:, 3] / PALM_SIZE
    keypoints = np.tile(a, 7) + r[:, 4:] / PALM_SIZE
    boxes = np.stack([cx - w / 2, cy - h / 2, w, h], axis=1)
    kept = cv2.dnn.NMSBoxes(boxes.tolist(), s.tolist(), MIN_PALM_SCORE, NMS_IOU)

    def to_image(x, y):
        return (x * PALM_SIZE - left) / scale, (y * PALM_SIZE - top) / scale

    palms = []
    for i in np.array(kept).reshape(-1)[:MAX_HANDS]:
        x0, y0 = to_image(boxes[i, 0], boxes[i, 1])
        x1, y1 = to_image(boxes[i, 0] + boxes[i, 2], boxes[i, 1] + boxes[i, 3])
        points = [to_image(keypoints[i, 2 * k], keypoints[i, 2 * k + 1]) for k in range(7)]
        palms.append({"box": (x0, y0, x1 - x0, y1 - y0), "score": float(s[i]), "keypoints": points})
    return palms


def crop_transform(palm):
    """MediaPipe's crop: wrist -> middle MCP up, 2.6x the palm box, shifted to the fingers."""
    (wx, wy), (mx, my) = palm["keypoints"][0], palm["keypoints"][2]
    rotation = math.pi / 2 - math.atan2(-(my - wy), mx - wx)
    x, y, w, h = palm["box"]
    cx = x + w / 2 + math.sin(rotation) * 0.5 * h
    cy = y + h / 2 - math.cos(rotation) * 0.5 * h
    side = 2.6 * max(w, h)
    scale = side / LANDMARK_SIZE
    c, s = math.cos(rotation) * scale, math.sin(rotation) * scale
    half = LANDMARK_SIZE / 2
    return np.array([[c, -s, cx - (c * half - s * half)], [s, c, cy - (s * half + c * half)]])


def find_landmarks(image, palm):
    to_image = crop_transform(palm)
    crop = cv2.warpAffine(image, cv2.invertAffineTransform(to_image),
                          (LANDMARK_SIZE, LANDMARK_SIZE), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REPLICATE)
    LANDMARK_NET.setInput(cv2.dnn.blobFromImage(crop, 1 / 255.0, swapRB=True))
    points, flag, handedness, world = LANDMARK_NET.forward(
        ["landmarks", "hand_flag", "handedness", "world_landmarks"])
    presence = float(flag.reshape(-1)[0])
    if presence < MIN_PRESENCE:
        return None
    points = points.reshape(21, 3)
    xy = points[:, :2] @ to_image[:, :2].T + to_image[:, 2]
    right = float(handedness.reshape(-1)[0])
    x0, y0 = xy.min(axis=0)
    x1, y1 = xy.max(axis=0)
    return {
        "box": {"x": float(x0), "y": float(y0), "width": float(x1 - x0), "height": float(y1 - y0)},
        "score": palm["score"],
        "presence": presence,
        "handedness": "right" if right >= 0.5 else "left",
        "landmarks": np.column_stack([xy, points[:, 2]]).tolist(),
        "world_landmarks": world.reshape(21, 3).tolist(),
    }


@app.get("/health")
def health():
    return jsonify(status="ok")


@app.post("/v1/recognize")
def recognize():
    start = time.perf_counter()
    if "image" in request.files:
        data = request.files["image"].read()
        name = request.form.get("object", "")
    else:
        data = request.get_data()
        name = request.args.get("object", "")
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        return jsonify(error={"code": "invalid_input", "message": "not an image"}), 400
    palms = detect_palms(image)
    hands = [h for h in (find_landmarks(image, p) for p in palms) if h is not None]
    return jsonify(object=name, hand=hands[0] if hands else None, hands_found=len(hands),
                   network_runs={"palm_detector": 1, "landmark_model": len(palms)},
                   timings_ms={"total": 1000 * (time.perf_counter() - start)})
