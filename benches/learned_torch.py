#!/usr/bin/env python3
"""locbench's learned bench against PyTorch on the CPU, side by side in one run.

For each backbone in turn, runs `cargo bench --bench learned` on that backbone alone (training
images per second), then trains the same network in PyTorch with the same settings (width,
square input, batch 8, Adam, the static loss, a GELU head, the same thread count), and repeats
the round ROUNDS times (3 by default), so that both sides of each ratio see the same load on a
shared machine. Prints, per backbone, the median of each side and their ratio (locbench /
PyTorch; 1.0 or more means locbench is at least as fast).

PyTorch is not a dependency of locbench: whoever runs this installs it (`pip install torch`).

    python3 benches/learned_torch.py            # width 0.25, 64 x 64, 2 threads
    LEARNED_BENCH_WIDTH=0.5 python3 benches/learned_torch.py
    LEARNED_BENCH_WIDTH=1 LEARNED_BENCH_INPUT=224 LEARNED_BENCH_N=16 \
        LEARNED_BENCH_ONLY=vgg16,resnet50 python3 benches/learned_torch.py   # the papers' scale

With LEARNED_BENCH_BACKEND=tch, locbench trains on burn's libtorch backend (`--features tch`;
its build takes libtorch from this Python's torch through LIBTORCH_USE_PYTORCH=1).
"""

import os
import re
import statistics
import subprocess
import sys
import time

import torch
from torch import nn

WIDTH = float(os.environ.get("LEARNED_BENCH_WIDTH", "0.25"))
SIDE = int(os.environ.get("LEARNED_BENCH_INPUT", "64"))
N = int(os.environ.get("LEARNED_BENCH_N", "32"))
THREADS = int(os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count())))
BACKEND = os.environ.get("LEARNED_BENCH_BACKEND", "flex")
ROUNDS = int(os.environ.get("ROUNDS", "3"))
# A comma-separated list of backbones to time (all of them by default).
ONLY = os.environ.get("LEARNED_BENCH_ONLY")
BATCH = 8


def scaled(c, minimum=1):
    return max(int(round(c * WIDTH)), minimum)


class ConvBn(nn.Sequential):
    """Convolution (bias only without batch norm), optional batch norm, activation."""

    def __init__(self, cin, cout, k, stride=1, groups=1, bn=True, act="relu", padding=None):
        padding = k // 2 if padding is None else padding
        layers = [nn.Conv2d(cin, cout, k, stride, padding, groups=groups, bias=not bn)]
        if bn:
            layers.append(nn.BatchNorm2d(cout))
        layers.append(
            {
                "relu": nn.ReLU(),
                "relu6": nn.ReLU6(),
                "leaky": nn.LeakyReLU(0.1),
                "none": nn.Identity(),
            }[act]
        )
        super().__init__(*layers)


def vgg16():
    layers, cin = [], 3
    for c, n in [(64, 2), (128, 2), (256, 3), (512, 3), (512, 3)]:
        c = scaled(c)
        for _ in range(n):
            layers.append(ConvBn(cin, c, 3, act="leaky"))
            cin = c
        layers.append(nn.MaxPool2d(2, 2))
    layers.append(nn.Flatten())
    return nn.Sequential(*layers)


class Fire(nn.Module):
    def __init__(self, cin, s, e, bn, act):
        super().__init__()
        self.squeeze = ConvBn(cin, s, 1, bn=bn, act=act)
        self.e1 = ConvBn(s, e, 1, bn=bn, act=act)
        self.e3 = ConvBn(s, e, 3, bn=bn, act=act)

    def forward(self, x):
        s = self.squeeze(x)
        return torch.cat([self.e1(s), self.e3(s)], 1)


def squeezenet(posenet):
    act = "leaky" if posenet else "relu"
    c1 = scaled(64)
    # As torchvision's squeezenet1_1 (and locbench's): conv1 unpadded, ceil-mode pools.
    layers = [ConvBn(3, c1, 3, stride=2, bn=posenet, act=act, padding=0), nn.MaxPool2d(3, 2, ceil_mode=True)]
    cin = c1
    fires = [(16, 64), (16, 64), (32, 128), (32, 128), (48, 192), (48, 192), (64, 256), (64, 256)]
    for i, (s, e) in enumerate(fires):
        layers.append(Fire(cin, scaled(s), scaled(e), posenet, act))
        cin = 2 * scaled(e)
        if i in (1, 3):
            layers.append(nn.MaxPool2d(3, 2, ceil_mode=True))
    layers += [nn.AdaptiveAvgPool2d(1), nn.Flatten()]
    return nn.Sequential(*layers)


class Cbam(nn.Module):
    def __init__(self, c):
        super().__init__()
        h = max(c // 16, 1)
        self.mlp = nn.Sequential(nn.Linear(c, h), nn.ReLU(), nn.Linear(h, c))
        self.spatial = ConvBn(2, 1, 7, bn=False, act="none")

    def forward(self, x):
        avg = x.mean((2, 3))
        mx = x.amax((2, 3))
        x = x * torch.sigmoid(self.mlp(avg) + self.mlp(mx))[:, :, None, None]
        pooled = torch.cat([x.mean(1, keepdim=True), x.amax(1, keepdim=True)], 1)
        return x * torch.sigmoid(self.spatial(pooled))


class Block(nn.Module):
    def __init__(self, cin, c, stride, bottleneck, cbam):
        super().__init__()
        cout = c * (4 if bottleneck else 1)
        if bottleneck:
            self.body = nn.Sequential(
                ConvBn(cin, c, 1), ConvBn(c, c, 3, stride), ConvBn(c, cout, 1, act="none")
            )
        else:
            self.body = nn.Sequential(ConvBn(cin, c, 3, stride), ConvBn(c, c, 3, act="none"))
        self.cbam = Cbam(cout) if cbam else nn.Identity()
        self.down = (
            ConvBn(cin, cout, 1, stride, act="none")
            if stride != 1 or cin != cout
            else nn.Identity()
        )

    def forward(self, x):
        return torch.relu(self.cbam(self.body(x)) + self.down(x))


def resnet(layers, bottleneck, cbam=False):
    stem = scaled(64)
    mods = [ConvBn(3, stem, 7, 2), nn.MaxPool2d(3, 2, 1)]
    cin = stem
    for stage, n in enumerate(layers):
        c = scaled(64 << stage)
        for i in range(n):
            mods.append(Block(cin, c, 2 if i == 0 and stage > 0 else 1, bottleneck, cbam))
            cin = c * (4 if bottleneck else 1)
    mods += [nn.AdaptiveAvgPool2d(1), nn.Flatten()]
    return nn.Sequential(*mods)


class InvertedResidual(nn.Module):
    def __init__(self, cin, cout, t, k, stride, act):
        super().__init__()
        hidden = cin * t
        layers = [ConvBn(cin, hidden, 1, act=act)] if t != 1 else []
        layers += [
            ConvBn(hidden, hidden, k, stride, groups=hidden, act=act),
            ConvBn(hidden, cout, 1, act="none"),
        ]
        self.body = nn.Sequential(*layers)
        self.residual = stride == 1 and cin == cout

    def forward(self, x):
        y = self.body(x)
        return y + x if self.residual else y


def mobilenetv2():
    c0 = scaled(32)
    mods, cin = [ConvBn(3, c0, 3, 2, act="relu6")], c0
    for t, c, n, s in [(1, 16, 1, 1), (6, 24, 2, 2), (6, 32, 3, 2), (6, 64, 4, 2),
                       (6, 96, 3, 1), (6, 160, 3, 2), (6, 320, 1, 1)]:
        c = scaled(c)
        for i in range(n):
            mods.append(InvertedResidual(cin, c, t, 3, s if i == 0 else 1, "relu6"))
            cin = c
    mods += [ConvBn(cin, scaled(1280), 1, act="relu6"), nn.AdaptiveAvgPool2d(1), nn.Flatten()]
    return nn.Sequential(*mods)


def mnasnet():
    c0, c1 = scaled(32), scaled(16)
    mods = [ConvBn(3, c0, 3, 2), ConvBn(c0, c0, 3, groups=c0), ConvBn(c0, c1, 1, act="none")]
    cin = c1
    for t, k, c, n, s in [(3, 3, 24, 3, 2), (3, 5, 40, 3, 2), (6, 5, 80, 3, 2),
                          (6, 3, 96, 2, 1), (6, 5, 192, 4, 2), (6, 3, 320, 1, 1)]:
        c = scaled(c)
        for i in range(n):
            mods.append(InvertedResidual(cin, c, t, k, s if i == 0 else 1, "relu"))
            cin = c
    mods += [ConvBn(cin, scaled(1280), 1), nn.AdaptiveAvgPool2d(1), nn.Flatten()]
    return nn.Sequential(*mods)


BACKBONES = {
    "vgg16": vgg16,
    "squeezeposenet": lambda: squeezenet(True),
    "squeezenet": lambda: squeezenet(False),
    "resnet18": lambda: resnet([2, 2, 2, 2], False),
    "resnet34": lambda: resnet([3, 4, 6, 3], False),
    "resnet50": lambda: resnet([3, 4, 6, 3], True),
    "resnet50-cbam": lambda: resnet([3, 4, 6, 3], True, True),
    "mobilenetv2": mobilenetv2,
    "mnasnet": mnasnet,
}


class Regressor(nn.Module):
    """Backbone and seed 000's GELU heads, as the learned bench trains them."""

    def __init__(self, backbone):
        super().__init__()
        self.backbone = backbone
        f = backbone(torch.zeros(1, 3, SIDE, SIDE)).shape[1]
        h = scaled(1024, 4)
        self.p = nn.Sequential(nn.Linear(f, h), nn.GELU(), nn.Linear(h, 3))
        self.o = nn.Sequential(nn.Linear(f, h), nn.GELU(), nn.Linear(h, 4))

    def forward(self, x):
        f = self.backbone(x)
        q = self.o(f)
        return self.p(f), q / (q.norm(dim=1, keepdim=True) + 1e-8)


def torch_train_images_per_second(name, epochs=3):
    torch.manual_seed(0)
    model = Regressor(BACKBONES[name]())
    model.train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    x = torch.rand(N, 3, SIDE, SIDE)
    p = torch.randn(N, 3)
    q = nn.functional.normalize(torch.randn(N, 4), dim=1)
    per_epoch = []
    for _ in range(epochs):
        t0 = time.perf_counter()
        for s in range(0, N, BATCH):
            pp, qq = model(x[s:s + BATCH])
            lp = (pp - p[s:s + BATCH]).norm(dim=1).mean()
            lo = (qq - q[s:s + BATCH]).norm(dim=1).mean()
            loss = lp + 500.0 * lo
            opt.zero_grad()
            loss.backward()
            opt.step()
        per_epoch.append(N / (time.perf_counter() - t0))
    return statistics.median(per_epoch[1:])


def locbench_train_images_per_second(name):
    env = dict(os.environ, LEARNED_BENCH_WIDTH=str(WIDTH), LEARNED_BENCH_INPUT=str(SIDE),
               LEARNED_BENCH_N=str(N), LEARNED_BENCH_BACKEND=BACKEND, LEARNED_BENCH_ONLY=name)
    command = ["cargo", "bench", "--bench", "learned"]
    if BACKEND == "tch":
        command += ["--features", "tch"]
        env.setdefault("LIBTORCH_USE_PYTORCH", "1")
        # The bench links this torch's libraries; the loader finds them here.
        lib = os.path.join(os.path.dirname(torch.__file__), "lib")
        env["LD_LIBRARY_PATH"] = os.pathsep.join(filter(None, [lib, env.get("LD_LIBRARY_PATH")]))
    out = subprocess.run(command, env=env, check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        m = re.match(r"^(\S+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s", line)
        if m and m.group(1) == name:
            return float(m.group(3))
    raise RuntimeError(f"no figure for {name} in:\n{out}")


def main():
    torch.set_num_threads(THREADS)
    print(f"PyTorch {torch.__version__}: width {WIDTH}, input {SIDE}x{SIDE}, {N} images, "
          f"batch {BATCH}, {THREADS} threads; locbench on {BACKEND}; medians of {ROUNDS} rounds")
    names = ONLY.split(",") if ONLY else list(BACKBONES)
    ours = {name: [] for name in names}
    theirs = {name: [] for name in names}
    for _ in range(ROUNDS):
        for name in names:
            ours[name].append(locbench_train_images_per_second(name))
            theirs[name].append(torch_train_images_per_second(name))
    print(f"{'backbone':<16} {'locbench/s':>11} {'pytorch/s':>10} {'ratio':>7}")
    worst = None
    for name in names:
        rate, other = statistics.median(ours[name]), statistics.median(theirs[name])
        ratio = rate / other
        worst = ratio if worst is None else min(worst, ratio)
        print(f"{name:<16} {rate:>11.1f} {other:>10.1f} {ratio:>7.2f}")
    print(f"slowest ratio {worst:.2f} (target: 1.0 or more for every backbone)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
