"""The two networks (GPNet: a ResNet trunk regressing the 12-vector; SRNet: a Higher-Order Function
network), their losses and the rotation metrics."""

import numpy as np
import torch
import torch.nn as nn
import torchvision


class TinyResNet(nn.Module):
    """ResNet-10 with widths 16-32-64-128 (one BasicBlock a stage): the `--tiny` trunk, small
    enough to commit as a test fixture and to train in CI."""

    def __init__(self, in_ch=1, width=16):
        super().__init__()
        from torchvision.models.resnet import BasicBlock
        w = width
        self.stem = nn.Sequential(nn.Conv2d(in_ch, w, 3, 2, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True))
        layers, cin = [], w
        for i, cout in enumerate([w, 2 * w, 4 * w, 8 * w]):
            stride = 1 if i == 0 else 2
            down = None
            if stride != 1 or cin != cout:
                down = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))
            layers.append(BasicBlock(cin, cout, stride, down))
            cin = cout
        self.layers = nn.Sequential(*layers)
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.out_features = cin

    def forward(self, x):
        return torch.flatten(self.pool(self.layers(self.stem(x))), 1)


def make_trunk(arch, in_ch=1):
    if arch == "tiny":
        return TinyResNet(in_ch)
    ctor = {"resnet18": torchvision.models.resnet18, "resnet34": torchvision.models.resnet34}[arch]
    m = ctor(weights=None)
    m.conv1 = nn.Conv2d(in_ch, 64, 7, 2, 3, bias=False)
    m.out_features = m.fc.in_features
    m.fc = nn.Identity()
    return m


class GPNet(nn.Module):
    """Two parallel trunks (masked gray, masked depth), embeddings concatenated, two FC layers to
    the 12-vector [t, R row-major] in the camera frame; the output is de-normalised in the graph
    (label mean and spread of the training set) so the ONNX output is the label itself. `dropout`
    on the concatenated embedding (training only; not in the exported graph) is off by default."""

    def __init__(self, arch, hidden=256, label_mean=None, label_std=None, dropout=0.0):
        super().__init__()
        self.gray = make_trunk(arch)
        self.depth = make_trunk(arch)
        f = self.gray.out_features * 2
        drop = [nn.Dropout(dropout)] if dropout > 0 else []
        self.head = nn.Sequential(*drop, nn.Linear(f, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, 12))
        self.register_buffer("label_mean", torch.zeros(12) if label_mean is None else label_mean.clone())
        self.register_buffer("label_std", torch.ones(12) if label_std is None else label_std.clone())

    def forward(self, gray, depth):
        e = torch.cat([self.gray(gray), self.depth(depth)], 1)
        return self.head(e) * self.label_std + self.label_mean


def mlp_param_count(layers):
    return sum(layers[i + 1] * layers[i] + layers[i + 1] for i in range(len(layers) - 1))


class SRNet(nn.Module):
    """Higher-Order Function network: an encoder (one trunk over gray and depth stacked as two
    channels) outputs θ, the weights and biases of the mapping MLP f_θ: R^3 -> R^3 that maps unit
    sphere points onto the object's surface. θ layout (the contract): per layer, weights out x in
    row-major then biases; ReLU between layers, none after the last."""

    def __init__(self, arch, mlp_layers, out_scale=0.05, head_gain=None):
        super().__init__()
        self.mlp_layers = list(mlp_layers)
        self.trunk = make_trunk(arch, in_ch=2)
        n = mlp_param_count(self.mlp_layers)
        self.head = nn.Linear(self.trunk.out_features, n)
        # head_gain=None: the head as --tiny was trained (small random weights, gain 1). A number: the head
        # starts at zero (every image gets the base shape, fit_mean_shape) and its output is multiplied by
        # head_gain. Adam moves each weight by about lr a step whatever its gradient's size, so with F
        # features of size ~a, all pulling θ the same way at first, θ moves by ~lr·F·a a step: with a
        # ResNet-18 trunk (F = 512) and lr 1e-3 that is ~0.25 on MLP weights of ~0.1, and the first epoch
        # of the CPU preset blew up (mean loss 205 m²) and never recovered (docs/weights.md).
        self.head_gain = head_gain
        if head_gain is None:
            nn.init.normal_(self.head.weight, std=1e-3)
        else:
            nn.init.zeros_(self.head.weight)
        nn.init.zeros_(self.head.bias)
        # A learned base θ (the mean shape) plus an image-dependent part: standard initialisation,
        # the last layer scaled so that initial outputs are object sized (metres).
        base, scale = [], []
        for i in range(len(self.mlp_layers) - 1):
            lin = nn.Linear(self.mlp_layers[i], self.mlp_layers[i + 1])
            s = out_scale if i == len(self.mlp_layers) - 2 else 1.0
            base += [lin.weight.detach().flatten() * s, lin.bias.detach().flatten() * s]
            scale.append(torch.full((lin.weight.numel() + lin.bias.numel(),), s))
        self.theta_base = nn.Parameter(torch.cat(base).unsqueeze(0))
        self.register_buffer("theta_scale", torch.cat(scale).unsqueeze(0))

    def forward(self, gray, depth):
        delta = self.head(self.trunk(torch.cat([gray, depth], 1)))
        if self.head_gain is not None:
            delta = delta * self.head_gain
        return self.theta_base + delta * self.theta_scale


def fit_mean_shape(model, targets, steps=300, points=512, batch=32, lr=1e-2, seed=0):
    """Fits model.theta_base alone (the shape every image gets while the head is zero) to the training
    targets (N x P x 3): the Chamfer-best single shape, so that training starts from the mean shape
    rather than from the random MLP's blob. Returns the mean Chamfer (m²) of the last 20 steps."""
    gen = torch.Generator().manual_seed(seed)
    base = model.theta_base
    opt = torch.optim.Adam([base], lr=lr)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda k: 0.5 * (1 + np.cos(np.pi * min(k, steps) / steps)))
    layers, last = model.mlp_layers, []
    for _ in range(steps):
        idx = torch.randint(len(targets), (min(batch, len(targets)),), generator=gen)
        tgt = targets[idx]
        if tgt.shape[1] > points:
            tgt = tgt[:, torch.randperm(tgt.shape[1], generator=gen)[:points]]
        pts = sphere_points(len(idx), points, gen)
        loss = chamfer(hof_apply(base.expand(len(idx), -1), pts, layers), tgt).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        last = (last + [float(loss)])[-20:]
    return float(np.mean(last))


def hof_apply(theta, points, layers):
    """f_θ(points): theta B x P, points B x N x 3 -> B x N x 3."""
    x, off = points, 0
    for i in range(len(layers) - 1):
        fin, fout = layers[i], layers[i + 1]
        W = theta[:, off:off + fin * fout].view(-1, fout, fin)
        off += fin * fout
        b = theta[:, off:off + fout].view(-1, 1, fout)
        off += fout
        x = torch.bmm(x, W.transpose(1, 2)) + b
        if i < len(layers) - 2:
            x = torch.relu(x)
    return x


def sphere_points(b, n, generator=None):
    p = torch.randn(b, n, 3, generator=generator)
    return p / p.norm(dim=2, keepdim=True).clamp_min(1e-9)


def chamfer(a, b, chunk_elems=1 << 21):
    """Symmetric Chamfer distance (mean squared nearest distances both ways), per batch item."""
    # Distance matrices of at most chunk_elems floats (8 MB), below glibc's mmap threshold: bigger
    # temporaries are mapped and unmapped on every use, and the page faults cost more than the
    # arithmetic (20x on the CI machine).
    step = max(1, chunk_elems // max(a.shape[1] * b.shape[1], 1))
    if a.shape[0] > step:
        return torch.cat([chamfer(a[i:i + step], b[i:i + step], chunk_elems) for i in range(0, a.shape[0], step)])
    # |a|^2 + |b|^2 - 2 a.b by one batched product: torch.cdist's backward is ~50x slower on CPU.
    d = (a.pow(2).sum(2, keepdim=True) + b.pow(2).sum(2).unsqueeze(1) - 2 * torch.bmm(a, b.transpose(1, 2))).clamp_min(0)
    return d.min(2).values.mean(1) + d.min(1).values.mean(1)


def gpnet_loss(pred, label, lam_t, lam_r, half_turn=False):
    """lam_t |t - t*|^2 + lam_r |R R*^T - I|_F^2. With `half_turn`, against the nearer of R* and R* Rz(pi):
    a parallel-jaw grasp turned half way about its approach axis is the same grasp, and a symmetric
    object (a box) shows both in the same image, so the plain loss would teach their average."""
    t, R = pred[:, :3], pred[:, 3:].view(-1, 3, 3)
    t_star, R_star = label[:, :3], label[:, 3:].view(-1, 3, 3)
    eye = torch.eye(3, dtype=pred.dtype).expand_as(R)
    lt = ((t - t_star) ** 2).sum(1)
    lr = ((R @ R_star.transpose(1, 2) - eye) ** 2).sum((1, 2))
    if half_turn:
        flip = torch.tensor([-1.0, -1.0, 1.0], dtype=pred.dtype, device=pred.device)  # R* Rz(pi): columns x, y negated
        lr = torch.minimum(lr, ((R @ (R_star * flip).transpose(1, 2) - eye) ** 2).sum((1, 2)))
    return lam_t * lt + lam_r * lr


def nearest_rotation(M):
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


HALF_TURN = np.array([-1.0, -1.0, 1.0])  # R Rz(pi): columns x, y negated


def rotation_errors_deg(pred, label, half_turn=False):
    """Angle (degrees) between the nearest rotation of each predicted 3x3 (N x 9 or N x 3 x 3) and its
    label; with `half_turn`, against the nearer of the label and its half turn about the approach axis
    (the rule of gpnet_loss and of `graspforge evaluate`)."""
    P = np.asarray(pred, dtype=np.float64).reshape(-1, 3, 3)
    Y = np.asarray(label, dtype=np.float64).reshape(-1, 3, 3)
    out = []
    for p, y in zip(P, Y):
        R = nearest_rotation(p)
        c = (np.trace(R @ y.T) - 1) / 2
        if half_turn:
            c = max(c, (np.trace(R @ (y * HALF_TURN).T) - 1) / 2)
        out.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.asarray(out)


def mean_rotation(rotations, half_turn=False, iterations=3):
    """The rotation nearest the mean of `rotations` (N x 9 or N x 3 x 3): the best constant answer, what
    a network that ignores its input learns. With `half_turn`, each rotation first takes the branch
    (R or R Rz(pi)) nearer the current mean, so the two halves of a symmetric grasp do not cancel."""
    Rs = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    mean = nearest_rotation(Rs.sum(0)) if not half_turn else Rs[0]
    for _ in range(iterations if half_turn else 0):
        aligned = [r if np.trace(mean @ r.T) >= np.trace(mean @ (r * HALF_TURN).T) else r * HALF_TURN for r in Rs]
        mean = nearest_rotation(np.sum(aligned, 0))
    return mean
