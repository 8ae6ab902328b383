#!/usr/bin/env python3
"""The conv bench's layers in PyTorch on the CPU: the same 3 x 3 convolutions of VGG16 at width
0.25 (batch 8, forward + backward of a sum, the input's gradient included), so that the
milliseconds of `cargo bench --bench conv` (on flex, or with CONV_BENCH_BACKEND=tch on libtorch)
have PyTorch's beside them.

PyTorch is not a dependency of locbench: whoever runs this installs it (`pip install torch`).

    python3 benches/conv_torch.py      # env: CONV_BENCH_BATCH, CONV_BENCH_REPS, RAYON_NUM_THREADS
"""

import os
import statistics
import time

import torch

BATCH = int(os.environ.get("CONV_BENCH_BATCH", "8"))
REPS = int(os.environ.get("CONV_BENCH_REPS", "7"))
THREADS = int(os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count())))
# (cin, cout, side), as benches/conv.rs.
LAYERS = [(3, 16, 64), (16, 16, 64), (16, 32, 32), (32, 32, 32), (32, 64, 16), (64, 64, 16),
          (64, 64, 16), (64, 128, 8), (128, 128, 8), (128, 128, 8), (128, 128, 4),
          (128, 128, 4), (128, 128, 4)]


def median_ms(f):
    f()  # warm up
    times = []
    for _ in range(REPS):
        t = time.perf_counter()
        f()
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def main():
    torch.set_num_threads(THREADS)
    print(f"conv bench in PyTorch {torch.__version__}: batch {BATCH}, {THREADS} threads, "
          f"median of {REPS}")
    print(f"{'cin':>5} {'cout':>5} {'side':>5} {'f+b ms':>9} {'fwd ms':>8}")
    total, forwards = 0.0, 0.0
    for cin, cout, side in LAYERS:
        x = torch.randn(BATCH, cin, side, side, requires_grad=True)
        conv = torch.nn.Conv2d(cin, cout, 3, 1, 1)

        def forward_backward():
            conv(x).sum().backward()

        def forward():
            with torch.no_grad():
                conv(x)

        fb, fw = median_ms(forward_backward), median_ms(forward)
        total += fb
        forwards += fw
        print(f"{cin:>5} {cout:>5} {side:>5} {fb:>9.2f} {fw:>8.2f}")
    print(f"total forward + backward {total:.1f} ms, forward {forwards:.1f} ms")


if __name__ == "__main__":
    main()
