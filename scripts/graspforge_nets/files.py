"""Files the training scripts read and write: PNG images as arrays, atomic writes."""
import os

import numpy as np
import torch
from PIL import Image


def read_png(path):
    """uint8 (gray/mask) or uint16/int32 (16-bit depth) 2-D array."""
    im = Image.open(path)
    if im.mode in ("I;16", "I;16B", "I;16L", "I"):
        return np.asarray(im, dtype=np.int32).astype(np.uint16)
    if im.mode not in ("L", "P", "1"):
        im = im.convert("L")
    return np.asarray(im, dtype=np.uint8)


def png_size(path):
    with Image.open(path) as im:
        return im.size  # (width, height)


def atomic_write(path, data, mode="w"):
    d, b = os.path.split(path)
    tmp = os.path.join(d, f".{b}.tmp-{os.getpid()}")
    with open(tmp, mode) as f:
        f.write(data)
    os.replace(tmp, path)


def atomic_torch_save(obj, path):
    d, b = os.path.split(path)
    tmp = os.path.join(d, f".{b}.tmp-{os.getpid()}")
    torch.save(obj, tmp)
    os.replace(tmp, path)
