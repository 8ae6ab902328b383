#!/usr/bin/env python3
"""Does locbench train a pose regressor as well as a plain PyTorch twin does, on real photos?

    python3 benches/learned_parity.py MANIFEST_DIR [--seeds 3] [--only squeezeposenet,resnet18]
        [--epochs 40] [--extra bn-biased,resize-pil,...] [--bench target/release/bench]

For each network (SqueezePoseNet and ResNet18, width 0.25, 64 x 64 input squashed from the
whole image, batch 16, Adam lr 1e-3, the static loss with beta = 1, the `posenet` head, no
augmentation, no validation split, no learning-rate steps):

1. locbench: writes a suite into a temporary folder (the manifest as `[data.import]`, training
   set `Train` = split `train`, sequence `test`, one `[[learned]]` entry with `repeats = N` from
   seed 0), runs `bench -q run SUITE --reports DIR` with `LOCBENCH_CACHE` in that folder, and
   reads each repeat's median position and rotation error on `test` from results.json (and
   each training's normalization and last training loss from the cache).
2. PyTorch: the same network, initialization, normalization, loss, optimizer and batches,
   written from locbench's code (src/learned/{backbone,layers,model,train,batch,images}.rs),
   over seeds 0 .. N-1, with Adam's epsilon at burn's default 1e-5 and at PyTorch's 1e-8.
3. Prints per network and side the seeds' median errors, their mean and standard deviation,
   the constant predictor (training mean position) as a reference, and whether the means
   differ by less than one standard deviation.

What the twin copies from locbench (and where locbench says so):
- images: decoded to RGB8, resized once to 64 x 64 with image-rs's `Triangle` filter
  (images.rs; ported here exactly: vertical pass in float, then horizontal, rounded to u8),
  scaled to [0, 1]; per-channel mean and population spread over the training images
  (`channel_stats`), pixels `(v - mean) / spread` in f32.
- targets: position standardized by the training mean and population spread per axis;
  quaternion (w, x, y, z) with w >= 0 (batch.rs `target_row`).
- network: backbone.rs / layers.rs. Conv, batch norm (momentum 0.1, eps 1e-5), activation;
  a conv has a bias only without batch norm (none here). Initialization: burn's default
  KaimingUniform(gain 1/sqrt 3) is PyTorch's default (bound 1/sqrt(fan_in) for weight and
  bias), so the twin keeps nn.Conv2d / nn.Linear defaults (every conv of these two networks
  has batch norm, so locbench's He-normal case does not arise). SqueezePoseNet: conv1 3x3/2
  without padding, ceil-mode 3x3/2 max pools after conv1, fire3 and fire5, leaky ReLU 0.1 after
  every conv, no classifier conv, global average. ResNet18: 7x7/2 stem, 3x3/2 max pool with
  padding 1, basic blocks, 1x1 downsample with batch norm where the shape changes.
- head (model.rs, `posenet`): Linear(features, scaled(2048 x width, min 4)), leaky ReLU 0.1,
  Linear(3) for the position and Linear(4) for the orientation divided by (norm + 1e-8).
- loss (model.rs): L_p = mean_b sqrt(|(p - p_gt) * pos_std|^2 + 1e-9) (metres),
  L_o = mean_b sqrt(|q - q_gt|^2 + 1e-9), total L_p + beta L_o.
- training (train.rs): every epoch a new random order of the training images, batches of 16 in
  that order (the last one smaller), Adam (beta1 0.9, beta2 0.999; burn's epsilon is 1e-5),
  no weight decay, no clipping, the last epoch's weights kept.
- evaluation (predict.rs, targets.rs, geometry): eval mode (running statistics), position
  `out * pos_std + pos_mean`, quaternion normalized; position error |c - c_gt|, rotation
  error 2 atan2(|v|, |w|) of q_gt^-1 q_est, in degrees; the median over the test images.

What cannot be the same: the random numbers. Weights are drawn from the same distributions
but not the same values (burn's generator is not PyTorch's), and each epoch's order is a
uniform random permutation on both sides, drawn by different generators. So the comparison is
statistical: seeds against seeds.

`--extra` adds twin rows that change one thing each (all with Adam epsilon 1e-5):
  bn-biased     running variance updated with the biased batch variance (burn's, and
                locbench's kernels'), where PyTorch uses the unbiased one
  resize-pil    PIL's antialiased BILINEAR resize instead of the image-rs port
  tv-init       torchvision's ResNet init (every conv Kaiming-normal, fan-out), not locbench's
A comma-separated list, or `all`.

The lockstep check (on unless `--no-lockstep`) removes the random numbers, for seed 0: locbench
also trains `<net>-init` (1 epoch at lr 1e-9, batches in data set order: its checkpoint holds
the initial weights, and running statistics that only the forward pass made),
`<net>-ordered1` (1 epoch at lr 1e-3, `shuffle = false`) and `<net>-ordered` (all epochs,
`shuffle = false`). The twin loads those initial weights (running statistics reset to 0 and 1)
and trains on the same batches; the script prints
- the forward pass: both sides' loss over the lr-1e-9 epoch and how far apart the running
  mean and variance are after it (PyTorch's unbiased and burn's biased running variance);
- the first epoch at lr 1e-3: how far apart the two sides' weight changes are, against the
  same twin in float64 for scale (on a manifest with exactly 16 training images that epoch is
  one Adam step, so there it compares the gradients and a single update);
- both sides' training loss per epoch and test medians over the whole training.
Each for Adam epsilon 1e-5 and 1e-8.

Needs torch, numpy, PIL (`pip install torch numpy pillow`) and the release binary
(`cargo build --release`). Uses 2 threads (`torch.set_num_threads(2)`).
"""

import argparse
import csv
import json
import math
import os
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image
from torch import nn

REPO = Path(__file__).resolve().parent.parent
WIDTH = 0.25
SIDE = 64
BATCH = 16
LR = 1e-3
BETA = 1.0
NETWORKS = ["squeezeposenet", "resnet18"]
EXTRAS = ["bn-biased", "resize-pil", "tv-init"]


def scaled(c, minimum=1):
    return max(int(round(c * WIDTH)), minimum)


# ---------------------------------------------------------------------------------------------
# Data: the manifest, images as locbench loads them, normalization as locbench computes it.


def read_manifest(root):
    rows = list(csv.DictReader(open(root / "poses.csv")))
    out = {}
    for r in rows:
        q = np.array([float(r[k]) for k in ("qw", "qx", "qy", "qz")])
        q /= np.linalg.norm(q)
        p = np.array([float(r[k]) for k in ("x", "y", "z")])
        out.setdefault(r["split"], []).append((root / r["image"], p, q))
    return out


def triangle_weights(n_in, n_out):
    """image-rs 0.25's `Triangle` resampling weights (sample.rs), as an (n_out, n_in) matrix;
    computed in f32 as image-rs computes them."""
    f32 = np.float32
    ratio = f32(n_in) / f32(n_out)
    sratio = f32(1.0) if ratio < 1.0 else ratio
    support = f32(1.0) * sratio
    w = np.zeros((n_out, n_in), dtype=np.float64)
    for o in range(n_out):
        center = (f32(o) + f32(0.5)) * ratio
        left = int(math.floor(center - support))
        left = min(max(left, 0), n_in - 1)
        right = int(math.ceil(center + support))
        right = min(max(right, left + 1), n_in)
        c = center - f32(0.5)
        ws = []
        for i in range(left, right):
            x = abs((f32(i) - c) / sratio)
            ws.append(f32(1.0) - x if x < 1.0 else f32(0.0))
        ws = np.array(ws, dtype=np.float32)
        ws = ws / ws.sum(dtype=np.float32)
        w[o, left:right] = ws
    return w


def resize_imagers(rgb, w_out, h_out):
    """image::imageops::resize(.., FilterType::Triangle) of an RGB8 array (h, w, 3): vertical
    pass kept in float, horizontal pass, clamped and rounded (half away from zero) to u8."""
    h, w, _ = rgb.shape
    if (w, h) == (w_out, h_out):
        return rgb.copy()
    wv = triangle_weights(h, h_out)
    wh = triangle_weights(w, w_out)
    x = rgb.astype(np.float64)
    t = np.einsum("oh,hwc->owc", wv, x)
    t = np.einsum("pw,owc->opc", wh, t)
    t = np.clip(t, 0, 255)
    return np.floor(t + 0.5).astype(np.uint8)


def load_image(path, resize):
    with Image.open(path) as im:
        im = im.convert("RGB")
        if resize == "pil":
            arr = np.asarray(im.resize((SIDE, SIDE), Image.BILINEAR))
        else:
            arr = resize_imagers(np.asarray(im), SIDE, SIDE)
    return arr.astype(np.float32).transpose(2, 0, 1) / np.float32(255.0)  # [3, h, w] in [0, 1]


def channel_stats(images):
    """images.rs `channel_stats`: per channel mean and population spread, in f64, as f32."""
    x = np.stack(images).astype(np.float64)  # [n, 3, h, w]
    mean = x.mean(axis=(0, 2, 3))
    sq = (x * x).mean(axis=(0, 2, 3))
    std = np.maximum(np.sqrt(np.maximum(sq - mean * mean, 0.0)), 1e-3)
    return mean.astype(np.float32), std.astype(np.float32)


def canonical(q):
    return -q if q[0] < 0 else q


class Data:
    """Training and test tensors for one resize filter and quaternion convention."""

    def __init__(self, splits, resize="imagers", canon=True):
        train, test = splits["train"], splits["test"]
        tr_img = [load_image(p, resize) for p, _, _ in train]
        te_img = [load_image(p, resize) for p, _, _ in test]
        self.pixel_mean, self.pixel_std = channel_stats(tr_img)
        m = self.pixel_mean[None, :, None, None]
        s = self.pixel_std[None, :, None, None]
        self.x_train = torch.from_numpy(((np.stack(tr_img) - m) / s).astype(np.float32))
        self.x_test = torch.from_numpy(((np.stack(te_img) - m) / s).astype(np.float32))
        p_tr = np.stack([p for _, p, _ in train])
        self.pos_mean = p_tr.mean(axis=0)
        self.pos_std = np.maximum(np.sqrt(((p_tr - self.pos_mean) ** 2).mean(axis=0)), 1e-6)
        q_tr = np.stack([canonical(q) if canon else q for _, _, q in train])
        self.y_train = torch.from_numpy(
            np.concatenate([(p_tr - self.pos_mean) / self.pos_std, q_tr], axis=1).astype(np.float32)
        )
        self.p_test = np.stack([p for _, p, _ in test])
        self.q_test = np.stack([canonical(q) for _, _, q in test])
        self.p_train = p_tr


# ---------------------------------------------------------------------------------------------
# Networks, as src/learned/backbone.rs and layers.rs build them.


class BiasedBatchNorm2d(nn.BatchNorm2d):
    """Batch norm whose running variance takes the biased batch variance (burn's)."""

    def forward(self, x):
        if not self.training:
            return super().forward(x)
        mean = x.mean((0, 2, 3))
        var = x.var((0, 2, 3), unbiased=False)
        with torch.no_grad():
            self.running_mean.mul_(1 - self.momentum).add_(self.momentum * mean)
            self.running_var.mul_(1 - self.momentum).add_(self.momentum * var)
        return F.batch_norm(x, None, None, self.weight, self.bias, True, 0.0, self.eps)


BN = nn.BatchNorm2d


class ConvBn(nn.Module):
    """ConvSpec: conv (bias only without batch norm; every conv here has it), batch norm,
    activation. Module names follow locbench's, so that its checkpoints load (see burn_to_torch)."""

    def __init__(self, cin, cout, k, stride=1, padding=None, act="relu"):
        super().__init__()
        padding = k // 2 if padding is None else padding
        self.conv = nn.Conv2d(cin, cout, k, stride, padding, bias=False)
        self.bn = BN(cout, eps=1e-5, momentum=0.1)
        self.act = act

    def forward(self, x):
        y = self.bn(self.conv(x))
        if self.act == "relu":
            return F.relu(y)
        if self.act == "leaky":
            return F.leaky_relu(y, 0.1)
        return y


class Fire(nn.Module):
    def __init__(self, cin, s, e):
        super().__init__()
        self.squeeze = ConvBn(cin, s, 1, act="leaky")
        self.expand1 = ConvBn(s, e, 1, act="leaky")
        self.expand3 = ConvBn(s, e, 3, act="leaky")

    def forward(self, x):
        s = self.squeeze(x)
        return torch.cat([self.expand1(s), self.expand3(s)], 1)


class SqueezePoseNet(nn.Module):
    def __init__(self):
        super().__init__()
        c1 = scaled(64)
        self.conv1 = ConvBn(3, c1, 3, stride=2, padding=0, act="leaky")
        fires, cin = [], c1
        for s, e in [(16, 64), (16, 64), (32, 128), (32, 128), (48, 192), (48, 192), (64, 256), (64, 256)]:
            fires.append(Fire(cin, scaled(s), scaled(e)))
            cin = 2 * scaled(e)
        self.fires = nn.ModuleList(fires)
        self.features = cin

    def forward(self, x):
        x = F.max_pool2d(self.conv1(x), 3, 2, ceil_mode=True)
        for i, f in enumerate(self.fires):
            x = f(x)
            if i in (1, 3):
                x = F.max_pool2d(x, 3, 2, ceil_mode=True)
        return x.mean((2, 3))


class Basic(nn.Module):
    def __init__(self, cin, c, stride):
        super().__init__()
        self.c1 = ConvBn(cin, c, 3, stride)
        self.c2 = ConvBn(c, c, 3, act="none")
        self.down = ConvBn(cin, c, 1, stride, act="none") if stride != 1 or cin != c else None

    def forward(self, x):
        identity = x if self.down is None else self.down(x)
        return F.relu(self.c2(self.c1(x)) + identity)


class ResNet18(nn.Module):
    def __init__(self):
        super().__init__()
        stem = scaled(64)
        self.stem = ConvBn(3, stem, 7, 2)
        blocks, cin = [], stem
        for stage, n in enumerate([2, 2, 2, 2]):
            c = scaled(64 << stage)
            for i in range(n):
                blocks.append(Basic(cin, c, 2 if i == 0 and stage > 0 else 1))
                cin = c
        self.blocks = nn.ModuleList(blocks)
        self.features = cin

    def forward(self, x):
        x = F.max_pool2d(self.stem(x), 3, 2, 1)
        for b in self.blocks:
            x = b(x)
        return x.mean((2, 3))


class Regressor(nn.Module):
    def __init__(self, name):
        super().__init__()
        self.backbone = {"squeezeposenet": SqueezePoseNet, "resnet18": ResNet18}[name]()
        fc = scaled(2048, 4)
        self.fc = nn.Linear(self.backbone.features, fc)
        self.position = nn.Linear(fc, 3)
        self.orientation = nn.Linear(fc, 4)

    def forward(self, x):
        z = F.leaky_relu(self.fc(self.backbone(x)), 0.1)
        q = self.orientation(z)
        q = q / ((q * q).sum(1, keepdim=True).sqrt() + 1e-8)
        return torch.cat([self.position(z), q], 1)


def torch_name(burn_name):
    """A tensor name of locbench's checkpoint as the twin names it."""
    n = burn_name
    for a, b in (("backbone.Squeeze.", "backbone."), ("backbone.Res.", "backbone."),
                 ("head.Posenet.", ""), (".linear.", "."), (".gamma", ".weight"), (".beta", ".bias")):
        n = n.replace(a, b)
    return n


def burn_state(tensors):
    """locbench's checkpoint tensors as a state dict of the twin (Linear weights transposed:
    burn stores them [in, out])."""
    out = {}
    for k, v in tensors.items():
        v = torch.from_numpy(np.array(v))
        if ".linear.weight" in k:
            v = v.t().contiguous()
        out[torch_name(k)] = v
    return out


def torchvision_init(model):
    for m in model.modules():
        if isinstance(m, nn.Conv2d):
            nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")


def loss_fn(out, y, pos_std):
    dp = (out[:, :3] - y[:, :3]) * pos_std
    lp = ((dp * dp).sum(1) + 1e-9).sqrt().mean()
    dq = out[:, 3:] - y[:, 3:]
    lo = ((dq * dq).sum(1) + 1e-9).sqrt().mean()
    return lp + BETA * lo, lp, lo


def rotation_error_deg(q_gt, q_est):
    """2 atan2(|v|, |w|) of q_gt^-1 q_est, in degrees (w, x, y, z order)."""
    w1, v1 = q_gt[0], -q_gt[1:]
    w2, v2 = q_est[0], q_est[1:]
    w = w1 * w2 - v1 @ v2
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    return math.degrees(2 * math.atan2(np.linalg.norm(v), abs(w)))


def evaluate(model, data):
    """Median position (m) and rotation (deg) error on the test split, in eval mode."""
    model.eval()
    with torch.no_grad():
        out = model(data.x_test.to(next(model.parameters()).dtype)).double().numpy()
    pos = out[:, :3] * data.pos_std + data.pos_mean
    pe, re = [], []
    for k in range(len(pos)):
        q = out[k, 3:]
        q = q / np.linalg.norm(q) if np.linalg.norm(q) > 1e-12 else np.array([1.0, 0, 0, 0])
        pe.append(float(np.linalg.norm(pos[k] - data.p_test[k])))
        re.append(rotation_error_deg(data.q_test[k], canonical(q)))
    return float(np.median(pe)), float(np.median(re))


def train_twin(name, data, seed, epochs, eps, variant=None, init=None, shuffle=True,
               snapshot_epochs=(), lr=LR, dtype=torch.float32):
    """Trains one twin. `init`: a state dict to start from (its running statistics reset to
    0 and 1, as a fresh network's); `shuffle=False`: batches in data set order, as locbench's
    `shuffle = false`. Returns a dict: pos, rot (test medians), losses (mean training loss of
    each epoch), seconds, snapshots ({epoch: state dict after that 1-based epoch})."""
    global BN
    BN = BiasedBatchNorm2d if variant == "bn-biased" else nn.BatchNorm2d
    torch.manual_seed(seed)
    model = Regressor(name)
    BN = nn.BatchNorm2d
    if variant == "tv-init":
        torchvision_init(model)
    if init is not None:
        state = {k: v for k, v in init.items() if "running" not in k}
        missing, unexpected = model.load_state_dict(state, strict=False)
        missing = [k for k in missing if "running" not in k and "num_batches" not in k]
        if missing or unexpected:
            sys.exit(f"locbench's checkpoint does not fit the twin: missing {missing}, unexpected {unexpected}")
    model.to(dtype)
    opt = torch.optim.Adam(model.parameters(), lr=lr, betas=(0.9, 0.999), eps=eps, weight_decay=0.0)
    pos_std = torch.tensor(data.pos_std, dtype=dtype)
    rng = np.random.default_rng(seed)
    n = len(data.x_train)
    t0 = time.perf_counter()
    epoch_losses, snapshots = [], {}
    for epoch in range(epochs):
        model.train()
        order = rng.permutation(n) if shuffle else np.arange(n)
        losses = []
        for s in range(0, n, BATCH):
            idx = torch.from_numpy(order[s:s + BATCH])
            out = model(data.x_train[idx].to(dtype))
            total, _, _ = loss_fn(out, data.y_train[idx].to(dtype), pos_std)
            opt.zero_grad(set_to_none=True)
            total.backward()
            opt.step()
            losses.append(total.item())
        epoch_losses.append(sum(losses) / len(losses))
        if epoch + 1 in snapshot_epochs:
            snapshots[epoch + 1] = {k: v.detach().clone() for k, v in model.state_dict().items()}
    seconds = time.perf_counter() - t0
    pos, rot = evaluate(model, data)
    return {"pos": pos, "rot": rot, "losses": epoch_losses, "seconds": seconds,
            "snapshots": snapshots}


# ---------------------------------------------------------------------------------------------
# locbench's checkpoints (burnpack: "NRUB", version u16, CBOR metadata size u32, CBOR
# metadata, tensor data from the next 256-byte boundary)


def _cbor(b, i=0):
    ib = b[i]
    major, info = ib >> 5, ib & 31
    i += 1
    if info < 24:
        val = info
    elif info in (24, 25, 26, 27):
        size = {24: 1, 25: 2, 26: 4, 27: 8}[info]
        if major == 7 and size >= 4:
            return struct.unpack(">f" if size == 4 else ">d", b[i:i + size])[0], i + size
        if major == 7 and size == 2:
            return float(np.frombuffer(b[i:i + 2], dtype=">f2")[0]), i + 2
        val = int.from_bytes(b[i:i + size], "big")
        i += size
    else:
        raise ValueError(f"CBOR: unsupported additional info {info}")
    if major == 0:
        return val, i
    if major == 1:
        return -1 - val, i
    if major == 2:
        return bytes(b[i:i + val]), i + val
    if major == 3:
        return b[i:i + val].decode(), i + val
    if major == 4:
        out = []
        for _ in range(val):
            x, i = _cbor(b, i)
            out.append(x)
        return out, i
    if major == 5:
        out = {}
        for _ in range(val):
            k, i = _cbor(b, i)
            out[k], i = _cbor(b, i)
        return out, i
    if major == 6:
        return _cbor(b, i)
    if major == 7:
        return {20: False, 21: True, 22: None}[val], i
    raise ValueError(f"CBOR: major type {major}")


def read_burnpack(path):
    b = Path(path).read_bytes()
    if b[:4] != b"NRUB":
        raise ValueError(f"{path}: not a burnpack file")
    size = struct.unpack("<I", b[6:10])[0]
    meta, _ = _cbor(b, 10)
    start = -(-(10 + size) // 256) * 256
    out = {}
    for name, d in meta["tensors"].items():
        lo, hi = d["data_offsets"]
        if d["dtype"] != "F32":
            raise ValueError(f"{path}: {name} is {d['dtype']}, not F32")
        shape = [int(x) for x in d["shape"]]
        out[name] = np.frombuffer(b[start + lo:start + hi], dtype="<f4").reshape(shape)
    return out


# ---------------------------------------------------------------------------------------------
# locbench


SUITE_HEAD = """name = "parity"
seed = 0
sequences = ["test"]

[data.import]
format = "manifest"
path = {path}

[[training_sets]]
name = "Train"
splits = ["train"]
"""

LEARNED = """
[[learned]]
name = "{name}"
backbone = "{backbone}"
head = "posenet"
loss = "static"
beta = {beta}
width = {width}
input = [{side}, {side}]
epochs = {epochs}
batch_size = {batch}
lr = {lr}
lr_decay_epochs = []
repeats = {repeats}
shuffle = {shuffle}
seed = 0
"""


def run_locbench(bench, manifest, backbone, entries, work):
    """Runs one suite with a `[[learned]]` entry per `entries` item (name, epochs, lr,
    repeats, shuffle). Returns ({name: [(seed, median position, median rotation)]}, reference
    rows {method: (position, rotation)}, {(name, seed): training record}, wall seconds)."""
    text = SUITE_HEAD.format(path=json.dumps(str(manifest)))
    for e in entries:
        text += LEARNED.format(name=e["name"], backbone=backbone, beta=BETA, width=WIDTH, side=SIDE,
                               epochs=e["epochs"], batch=BATCH, lr=e.get("lr", LR),
                               repeats=e.get("repeats", 1),
                               shuffle="true" if e.get("shuffle", True) else "false")
    suite = work / f"{backbone}.toml"
    suite.write_text(text)
    cache = work / f"cache-{backbone}"
    reports = work / f"reports-{backbone}"
    env = dict(os.environ, LOCBENCH_CACHE=str(cache))
    t0 = time.perf_counter()
    p = subprocess.run([str(bench), "-q", "run", str(suite), "--reports", str(reports)],
                       env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"bench run failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    results = json.loads((reports / "parity" / "results.json").read_text())
    medians = {}
    for e in entries:
        row = next(m for m in results["methods"] if m["method"] == e["name"]
                   and m["training_set"] == "Train" and m["sequence"] == "test")
        if "repeats" in row:
            medians[e["name"]] = [(r["seed"], float(r["median_position_m"]), float(r["median_rotation_deg"]))
                                  for r in row["repeats"]]
        else:
            medians[e["name"]] = [(0, float(row["all"]["median_position_m"]),
                                   float(row["all"]["median_rotation_deg"]))]
    refs = {m["method"]: (float(m["all"]["median_position_m"]), float(m["all"]["median_rotation_deg"]))
            for m in results["methods"] if m["family"] == "reference" and m["sequence"] == "test"}
    trainings = {}
    for d in sorted((cache / "learned").iterdir()):
        meta, log = d / "meta.json", d / "log.json"
        if meta.is_file() and log.is_file():
            meta = json.loads(meta.read_text())
            log = json.loads(log.read_text())
            trainings[(meta["config"]["name"], meta["config"]["seed"])] = {
                "norm": meta["norm"],
                "losses": [e["train_loss"] for e in log["epochs"]],
                "seconds": sum(e["seconds"] for e in log["epochs"]),
                "weights": d / "model.bpk",
            }
    return medians, refs, trainings, wall


# ---------------------------------------------------------------------------------------------
# The table


def mean_sd(v):
    return statistics.mean(v), (statistics.stdev(v) if len(v) > 1 else float("nan"))


def fmt(v, d=2):
    return " ".join(f"{x:.{d}f}" for x in v)


def welch_p(a, b):
    try:
        from scipy import stats
        if len(a) > 1 and len(b) > 1:
            return float(stats.ttest_ind(a, b, equal_var=False).pvalue)
    except ImportError:
        pass
    return float("nan")


def statistics_difference(burn_tensors, twin_state):
    """Largest |locbench - twin| of the batch-norm running statistics, relative to the largest
    |value| of each: (running_mean, running_var)."""
    out = []
    for kind in ("running_mean", "running_var"):
        diff, scale = 0.0, 0.0
        for k, v in burn_tensors.items():
            if kind in k:
                a = torch.from_numpy(np.array(v)).double()
                b = twin_state[torch_name(k)].double()
                diff = max(diff, float((a - b).abs().max()))
                scale = max(scale, float(a.abs().max()))
        out.append(diff / max(scale, 1e-30))
    return tuple(out)


def update_agreement(init, after, twin_after):
    """How alike two trainings' changes of the trained tensors are, from the same start:
    |d_a - d_b| / |d_a| over all of them, and the share of elements whose change has the same
    sign on both sides. `after`: locbench's tensors (burnpack) or a twin's state dict."""
    if not isinstance(next(iter(after.values())), torch.Tensor):
        after = burn_state(after)
    num, den, same, n = 0.0, 0.0, 0, 0
    for k, v0 in init.items():
        if "running" in k:
            continue
        d_lb = after[k].double() - v0.double()
        d_tw = twin_after[k].double() - v0.double()
        num += float(((d_lb - d_tw) ** 2).sum())
        den += float((d_lb ** 2).sum())
        same += int((torch.sign(d_lb) == torch.sign(d_tw)).sum())
        n += d_lb.numel()
    return math.sqrt(num / max(den, 1e-30)), same / max(n, 1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("manifest", type=Path)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--only", default=",".join(NETWORKS))
    ap.add_argument("--epochs", type=int, default=40)
    ap.add_argument("--extra", default="", help=f"extra twin rows: {','.join(EXTRAS)} or all")
    ap.add_argument("--no-lockstep", action="store_true",
                    help="skip the lockstep check (locbench's own initial weights, batches in data set order)")
    ap.add_argument("--bench", type=Path, default=REPO / "target" / "release" / "bench")
    ap.add_argument("--keep", type=Path, help="keep the suites, caches and reports here")
    ap.add_argument("--json", type=Path, help="write every number to this file")
    args = ap.parse_args()
    torch.set_num_threads(2)
    manifest = args.manifest.resolve()
    nets = [n for n in args.only.split(",") if n]
    for n in nets:
        if n not in NETWORKS:
            sys.exit(f"unknown network {n}; one of {NETWORKS}")
    extras = EXTRAS if args.extra == "all" else [e for e in args.extra.split(",") if e]
    for e in extras:
        if e not in EXTRAS:
            sys.exit(f"unknown extra {e}; one of {EXTRAS}")
    seeds = list(range(args.seeds))
    st = args.bench.stat()
    print(f"locbench binary {args.bench}, built {time.strftime('%Y-%m-%d %H:%M:%S', time.localtime(st.st_mtime))}; "
          f"torch {torch.__version__}, {torch.get_num_threads()} threads", flush=True)
    # PyTorch's first training step in a process is slow (kernel set-up): not part of a timing.
    warm = Regressor(nets[0])
    warm(torch.zeros(2, 3, SIDE, SIDE)).sum().backward()

    splits = read_manifest(manifest)
    t0 = time.perf_counter()
    data = {"imagers": Data(splits)}
    print(f"{len(splits['train'])} training and {len(splits['test'])} test images, "
          f"loaded in {time.perf_counter() - t0:.1f} s", flush=True)
    if "resize-pil" in extras:
        data["pil"] = Data(splits, resize="pil")
    d0 = data["imagers"]
    const = [float(np.linalg.norm(p - d0.p_train.mean(0))) for p in d0.p_test]
    const_median = float(np.median(const))

    work = Path(tempfile.mkdtemp(prefix="learned_parity-")) if args.keep is None else args.keep
    work.mkdir(parents=True, exist_ok=True)
    everything = {"epochs": args.epochs, "seeds": seeds, "constant_median_position": const_median,
                  "networks": {}}
    try:
        for name in nets:
            rows, info = [], {}
            entries = [{"name": name, "epochs": args.epochs, "repeats": len(seeds)}]
            if not args.no_lockstep:
                entries += [{"name": f"{name}-init", "epochs": 1, "lr": 1e-9, "shuffle": False},
                            {"name": f"{name}-ordered1", "epochs": 1, "shuffle": False},
                            {"name": f"{name}-ordered", "epochs": args.epochs, "shuffle": False}]
            print(f"{name}: locbench, {len(seeds)} repeats" +
                  ("" if args.no_lockstep else " and 3 lockstep trainings") + " ...", flush=True)
            medians, refs, trainings, wall = run_locbench(args.bench, manifest, name, entries, work)
            rep = medians[name]
            recs = [trainings[(name, s)] for s in seeds]
            rows.append({"side": "locbench", "pos": [r[1] for r in rep], "rot": [r[2] for r in rep],
                         "curves": [r["losses"] for r in recs], "seconds": [r["seconds"] for r in recs]})
            info["locbench_wall_s"] = wall
            info["references"] = refs
            norm = recs[0]["norm"]
            info["normalization_diff"] = {
                "pixel_mean": float(np.abs(np.array(norm["pixel_mean"]) - d0.pixel_mean).max()),
                "pixel_std": float(np.abs(np.array(norm["pixel_std"]) - d0.pixel_std).max()),
                "pos_mean": float(np.abs(np.array(norm["pos_mean"]) - d0.pos_mean).max()),
                "pos_std": float(np.abs(np.array(norm["pos_std"]) - d0.pos_std).max())}
            print(f"  {wall:.1f} s wall; per seed pos {fmt(rows[-1]['pos'])} m, "
                  f"rot {fmt(rows[-1]['rot'], 1)} deg", flush=True)

            variants = [("PyTorch eps 1e-5", 1e-5, None, "imagers"),
                        ("PyTorch eps 1e-8", 1e-8, None, "imagers")]
            for e in extras:
                variants.append((f"PyTorch eps 1e-5 {e}", 1e-5, e, "pil" if e == "resize-pil" else "imagers"))
            for label, eps, variant, dkey in variants:
                print(f"{name}: {label} ...", flush=True)
                res = [train_twin(name, data[dkey], s, args.epochs, eps, variant) for s in seeds]
                rows.append({"side": label, "pos": [r["pos"] for r in res], "rot": [r["rot"] for r in res],
                             "curves": [r["losses"] for r in res], "seconds": [r["seconds"] for r in res]})
                print(f"  {sum(rows[-1]['seconds']):.1f} s; per seed pos {fmt(rows[-1]['pos'])} m, "
                      f"rot {fmt(rows[-1]['rot'], 1)} deg", flush=True)
            info["rows"] = rows

            if not args.no_lockstep:
                init_rec = trainings[(f"{name}-init", 0)]
                init_tensors = read_burnpack(init_rec["weights"])
                init = burn_state(init_tensors)
                after1 = read_burnpack(trainings[(f"{name}-ordered1", 0)]["weights"])
                ordered = trainings[(f"{name}-ordered", 0)]
                lock = {"locbench": {"losses": ordered["losses"], "pos": medians[f"{name}-ordered"][0][1],
                                     "rot": medians[f"{name}-ordered"][0][2],
                                     "forward_loss": init_rec["losses"][0],
                                     "epoch1_loss": trainings[(f"{name}-ordered1", 0)]["losses"][0]}}
                for label, eps, variant in (("twin eps 1e-5", 1e-5, None),
                                            ("twin eps 1e-5 bn-biased", 1e-5, "bn-biased"),
                                            ("twin eps 1e-8", 1e-8, None),
                                            ("twin eps 1e-8 bn-biased", 1e-8, "bn-biased")):
                    print(f"{name}: lockstep {label} ...", flush=True)
                    # The forward pass alone: lr 1e-9 for one epoch, as locbench's `-init`.
                    f = train_twin(name, d0, 0, 1, eps, variant, init=init, shuffle=False,
                                   snapshot_epochs=(1,), lr=1e-9)
                    one = train_twin(name, d0, 0, 1, eps, variant, init=init, shuffle=False,
                                     snapshot_epochs=(1,))
                    r = train_twin(name, d0, 0, args.epochs, eps, variant, init=init, shuffle=False)
                    if label == "twin eps 1e-5":
                        lock_first_twin = [one["snapshots"][1]]
                    lock[label] = {"losses": r["losses"], "pos": r["pos"], "rot": r["rot"],
                                   "forward_loss": f["losses"][0], "epoch1_loss": one["losses"][0],
                                   "forward_stats": statistics_difference(init_tensors, f["snapshots"][1]),
                                   "update": update_agreement(init, after1, one["snapshots"][1])}
                # The floor: the same twin in float64 against float32, one epoch.
                one64 = train_twin(name, d0, 0, 1, 1e-5, None, init=init, shuffle=False,
                                   snapshot_epochs=(1,), dtype=torch.float64)
                one32 = train_twin(name, d0, 0, 1, 1e-5, None, init=init, shuffle=False,
                                   snapshot_epochs=(1,))
                lock["control"] = {
                    "f64_vs_f32": update_agreement(init, one64["snapshots"][1], one32["snapshots"][1]),
                    "f32_vs_f32": update_agreement(init, one32["snapshots"][1], lock_first_twin[0]),
                    "locbench_vs_f64": update_agreement(init, after1, one64["snapshots"][1]),
                    "f64_loss": one64["losses"][0]}
                info["lockstep"] = lock
            everything["networks"][name] = info
    finally:
        if args.keep is None:
            shutil.rmtree(work, ignore_errors=True)

    # The table.
    print()
    print(f"Median errors on the test split ({len(splits['test'])} images), one per seed "
          f"(seeds {seeds[0]}..{seeds[-1]}), {args.epochs} epochs, width {WIDTH}, {SIDE} x {SIDE}, "
          f"batch {BATCH}, Adam lr {LR}, beta {BETA}")
    print(f"Constant predictor (training mean position): median position error {const_median:.2f} m")
    print("| network | side | position per seed (m) | mean ± sd (m) | rotation per seed (°) "
          "| mean ± sd (°) | train loss, last 5 epochs (mean ± sd over seeds) | train s (sum) |")
    print("|" + "---|" * 8)
    for name, net in everything["networks"].items():
        for r in net["rows"]:
            pm, ps = mean_sd(r["pos"])
            rm, rs = mean_sd(r["rot"])
            lm, ls = mean_sd([statistics.mean(c[-5:]) for c in r["curves"]])
            print(f"| {name} | {r['side']} | {fmt(r['pos'])} | {pm:.2f} ± {ps:.2f} | {fmt(r['rot'], 1)} | "
                  f"{rm:.1f} ± {rs:.1f} | {lm:.3f} ± {ls:.3f} | {sum(r['seconds']):.1f} |")
    print()
    for name, net in everything["networks"].items():
        for r, (p, q) in net["references"].items():
            print(f"{name}: locbench reference {r}: {p:.2f} m, {q:.1f}°")
        nd = net["normalization_diff"]
        print(f"{name}: locbench's normalization against the twin's, largest difference: "
              f"pixel mean {nd['pixel_mean']:.1e}, pixel spread {nd['pixel_std']:.1e}, "
              f"position mean {nd['pos_mean']:.1e}, position spread {nd['pos_std']:.1e}")
        print(f"{name}: locbench `bench run` wall time {net['locbench_wall_s']:.1f} s (all its entries; it trains "
              f"two networks side by side, so its 'train s' column, a sum over trainings, exceeds the wall time)")
        base = net["rows"][0]
        for other in net["rows"][1:]:
            for what, key, unit in (("position", "pos", "m"), ("rotation", "rot", "°")):
                am, asd = mean_sd(base[key])
                bm, bsd = mean_sd(other[key])
                sd = max(asd, bsd)
                diff = am - bm
                verdict = "less than" if abs(diff) < sd else "MORE than"
                print(f"{name} {what}: locbench {am:.2f} - {other['side']} {bm:.2f} = {diff:+.2f} {unit}: "
                      f"{verdict} one sd (the larger, {sd:.2f}); Welch p = {welch_p(base[key], other[key]):.2f}")
        if "lockstep" in net:
            lock = net["lockstep"]
            print()
            print(f"{name}, lockstep (seed 0, locbench's initial weights loaded into the twin, batches in "
                  f"data set order, `shuffle = false`): mean training loss per epoch, and test medians")
            marks = [e for e in (1, 2, 3, 5, 10, 20, 30, 40, args.epochs) if e <= args.epochs]
            marks = sorted(set(marks))
            print("| side | " + " | ".join(f"epoch {e}" for e in marks) + " | test pos (m) | test rot (°) |")
            print("|" + "---|" * (len(marks) + 3))
            for label, l in lock.items():
                if label == "control":
                    continue
                print(f"| {label} | " + " | ".join(f"{l['losses'][e - 1]:.4f}" for e in marks) +
                      f" | {l['pos']:.2f} | {l['rot']:.1f} |")
            print(f"{name}, forward pass: one epoch at lr 1e-9 from the same weights and batches; mean loss, and "
                  f"largest |locbench - twin| of the running statistics after it, relative to the largest value:")
            print(f"  locbench: loss {lock['locbench']['forward_loss']:.6f}")
            for label, l in lock.items():
                if "forward_stats" in l:
                    m, v = l["forward_stats"]
                    print(f"  {label}: loss {l['forward_loss']:.6f}, running_mean {m:.1e}, running_var {v:.1e}")
            print(f"{name}, first epoch at lr {LR} ({math.ceil(len(splits['train']) / BATCH)} Adam steps) from the same "
                  f"weights and batches: mean loss, |change_locbench - change_twin| / |change_locbench| over every "
                  f"trained tensor, and the share of elements that moved the same way:")
            print(f"  locbench: loss {lock['locbench']['epoch1_loss']:.6f}")
            for label, l in lock.items():
                if "update" in l:
                    rel, same = l["update"]
                    print(f"  {label}: loss {l['epoch1_loss']:.6f}, relative difference {rel:.3f}, same sign {same:.3f}")
            c = lock["control"]
            print(f"  for scale, eps 1e-5: twin float64 (loss {c['f64_loss']:.6f}) against twin float32: relative difference "
                  f"{c['f64_vs_f32'][0]:.3f}, same sign {c['f64_vs_f32'][1]:.3f}; twin float32 against itself run again: "
                  f"{c['f32_vs_f32'][0]:.3f}, {c['f32_vs_f32'][1]:.3f}; locbench against twin float64: "
                  f"{c['locbench_vs_f64'][0]:.3f}, {c['locbench_vs_f64'][1]:.3f}")
    if args.json:
        args.json.write_text(json.dumps(everything, indent=1, default=str))


if __name__ == "__main__":
    main()
