"""graspforge's training code, shared by scripts/train_gpnet.py and scripts/train_srnet.py:

  contract  the weights contract (docs/weights.md): preprocessing identical to lib/runtime/weights.cc,
            the GPNet view frame, ONNX export, the contract JSON
  data      the labels manifest, images, visible clouds, meshes, SRNet targets, LabelsDataset
  nets      GPNet, SRNet (a Higher-Order Function network), losses, rotation metrics
  train     arguments and presets, seeding, the training loop with checkpoints
  files     PNG reading, atomic writes

Every name is re-exported here, so scripts write `import graspforge_nets as gn; gn.GPNet(...)`.
"""
import os

# OpenMP threads that spin while waiting make PyTorch ~10x slower on a shared machine; set before torch
# is imported by the modules below.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .files import *  # noqa: E402,F401,F403
from .contract import *  # noqa: E402,F401,F403
from .data import *  # noqa: E402,F401,F403
from .nets import *  # noqa: E402,F401,F403
from .train import *  # noqa: E402,F401,F403
from .train import keep_freed_memory  # noqa: E402

keep_freed_memory()
