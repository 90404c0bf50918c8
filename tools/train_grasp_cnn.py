#!/usr/bin/python3
"""Fine-tunes a torchvision CNN on hand crops sorted by grasp type and exports it for the server.

Usage:
  train_grasp_cnn.py DATA OUT_DIR [--arch resnet18] [--size 224] [--epochs 30] [--seed 0] ...
  train_grasp_cnn.py DATA OUT_DIR --evaluate [--report FILE]
  train_grasp_cnn.py --list-grasp-types

DATA is laid out as the paper's reference implementation has it: DATA/train/<grasp>/*.jpg and
DATA/valid/<grasp>/*.jpg, folder names such as MediumWrap or Prismatic_2-finger. They map to the
server's grasp ids by its own forgiving rule (lowercase, non-alphanumerics dropped, plus its
aliases such as "Thumb-2 finger"); an unknown name stops the script before any training.

Training starts from ImageNet weights when they can be had without a download: --weights PATH
(a state dict), or the file torchvision keeps in its cache (torch.hub.get_dir()/checkpoints).
Nothing is ever fetched; without weights the network is trained from scratch, and the script says
so. Validation, the exported model.json and the server share one preprocessing (centre crop,
stretch resize with OpenCV, RGB, /255, (x - mean) / std), ported here from
server/vision/preprocessing.cpp, so the valid accuracy printed is the accuracy the server gets.

OUT_DIR receives model.onnx (opset 11, a fixed 1x3xHxW input, eval mode, constant folding) and
model.json (labels in output order, the preprocessing, "logits", the training label frequencies
as the prior). The ONNX graph is loaded and run by OpenCV DNN on a few valid images before
model.json is written; a difference from torch above --tolerance stops the script.

--evaluate runs the exported model in OUT_DIR through OpenCV, as the server does, on DATA/valid
and prints per grasp type precision and recall (NaN where nothing was predicted), the accuracy
and the confusion matrix; it needs no torch.

Needs Debian's python3-numpy, python3-opencv and python3-onnx; training also python3-torch and
python3-torchvision; python3-tqdm draws the progress bar when it is installed.
"""

import argparse
import copy
import json
import math
import os
import random
import sys
import time

# The server's grasp ids, in Feix order, and the aliases it takes besides them. Display names fold
# onto the ids, so these are every name the server accepts. The one list is grasp_types.json,
# beside this script; tests/server/core/grasp_taxonomy_test.cpp holds it to the C++ taxonomy.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "grasp_types.json")) as f:
    _GRASP_TYPES = json.load(f)
GRASP_IDS = _GRASP_TYPES["grasp_types"]
GRASP_ALIASES = _GRASP_TYPES["aliases"]

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff", ".ppm", ".pgm")

# Backbones whose opset-11 export OpenCV 4.6 reads (mobilenet_v2's Clip and shufflenet's
# channel shuffle it does not), with the torchvision weights enum that names the cached file.
ARCHS = {
    "resnet18": "ResNet18_Weights",
    "resnet34": "ResNet34_Weights",
    "resnet50": "ResNet50_Weights",
    "mobilenet_v3_small": "MobileNet_V3_Small_Weights",
    "mobilenet_v3_large": "MobileNet_V3_Large_Weights",
    "efficientnet_b0": "EfficientNet_B0_Weights",
}
IMAGENET_MEAN = [0.485, 0.456, 0.406]
IMAGENET_STD = [0.229, 0.224, 0.225]


class UsageError(Exception):
    """A problem with the user's data or arguments, printed without a traceback."""


def name_key(name):
    return "".join(c for c in name.lower() if c.isascii() and c.isalnum())


GRASP_INDEX = {name_key(i): i for i in GRASP_IDS}
GRASP_INDEX.update({name_key(alias): i for alias, i in GRASP_ALIASES.items()})


def grasp_id(name):
    """The server's id for a folder name, or None."""
    return GRASP_INDEX.get(name_key(name))


def say(message):
    print(message, file=sys.stderr, flush=True)


# --- the dataset ---------------------------------------------------------------------------


def scan_split(data, split):
    """{grasp id: (folder name, [image paths])} for DATA/split; UsageError naming bad folders."""
    root = os.path.join(data, split)
    if not os.path.isdir(root):
        raise UsageError(f"{root} is not a directory (expected {data}/{split}/<grasp>/*.jpg)")
    folders = sorted(f for f in os.listdir(root) if os.path.isdir(os.path.join(root, f)))
    unknown = [f for f in folders if grasp_id(f) is None]
    if unknown:
        raise UsageError(
            f"{root}: these folders name no grasp type the server knows: {', '.join(unknown)}.\n"
            f"Known (case, spaces, hyphens and underscores are ignored): {', '.join(GRASP_IDS)}; "
            f"aliases: {', '.join(GRASP_ALIASES)}. Rename them or run --list-grasp-types.")
    classes = {}
    for folder in folders:
        gid = grasp_id(folder)
        if gid in classes:
            raise UsageError(f"{root}: folders '{classes[gid][0]}' and '{folder}' both mean {gid}; "
                             "merge them into one")
        directory = os.path.join(root, folder)
        images = sorted(os.path.join(directory, f) for f in os.listdir(directory)
                        if f.lower().endswith(IMAGE_EXTENSIONS))
        classes[gid] = (folder, images)
    return classes


def read_dataset(data, need_train=True):
    """(labels in output order, train samples, valid samples); samples are (path, index)."""
    valid = scan_split(data, "valid")
    if need_train:
        train = scan_split(data, "train")
        empty = [folder for folder, images in train.values() if not images]
        if empty:
            raise UsageError(f"{data}/train: no images in {', '.join(empty)}")
        if len(train) < 2:
            raise UsageError(f"{data}/train: the server needs 2 or more grasp types, found "
                             f"{len(train)}")
        extra = [valid[g][0] for g in valid if g not in train]
        if extra:
            raise UsageError(f"{data}/valid: {', '.join(extra)} has no folder in {data}/train")
        for gid, (folder, images) in train.items():
            if not valid.get(gid, (None, []))[1]:
                say(f"warning: no valid images for {folder}; its recall will not be measured")
        labels = [g for g in GRASP_IDS if g in train]
    else:
        train = {}
        labels = [g for g in GRASP_IDS if g in valid]
    index = {g: i for i, g in enumerate(labels)}
    train_samples = [(p, index[g]) for g in labels for p in train.get(g, ("", []))[1]]
    valid_samples = [(p, index[g]) for g in labels for p in valid.get(g, ("", []))[1]]
    if not valid_samples:
        raise UsageError(f"{data}/valid holds no images")
    return labels, train_samples, valid_samples


# --- the server's preprocessing (server/vision/preprocessing.cpp, to_blob) -------------------


def read_bgr(path):
    """The image as 8-bit BGR, decoded as the server decodes uploads (cv::imdecode, COLOR)."""
    import cv2
    import numpy as np
    image = cv2.imdecode(np.fromfile(path, dtype=np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise UsageError(f"cannot decode {path}")
    return image


def crop_center(image, fraction):
    if fraction >= 1.0:
        return image
    rows, cols = image.shape[:2]
    width, height = max(1, int(cols * fraction)), max(1, int(rows * fraction))
    x, y = (cols - width) // 2, (rows - height) // 2
    return image[y:y + height, x:x + width]


def resize_like_server(image, width, height, letterbox):
    import cv2
    import numpy as np
    rows, cols = image.shape[:2]
    if not letterbox:
        shrink = cols > width or rows > height
        return cv2.resize(image, (width, height),
                          interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
    scale = min(width / cols, height / rows)
    w, h = max(1, int(cols * scale + 0.5)), max(1, int(rows * scale + 0.5))
    resized = cv2.resize(image, (w, h),
                         interpolation=cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR)
    out = np.zeros((height, width, 3), dtype=image.dtype)
    x, y = int((width - w) / 2.0), int((height - h) / 2.0)
    out[y:y + h, x:x + w] = resized
    return out


def normalize(sized_bgr, spec):
    """An 8-bit HxWx3 BGR image already at the input size to a 3xHxW float32 array."""
    import cv2
    import numpy as np
    image = cv2.cvtColor(sized_bgr, cv2.COLOR_BGR2RGB) if spec["channel_order"] == "RGB" \
        else sized_bgr
    scaled = image.astype(np.float32) * np.float32(1.0 / 255.0)
    scaled = (scaled - np.array(spec["mean"], np.float32)) / np.array(spec["std"], np.float32)
    return np.ascontiguousarray(scaled.transpose(2, 0, 1), dtype=np.float32)


def server_blob(bgr, spec):
    """What the server feeds the network for this image: a 3xHxW float32 array."""
    cropped = crop_center(bgr, spec.get("center_crop", 1.0))
    sized = resize_like_server(cropped, spec["width"], spec["height"],
                               spec.get("resize", "stretch") == "letterbox")
    return normalize(sized, spec)


# --- progress --------------------------------------------------------------------------------


class PlainBar:
    """A progress bar on stderr for when tqdm is not installed: redrawn on a terminal, one
    closing line otherwise."""

    def __init__(self, total, desc):
        self.total, self.desc, self.n, self.postfix = total, desc, 0, ""
        self.start = self.drawn = time.monotonic()
        self.tty = sys.stderr.isatty()

    def update(self, n=1):
        self.n += n
        now = time.monotonic()
        if self.tty and (now - self.drawn > 0.1 or self.n == self.total):
            self.drawn = now
            filled = int(30 * self.n / max(1, self.total))
            sys.stderr.write(f"\r{self.desc} [{'#' * filled}{'.' * (30 - filled)}] "
                             f"{self.n}/{self.total} {self.postfix}\033[K")
            sys.stderr.flush()

    def set_postfix_str(self, text):
        self.postfix = text

    def close(self):
        line = f"{self.desc} {self.n}/{self.total} {self.postfix} " \
               f"({time.monotonic() - self.start:.1f} s)"
        sys.stderr.write(f"\r{line}\033[K\n" if self.tty else line + "\n")
        sys.stderr.flush()


class NoBar(PlainBar):
    def update(self, n=1):
        self.n += n

    def close(self):
        pass


def progress_bar(kind, total, desc):
    if kind == "none":
        return NoBar(total, desc)
    if kind == "auto":
        try:
            from tqdm import tqdm
            return tqdm(total=total, desc=desc, unit="batch", file=sys.stderr, leave=True,
                        dynamic_ncols=True)
        except ImportError:
            pass
    return PlainBar(total, desc)


# --- evaluation --------------------------------------------------------------------------------


def class_report(labels, truth, predicted):
    """Per label precision, recall and support, the accuracy and the confusion matrix
    (rows: truth, columns: prediction)."""
    k = len(labels)
    confusion = [[0] * k for _ in range(k)]
    for t, p in zip(truth, predicted):
        confusion[t][p] += 1
    rows = []
    for i, label in enumerate(labels):
        tp = confusion[i][i]
        predicted_i = sum(confusion[r][i] for r in range(k))
        support = sum(confusion[i])
        rows.append({"grasp": label, "support": support, "predicted": predicted_i,
                     "precision": tp / predicted_i if predicted_i else float("nan"),
                     "recall": tp / support if support else float("nan")})
    correct = sum(confusion[i][i] for i in range(k))
    return {"accuracy": correct / len(truth) if truth else float("nan"), "correct": correct,
            "total": len(truth), "classes": rows, "confusion": confusion}


def print_report(report, labels, out=sys.stdout):
    width = max(len(l) for l in labels + ["grasp"])
    print(f"{'grasp':<{width}}  {'precision':>9}  {'recall':>6}  {'support':>7}", file=out)
    for row in report["classes"]:
        print(f"{row['grasp']:<{width}}  {row['precision']:>9.3f}  {row['recall']:>6.3f}  "
              f"{row['support']:>7}", file=out)
    print(f"accuracy {report['accuracy']:.3f} ({report['correct']}/{report['total']})", file=out)
    print("confusion (rows: truth, columns: prediction, in the order above):", file=out)
    for label, row in zip(labels, report["confusion"]):
        print(f"  {label:<{width}}  " + " ".join(f"{n:>4}" for n in row), file=out)


def softmax(values):
    top = max(values)
    e = [math.exp(v - top) for v in values]
    s = sum(e)
    return [v / s for v in e]


def evaluate_exported(args):
    """--evaluate: the model in OUT_DIR through OpenCV DNN, on DATA/valid."""
    import cv2
    import numpy as np
    with open(os.path.join(args.out_dir, "model.json")) as f:
        meta = json.load(f)
    labels = meta["labels"]
    valid_labels, _, samples = read_dataset(args.data, need_train=False)
    missing = [g for g in valid_labels if g not in labels]
    if missing:
        raise UsageError(f"{args.data}/valid has {', '.join(missing)}, which the model in "
                         f"{args.out_dir} does not predict (it knows {', '.join(labels)})")
    cv2.setNumThreads(args.threads)
    net = cv2.dnn.readNet(os.path.join(args.out_dir, meta["network"]))
    spec = dict(meta["input"])
    spec.setdefault("channel_order", "RGB")
    spec.setdefault("mean", [0, 0, 0])
    spec.setdefault("std", [1, 1, 1])
    truth, predicted, images = [], [], []
    bar = progress_bar(args.progress, len(samples), "evaluate")
    for path, i in samples:
        net.setInput(server_blob(read_bgr(path), spec)[None])
        out = net.forward(meta.get("output_name") or "").reshape(-1).astype(np.float64).tolist()
        probabilities = softmax(out) if meta.get("output", "logits") == "logits" else out
        best = max(range(len(labels)), key=lambda j: probabilities[j])
        truth.append(labels.index(valid_labels[i]))
        predicted.append(best)
        images.append({"path": path, "grasp": valid_labels[i], "predicted": labels[best],
                       "probabilities": dict(zip(labels, probabilities))})
        bar.update()
    bar.close()
    report = class_report(labels, truth, predicted)
    print(f"model {meta['name']} from {args.out_dir}, through OpenCV DNN, on {args.data}/valid:")
    print_report(report, labels)
    report["images"] = images
    return report


# --- training ----------------------------------------------------------------------------------


def seed_everything(seed, threads):
    import numpy as np
    import torch
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:
        pass  # already set by an earlier parallel call; only the intra-op count matters here
    # CPU kernels are deterministic for a fixed thread count; warn about any that is not.
    torch.use_deterministic_algorithms(True, warn_only=True)


def cached_weights_path(arch):
    import torch
    import torchvision
    weights = getattr(torchvision.models, ARCHS[arch]).DEFAULT
    return os.path.join(torch.hub.get_dir(), "checkpoints", os.path.basename(weights.url))


def load_state_dict(path):
    import torch
    # weights_only: a .pth is a pickle, and one from elsewhere must not run code when loaded.
    state = torch.load(path, map_location="cpu", weights_only=True)
    for key in ("state_dict", "model"):
        if isinstance(state, dict) and isinstance(state.get(key), dict):
            state = state[key]
    if not isinstance(state, dict):
        raise ValueError("the file holds no state dict")
    return {k[len("module."):] if k.startswith("module.") else k: v for k, v in state.items()}


def last_linear_name(model):
    import torch
    names = [n for n, m in model.named_modules() if isinstance(m, torch.nn.Linear)]
    return names[-1]


def build_model(args, classes):
    """(model, where its weights came from)."""
    import torch
    import torchvision
    model = getattr(torchvision.models, args.arch)(weights=None)
    source = "trained from scratch"
    path = args.weights
    if path is None and not args.from_scratch:
        cached = cached_weights_path(args.arch)
        if os.path.isfile(cached):
            path = cached
        else:
            say(f"no pretrained {args.arch} weights at {cached} (nothing is downloaded; pass "
                "--weights PATH to use a local file): training from scratch")
    elif args.from_scratch:
        say("--from-scratch: training from scratch")
    if path is not None:
        head = last_linear_name(model)
        own = model.state_dict()
        try:
            state = load_state_dict(path)
        except Exception as e:  # torch.load raises many types for a bad file
            if args.weights is not None:
                raise UsageError(f"cannot load --weights {path}: {e}")
            say(f"cannot load the cached weights {path} ({e}): training from scratch")
            state = None
        if state is not None:
            usable = {k: v for k, v in state.items() if k in own and tuple(v.shape) ==
                      tuple(own[k].shape) and not k.startswith(head + ".")}
            body = [k for k in own if not k.startswith(head + ".")]
            if len(usable) < 0.9 * len(body):
                message = (f"{path} does not look like {args.arch} weights: "
                           f"{len(usable)} of its tensors fit the {len(body)} of the backbone")
                if args.weights is not None:
                    raise UsageError(message)
                say(message + ": training from scratch")
            else:
                model.load_state_dict(usable, strict=False)
                source = f"fine-tuned from {os.path.basename(path)}"
                say(f"starting from {path} ({len(usable)} of {len(body)} backbone tensors)")
    head = last_linear_name(model)
    parent = model.get_submodule(head.rpartition(".")[0]) if "." in head else model
    old = model.get_submodule(head)
    setattr(parent, head.rpartition(".")[2], torch.nn.Linear(old.in_features, classes))
    return model, source


def make_datasets(args, train_samples, valid_samples, spec):
    import numpy as np
    import torch
    import torchvision.transforms as T

    jitter = T.ColorJitter(brightness=0.3, contrast=0.3, saturation=0.3, hue=0.03)

    def uniform(low, high):
        return low + (high - low) * torch.rand(()).item()

    class Train(torch.utils.data.Dataset):
        """Random crops of 60-100% of the area, +-15% in aspect, resized as the server
        resizes, mirrored half the time, colour jittered; all from torch's seeded generator."""

        def __len__(self):
            return len(train_samples)

        def __getitem__(self, i):
            path, label = train_samples[i]
            image = crop_center(read_bgr(path), spec["center_crop"])
            if not args.no_augment:
                rows, cols = image.shape[:2]
                area, aspect = uniform(0.6, 1.0), math.exp(uniform(-0.15, 0.15))
                w = min(cols, max(1, int(round(cols * math.sqrt(area * aspect)))))
                h = min(rows, max(1, int(round(rows * math.sqrt(area / aspect)))))
                x = int(torch.randint(0, cols - w + 1, ()).item())
                y = int(torch.randint(0, rows - h + 1, ()).item())
                image = image[y:y + h, x:x + w]
                if torch.rand(()).item() < 0.5:
                    image = image[:, ::-1]
            sized = resize_like_server(np.ascontiguousarray(image), spec["width"],
                                       spec["height"], spec["resize"] == "letterbox")
            if args.no_augment:
                return torch.from_numpy(normalize(sized, spec)), label
            # Colour jitter works on RGB in [0, 1]; the normalisation follows it.
            rgb = torch.from_numpy(np.ascontiguousarray(sized[:, :, ::-1].transpose(2, 0, 1)))
            rgb = jitter(rgb.float() / 255.0)
            mean = torch.tensor(spec["mean"]).view(3, 1, 1)
            std = torch.tensor(spec["std"]).view(3, 1, 1)
            return (rgb - mean) / std, label

    class Valid(torch.utils.data.Dataset):
        def __len__(self):
            return len(valid_samples)

        def __getitem__(self, i):
            path, label = valid_samples[i]
            return torch.from_numpy(server_blob(read_bgr(path), spec)), label

    return Train(), Valid()


def run_epoch(model, loader, optimizer, bar_kind, desc):
    """Mean loss and accuracy over the loader; trains when an optimizer is given."""
    import torch
    training = optimizer is not None
    model.train(training)
    loss_fn = torch.nn.CrossEntropyLoss(reduction="sum")
    total_loss, correct, count, predictions = 0.0, 0, 0, []
    bar = progress_bar(bar_kind, len(loader), desc)
    with torch.set_grad_enabled(training):
        for images, labels in loader:
            logits = model(images)
            loss = loss_fn(logits, labels)
            if training:
                optimizer.zero_grad()
                (loss / len(labels)).backward()
                optimizer.step()
            predicted = logits.argmax(1)
            predictions += predicted.tolist()
            total_loss += loss.item()
            correct += (predicted == labels).sum().item()
            count += len(labels)
            bar.set_postfix_str(f"loss {total_loss / count:.3f} acc {correct / count:.3f}")
            bar.update()
    bar.close()
    return total_loss / max(1, count), correct / max(1, count), predictions


def recalibrate_batchnorm(model, loader, max_batches=50):
    """Recomputes every BatchNorm's running mean and variance as a plain average over training
    batches with the current weights. Over a few hundred steps the running statistics keep much
    of their start (variance 1; MobileNetV3 moves them at momentum 0.01), and through fifty
    layers that shrinks the eval-mode output to a constant: the network validated and exported
    would not be the one trained."""
    import torch
    layers = [m for m in model.modules() if isinstance(m, torch.nn.modules.batchnorm._BatchNorm)]
    if not layers:
        return
    momenta = [m.momentum for m in layers]
    for m in layers:
        m.reset_running_stats()
        m.momentum = None  # a cumulative average
    model.train()
    with torch.no_grad():
        for i, (images, _) in enumerate(loader):
            if i >= max_batches:
                break
            model(images)
    for m, momentum in zip(layers, momenta):
        m.momentum = momentum


def fold_initializer_identities(model):
    """Constant folding leaves Identity nodes that copy one initializer to the next when
    two folded tensors are equal; OpenCV 4.6 cannot import those, so each gets its own copy."""
    import onnx
    initializers = {t.name: t for t in model.graph.initializer}
    nodes = []
    for node in model.graph.node:
        if node.op_type == "Identity" and node.input[0] in initializers:
            copy_ = onnx.TensorProto()
            copy_.CopyFrom(initializers[node.input[0]])
            copy_.name = node.output[0]
            model.graph.initializer.append(copy_)
        else:
            nodes.append(node)
    del model.graph.node[:]
    model.graph.node.extend(nodes)
    return model


def export_onnx(model, spec, path):
    import onnx
    import torch
    model.eval()
    dummy = torch.zeros(1, 3, spec["height"], spec["width"])
    temporary = path + ".export"
    torch.onnx.export(model, dummy, temporary, opset_version=11, do_constant_folding=True,
                      input_names=["input"], output_names=["logits"],
                      training=torch.onnx.TrainingMode.EVAL)
    graph = fold_initializer_identities(onnx.load(temporary))
    onnx.checker.check_model(graph)
    onnx.save(graph, path)
    os.remove(temporary)


def check_in_opencv(model, onnx_path, valid, count):
    """Runs `count` valid images through torch and through OpenCV DNN: (largest |logit
    difference|, largest |logit|, largest |probability difference|)."""
    import cv2
    import numpy as np
    import torch
    net = cv2.dnn.readNetFromONNX(onnx_path)
    net.setPreferableBackend(cv2.dnn.DNN_BACKEND_OPENCV)
    net.setPreferableTarget(cv2.dnn.DNN_TARGET_CPU)
    model.eval()
    worst = scale = worst_p = 0.0
    picks = np.linspace(0, len(valid) - 1, min(count, len(valid))).round().astype(int)
    for i in sorted(set(picks.tolist())):
        blob = valid[i][0][None]
        with torch.no_grad():
            expected = model(blob).numpy().reshape(-1).astype(np.float64)
        net.setInput(blob.numpy())
        got = net.forward("logits").reshape(-1).astype(np.float64)
        if got.shape != expected.shape:
            raise RuntimeError(f"OpenCV gives {got.shape[0]} outputs, torch {expected.shape[0]}")
        worst = max(worst, float(np.abs(got - expected).max()))
        scale = max(scale, float(np.abs(expected).max()))
        worst_p = max(worst_p, float(np.abs(np.array(softmax(got.tolist())) -
                                            np.array(softmax(expected.tolist()))).max()))
    return worst, scale, worst_p


def write_json(path, value):
    temporary = path + ".tmp"
    with open(temporary, "w") as f:
        json.dump(value, f, indent=2, allow_nan=True)
        f.write("\n")
    os.replace(temporary, path)


def train(args):
    started = time.monotonic()
    labels, train_samples, valid_samples = read_dataset(args.data)  # before the slow imports
    # Idle OpenMP threads spin by default; on a shared CPU that made training six times slower
    # (measured beside two compilers on two cores). Read when torch loads; the caller may override.
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    try:
        import torch
        import torchvision  # noqa: F401 (imported here to fail early with the message below)
    except ImportError as e:
        raise UsageError(f"training needs Debian's python3-torch and python3-torchvision ({e}): "
                         "apt-get install python3-torch python3-torchvision")
    seed_everything(args.seed, args.threads)
    import cv2
    cv2.setNumThreads(1)  # decoding runs beside torch's threads; one each is enough
    # ImageNet's statistics for every start, so a model trained from scratch can later be
    # fine-tuned from pretrained weights without a change of input.
    spec = {"width": args.size, "height": args.size, "channel_order": "RGB",
            "mean": IMAGENET_MEAN, "std": IMAGENET_STD,
            "center_crop": args.center_crop, "resize": args.resize}
    model, source = build_model(args, len(labels))
    counts = [sum(1 for _, i in train_samples if i == k) for k in range(len(labels))]
    say(f"{len(train_samples)} train and {len(valid_samples)} valid images over "
        f"{len(labels)} grasp types: " + ", ".join(f"{l} {c}" for l, c in zip(labels, counts)))
    train_set, valid_set = make_datasets(args, train_samples, valid_samples, spec)
    generator = torch.Generator().manual_seed(args.seed)
    # BatchNorm cannot train on a batch of one, so a ragged last batch is dropped.
    train_loader = torch.utils.data.DataLoader(
        train_set, batch_size=args.batch_size, shuffle=True, generator=generator,
        drop_last=len(train_set) > args.batch_size, num_workers=args.workers)
    valid_loader = torch.utils.data.DataLoader(valid_set, batch_size=args.batch_size,
                                               num_workers=args.workers)
    lr = args.lr if args.lr else (1e-3 if source == "trained from scratch" else 3e-4)
    optimizer = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=args.weight_decay)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimizer, T_max=args.epochs)

    best = None  # (accuracy, -loss, epoch, state, predictions)
    waited = 0
    for epoch in range(1, args.epochs + 1):
        loss, accuracy, _ = run_epoch(model, train_loader, optimizer, args.progress,
                                      f"epoch {epoch}/{args.epochs} train")
        schedule.step()
        recalibrate_batchnorm(model, train_loader)
        valid_loss, valid_accuracy, predictions = run_epoch(model, valid_loader, None,
                                                            args.progress, "  valid")
        improved = best is None or (valid_accuracy, -valid_loss) > (best[0], best[1])
        say(f"epoch {epoch}: train loss {loss:.4f} acc {accuracy:.3f}; valid loss "
            f"{valid_loss:.4f} acc {valid_accuracy:.3f}{' (best)' if improved else ''}")
        if improved:
            best = (valid_accuracy, -valid_loss, epoch, copy.deepcopy(model.state_dict()),
                    predictions)
            waited = 0
        else:
            waited += 1
            if waited >= args.patience:
                say(f"early stop: valid accuracy has not improved for {args.patience} epochs")
                break
    accuracy, _, best_epoch, state, predictions = best
    model.load_state_dict(state)
    training_seconds = time.monotonic() - started

    report = class_report(labels, [i for _, i in valid_samples], predictions)
    print(f"valid, epoch {best_epoch} (torch):")
    print_report(report, labels)

    os.makedirs(args.out_dir, exist_ok=True)
    onnx_path = os.path.join(args.out_dir, "model.onnx")
    export_onnx(model, spec, onnx_path)
    difference, scale, difference_p = check_in_opencv(model, onnx_path, valid_set,
                                                      args.check_images)
    say(f"OpenCV DNN vs torch on {min(args.check_images, len(valid_set))} valid images: "
        f"max |logit difference| {difference:.2e} (logits up to {scale:.1f}), max |probability "
        f"difference| {difference_p:.2e}")
    # float32 rounding grows with the logits' size, so the tolerance scales with them above 1.
    if not difference <= args.tolerance * max(1.0, scale):
        raise UsageError(f"the exported {onnx_path} disagrees with torch by {difference:.3g} "
                         f"(over {args.tolerance:g} x max(1, {scale:.3g})); model.json was not "
                         "written")

    total = sum(counts)
    metadata = {
        "name": args.name or f"grasp-cnn-{args.arch}",
        "kind": "image_cnn",
        "version": args.version,
        "description": (f"{args.arch} {source} on {total} hand crops of {len(labels)} grasp "
                        f"types ({os.path.basename(os.path.abspath(args.data))}); valid "
                        f"accuracy {accuracy:.3f} ({report['correct']}/{report['total']}) at "
                        f"epoch {best_epoch}"),
        "licence": args.licence,
        "network": "model.onnx",
        "labels": labels,
        "input": spec,
        "output": "logits",
        "output_name": "logits",
        "prior": {label: count / total for label, count in zip(labels, counts)},
        "training": {
            "script": "tools/train_grasp_cnn.py", "arch": args.arch, "weights": source,
            "epochs_run": epoch, "best_epoch": best_epoch, "seed": args.seed,
            "threads": args.threads, "batch_size": args.batch_size, "lr": lr,
            "augment": not args.no_augment, "train_counts": dict(zip(labels, counts)),
            "valid_accuracy": accuracy, "seconds": round(training_seconds, 1),
            "opencv_max_logit_difference": difference,
            "opencv_max_probability_difference": difference_p,
        },
    }
    write_json(os.path.join(args.out_dir, "model.json"), metadata)
    say(f"wrote {onnx_path} and model.json; valid accuracy {accuracy:.3f} "
        f"({report['correct']}/{report['total']}); {training_seconds:.1f} s")
    report["opencv_max_logit_difference"] = difference
    report["opencv_max_probability_difference"] = difference_p
    report["seconds"] = training_seconds
    return report


def parse_args(argv):
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("data", nargs="?", help="dataset root with train/ and valid/")
    parser.add_argument("out_dir", nargs="?", help="model directory to write (or --evaluate)")
    parser.add_argument("--evaluate", action="store_true",
                        help="evaluate the exported model in OUT_DIR on DATA/valid; no training")
    parser.add_argument("--report", metavar="FILE", help="also write the results as JSON")
    parser.add_argument("--list-grasp-types", action="store_true",
                        help="print the grasp ids and aliases folder names may use, as JSON")
    parser.add_argument("--arch", choices=sorted(ARCHS), default="resnet18")
    parser.add_argument("--weights", metavar="PATH",
                        help="a local .pth state dict of --arch to start from")
    parser.add_argument("--from-scratch", action="store_true",
                        help="ignore any cached pretrained weights")
    parser.add_argument("--size", type=int, default=224, help="network input side [224]")
    parser.add_argument("--center-crop", type=float, default=1.0,
                        help="fraction of each side kept around the centre, (0, 1] [1]")
    parser.add_argument("--resize", choices=["stretch", "letterbox"], default="stretch")
    parser.add_argument("--epochs", type=int, default=30, help="at most this many [30]")
    parser.add_argument("--patience", type=int, default=5,
                        help="stop after this many epochs without a better valid accuracy [5]")
    parser.add_argument("--batch-size", type=int, default=32)
    parser.add_argument("--lr", type=float, default=None,
                        help="AdamW learning rate [3e-4 fine-tuning, 1e-3 from scratch]")
    parser.add_argument("--weight-decay", type=float, default=1e-4)
    parser.add_argument("--no-augment", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=min(4, os.cpu_count() or 1))
    parser.add_argument("--workers", type=int, default=0, help="image loading processes [0]")
    parser.add_argument("--progress", choices=["auto", "plain", "none"], default="auto",
                        help="auto: tqdm when installed, else a plain bar on stderr")
    parser.add_argument("--check-images", type=int, default=8,
                        help="valid images run through OpenCV DNN after the export [8]")
    parser.add_argument("--tolerance", type=float, default=1e-4,
                        help="largest logit difference OpenCV vs torch accepted, times the largest "
                        "logit when that is above 1 [1e-4]")
    parser.add_argument("--name", help="model name [grasp-cnn-ARCH]")
    parser.add_argument("--version", default="1")
    parser.add_argument("--licence", default="trained on the user's data; the data's terms and "
                        "those of any pretrained weights apply")
    args = parser.parse_args(argv)
    if not args.list_grasp_types and (args.data is None or args.out_dir is None):
        parser.error("DATA and OUT_DIR are required")
    if not 0.0 < args.center_crop <= 1.0:
        parser.error("--center-crop must be in (0, 1]")
    if args.size < 8 or args.size > 4096:
        parser.error("--size must be 8..4096")
    if args.weights is not None and args.from_scratch:
        parser.error("--weights and --from-scratch exclude each other")
    for name in ("epochs", "patience", "batch_size", "threads", "check_images"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    return args


def main(argv):
    args = parse_args(argv)
    try:
        if args.list_grasp_types:
            print(json.dumps({"grasp_types": GRASP_IDS, "aliases": GRASP_ALIASES}, indent=2))
            return 0
        if args.evaluate:
            report = evaluate_exported(args)
        else:
            report = train(args)
        if args.report:
            write_json(args.report, report)
        return 0
    except UsageError as e:
        say(f"train_grasp_cnn: {e}")
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
