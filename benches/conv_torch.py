#!/usr/bin/env python3
"""The conv bench's table in PyTorch on the CPU: for each convolution of VGG16 and ResNet50 at
the learned bench's setting (width 0.25, 64 x 64, batch 8), the forward, the input gradient,
the weight gradient and the batch norm (or bias) with its ReLU, forward and backward together,
in milliseconds, so that `cargo bench --bench conv` has PyTorch's figures beside its own.
The gradients are PyTorch's own kernels (aten's convolution_backward), one output at a time.

PyTorch is not a dependency of locbench: whoever runs this installs it (`pip install torch`).

    python3 benches/conv_torch.py   # env: CONV_BENCH_BATCH, CONV_BENCH_SIDE, CONV_BENCH_WIDTH,
                                    # CONV_BENCH_REPS, RAYON_NUM_THREADS
"""

import os
import statistics
import time

import torch

BATCH = int(os.environ.get("CONV_BENCH_BATCH", "8"))
SIDE = int(os.environ.get("CONV_BENCH_SIDE", "64"))
WIDTH = float(os.environ.get("CONV_BENCH_WIDTH", "0.25"))
REPS = int(os.environ.get("CONV_BENCH_REPS", "7"))
THREADS = int(os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count())))


def scaled(c):
    return max(int(round(c * WIDTH)), 1)


def vgg16():
    """(cin, cout, k, stride, side, count, bn), as benches/conv.rs."""
    layers, cin, side = [], 3, SIDE
    for c, n in [(64, 2), (128, 2), (256, 3), (512, 3), (512, 3)]:
        for _ in range(n):
            layers.append((cin, scaled(c), 3, 1, side, 1, False))
            cin = scaled(c)
        side //= 2
    return layers


def resnet50():
    stem = scaled(64)
    layers = [(3, stem, 7, 2, SIDE, 1, True)]
    cin, side = stem, SIDE // 4
    for stage, n in enumerate([3, 4, 6, 3]):
        c = scaled(64 << stage)
        s = 2 if stage > 0 else 1
        after = side // s
        layers += [(cin, c, 1, 1, side, 1, True), (c, c, 3, s, side, 1, True),
                   (c, 4 * c, 1, 1, after, 1, True), (cin, 4 * c, 1, s, side, 1, True),
                   (4 * c, c, 1, 1, after, n - 1, True), (c, c, 3, 1, after, n - 1, True),
                   (c, 4 * c, 1, 1, after, n - 1, True)]
        cin, side = 4 * c, after
    return layers


def median_ms(f):
    f()  # warm up
    times = []
    for _ in range(REPS):
        t = time.perf_counter()
        f()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def measure(cin, cout, k, stride, side, bn):
    x = torch.randn(BATCH, cin, side, side)
    w = torch.randn(cout, cin, k, k) * 0.1
    p = k // 2
    y = torch.nn.functional.conv2d(x, w, None, stride, p)
    dy = torch.randn_like(y)

    def grad(mask):
        return torch.ops.aten.convolution_backward(
            dy, x, w, None, [stride] * 2, [p] * 2, [1, 1], False, [0, 0], 1, mask)

    def norm():
        z = y.clone().requires_grad_()
        if bn:
            out = torch.nn.functional.batch_norm(z, None, None, gamma, beta, training=True)
        else:
            out = z + beta.view(1, -1, 1, 1)
        torch.relu(out).backward(dy)

    gamma = torch.ones(cout, requires_grad=True)
    beta = torch.zeros(cout, requires_grad=True)
    with torch.no_grad():
        fwd = median_ms(lambda: torch.nn.functional.conv2d(x, w, None, stride, p))
        dx = median_ms(lambda: grad([True, False, False]))
        dw = median_ms(lambda: grad([False, True, False]))
    return [fwd, dx, dw, median_ms(norm)]


def main():
    torch.set_num_threads(THREADS)
    print(f"conv bench in PyTorch {torch.__version__}: width {WIDTH}, {SIDE}x{SIDE}, batch {BATCH}, "
          f"{THREADS} threads, median of {REPS}; ms per layer (times its count)")
    for name, layers in [("vgg16", vgg16()), ("resnet50", resnet50())]:
        print(f"\n{name}")
        print(f"{'cin':>5} {'cout':>5} {'k':>2} {'s':>2} {'side':>4} {'n':>3} | "
              f"{'fwd':>7} {'dx':>7} {'dw':>7} {'norm':>7}")
        total = [0.0] * 4
        for cin, cout, k, s, side, n, bn in layers:
            if n == 0:
                continue
            t = [n * v for v in measure(cin, cout, k, s, side, bn)]
            total = [a + b for a, b in zip(total, t)]
            print(f"{cin:>5} {cout:>5} {k:>2} {s:>2} {side:>4} {n:>3} | "
                  + " ".join(f"{v:>7.2f}" for v in t))
        print(f"{'total':>27} | " + " ".join(f"{v:>7.1f}" for v in total))
        print(f"{name}: pytorch {sum(total):.1f} ms per step of these layers")


if __name__ == "__main__":
    main()
