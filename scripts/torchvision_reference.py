#!/usr/bin/env python3
"""Fixtures for tests/pretrained.rs: torchvision backbones with seeded random weights, their
state dicts, fixed inputs and torchvision's own features, so that the test can prove that
locbench's backbones, given the same weights, compute what torchvision's compute.

    pip install torch torchvision safetensors     (for this script only; not a dependency)
    python3 scripts/torchvision_reference.py tests/data/torchvision          # the small ones
    python3 scripts/torchvision_reference.py /tmp/tv --all                   # every backbone

Per backbone NAME it writes NAME.safetensors or NAME.pth (the state dict exactly as
`torch.save(model.state_dict())` or safetensors' `save_file` writes it, classifier included)
and NAME.reference.safetensors:
- `input`: [2, 3, 70, 62] images (odd, unequal sides, so that a transposed axis, a padding
  or a floor-versus-ceil pooling shows);
- `features`: what the backbone puts before its classifier, pooled and flattened, in eval
  mode;
- `features_leaky`: the same with every ReLU a leaky ReLU of slope 0.1, which is how seed 001
  modifies VGG16 and SqueezeNet (locbench's vgg16 and squeezeposenet);
- for mobilenet_v2 only, one training-mode step: `train_features` (batch statistics) and the
  running mean and variance of its first batch norm afterwards.

The small fixtures store fp16 weights (to fit in the repository); the references are computed
from those same rounded weights in fp32, so the comparison still holds at 1e-4.
"""

import argparse
import pathlib

import torch
import torchvision
from safetensors.torch import save_file

SMALL = ["squeezenet1_1", "mobilenet_v2", "mnasnet1_0"]
LARGE = ["resnet18", "resnet34", "resnet50", "vgg16", "vgg16_bn"]
# Which fixtures are written as a pickled .pth (the other reader's path).
PTH = {"mobilenet_v2", "resnet18", "vgg16"}


def features(name, model, x):
    if name.startswith("resnet"):
        m = model
        x = m.maxpool(m.relu(m.bn1(m.conv1(x))))
        x = m.layer4(m.layer3(m.layer2(m.layer1(x))))
        return torch.flatten(m.avgpool(x), 1)
    if name.startswith("vgg"):
        return torch.flatten(model.features(x), 1)
    if name == "mnasnet1_0":
        return model.layers(x).mean([2, 3])
    # squeezenet1_1, mobilenet_v2
    return torch.nn.functional.adaptive_avg_pool2d(model.features(x), 1).flatten(1)


def randomize_norms(model, gen):
    """Batch norms away from their fresh (identity) state, so that the test sees them."""
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            n = m.num_features
            m.weight.data = 0.5 + torch.rand(n, generator=gen)
            m.bias.data = 0.1 * torch.randn(n, generator=gen)
            m.running_mean.data = 0.1 * torch.randn(n, generator=gen)
            m.running_var.data = 0.5 + torch.rand(n, generator=gen)


def leaky(model):
    for parent in model.modules():
        for key, child in parent.named_children():
            if isinstance(child, torch.nn.ReLU):
                setattr(parent, key, torch.nn.LeakyReLU(0.1))
    return model


def write(name, out, fp16):
    gen = torch.Generator().manual_seed(2024)
    torch.manual_seed(2024)
    model = getattr(torchvision.models, name)(weights=None)
    randomize_norms(model, gen)
    if fp16:
        # The model computes with exactly the stored, rounded weights.
        with torch.no_grad():
            for v in model.state_dict().values():
                if v.is_floating_point():
                    v.copy_(v.half().float())
    state = {k: v.half() if fp16 and v.is_floating_point() else v for k, v in model.state_dict().items()}
    model.eval()
    x = torch.randn(2, 3, 70, 62, generator=gen)
    ref = {"input": x}
    with torch.no_grad():
        ref["features"] = features(name, model, x)
        if name.startswith(("vgg", "squeezenet")):
            ref["features_leaky"] = features(name, leaky(model), x)
    if name == "mobilenet_v2":
        model.train()
        with torch.no_grad():
            ref["train_features"] = features(name, model, x)
        bn = model.features[0][1]
        ref["train_running_mean"] = bn.running_mean.clone()
        ref["train_running_var"] = bn.running_var.clone()
    weights = out / (name + (".pth" if name in PTH else ".safetensors"))
    if name in PTH:
        torch.save(state, weights)
    else:
        save_file({k: v.contiguous() for k, v in state.items()}, str(weights))
    save_file({k: v.contiguous().float() for k, v in ref.items()}, str(out / f"{name}.reference.safetensors"))
    print(f"{name}: {weights} ({weights.stat().st_size / 1e6:.1f} MB), features {tuple(ref['features'].shape)}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("out", type=pathlib.Path)
    p.add_argument("--all", action="store_true", help="also the backbones too large for the repository")
    a = p.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    for name in SMALL:
        write(name, a.out, fp16=True)
    if a.all:
        for name in LARGE:
            write(name, a.out, fp16=False)


if __name__ == "__main__":
    main()
