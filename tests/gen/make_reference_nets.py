#!/usr/bin/env python3
"""Reference outputs of the GrabNet / OakInk generation networks for tests/gen/test_networks.cpp.

The architectures are written here from the specification (GENERATION.md section 1; GN =
otaheri/GrabNet grabnet/models/models.py, OGG = oakink/OakInk-Grasp-Generation
lib/models/grabnet/*.py), in PyTorch, independently of the C++ code. Every network gets random
weights from a fixed seed, BatchNorm running statistics included (so that eval-mode BatchNorm
matters), and is saved with torch.save(model.state_dict(), path), the way the released
coarsenet.pt / refinenet.pt were. Inputs and eval-mode outputs go to reference.npz.

Usage: make_reference_nets.py OUT_DIR [coarse|refine]   (default both; needs python3-torch,
numpy comes with it). Each run's reference.npz goes with the state dicts of that run.
"""
import sys

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

B = 3  # batch


class ResBlock(nn.Module):
    def __init__(self, Fin, Fout, n_neurons=256):
        super().__init__()
        self.Fin, self.Fout = Fin, Fout
        self.fc1 = nn.Linear(Fin, n_neurons)
        self.bn1 = nn.BatchNorm1d(n_neurons)
        self.fc2 = nn.Linear(n_neurons, Fout)
        self.bn2 = nn.BatchNorm1d(Fout)
        if Fin != Fout:
            self.fc3 = nn.Linear(Fin, Fout)
        self.ll = nn.LeakyReLU(negative_slope=0.2)

    def forward(self, x):
        xin = x if self.Fin == self.Fout else self.ll(self.fc3(x))
        h = self.ll(self.bn1(self.fc1(x)))
        return self.ll(xin + self.bn2(self.fc2(h)))


class CoarseNet(nn.Module):
    """variant: 'grasp' (GrabNet), 'intent' (CoarseIntentNet), 'handover' (CoarseHandoverNet)."""

    def __init__(self, variant='grasp', n_intents=2, n_neurons=512, latentD=16, in_bps=4096, in_pose=12):
        super().__init__()
        self.variant = variant
        cond = {'grasp': 0, 'intent': latentD, 'handover': in_pose}[variant]
        self.enc_bn0 = nn.BatchNorm1d(in_bps)
        self.enc_bn1 = nn.BatchNorm1d(in_bps + in_pose + cond)
        self.enc_rb1 = ResBlock(in_bps + in_pose + cond, n_neurons)
        self.enc_rb2 = ResBlock(n_neurons + in_bps + in_pose + cond, n_neurons)
        self.enc_mu = nn.Linear(n_neurons, latentD)
        self.enc_var = nn.Linear(n_neurons, latentD)
        self.do = nn.Dropout(p=0.1)
        self.dec_bn1 = nn.BatchNorm1d(in_bps)
        self.dec_rb1 = ResBlock(latentD + in_bps + cond, n_neurons)
        self.dec_rb2 = ResBlock(n_neurons + latentD + in_bps + cond, n_neurons)
        self.dec_pose = nn.Linear(n_neurons, 16 * 6)
        self.dec_trans = nn.Linear(n_neurons, 3)
        if variant == 'intent':
            self.intent_embed = nn.Embedding(n_intents, latentD)
            nn.init.uniform_(self.intent_embed.weight.data, 0, 1)

    def encode(self, bps, rot, transl, cond=None):
        if self.variant == 'intent':
            X = torch.cat([cond, bps, rot, transl], dim=1)
        elif self.variant == 'handover':
            X = torch.cat([bps, rot, transl, cond], dim=1)
        else:
            X = torch.cat([bps, rot, transl], dim=1)
        X0 = self.enc_bn1(X)
        X = self.enc_rb1(X0)
        X = self.enc_rb2(torch.cat([X0, X], dim=1))
        return self.enc_mu(X), F.softplus(self.enc_var(X))

    def decode(self, z, bps, cond=None):
        o = self.dec_bn1(bps)
        if self.variant == 'intent':
            X0 = torch.cat([z, cond, o], dim=1)
        elif self.variant == 'handover':
            X0 = torch.cat([z, o, cond], dim=1)
        else:
            X0 = torch.cat([z, o], dim=1)
        X = self.dec_rb1(X0)
        X = self.dec_rb2(torch.cat([X0, X], dim=1))
        return self.dec_pose(X), self.dec_trans(X)


class RefineNet(nn.Module):
    def __init__(self, handover=False, h_size=512, n_verts=778):
        super().__init__()
        in_size = n_verts * (2 if handover else 1) + 16 * 6 + 3
        self.handover = handover
        self.bn1 = nn.BatchNorm1d(n_verts)
        self.rb1 = ResBlock(in_size, h_size)
        self.rb2 = ResBlock(in_size + h_size, h_size)
        self.rb3 = ResBlock(in_size + h_size, h_size)
        self.out_p = nn.Linear(h_size, 16 * 6)
        self.out_t = nn.Linear(h_size, 3)
        self.dout = nn.Dropout(0.3)

    def iterate(self, h2o, h2h, pose, trans):
        parts = [self.bn1(h2o)] + ([h2h] if self.handover else []) + [pose, trans]
        X0 = torch.cat(parts, dim=1)
        X = self.dout(self.rb1(X0))
        X = self.dout(self.rb2(torch.cat([X, X0], dim=1)))
        X = self.dout(self.rb3(torch.cat([X, X0], dim=1)))
        return pose + self.out_p(X), trans + self.out_t(X)


def crot2rotmat(pose):  # GN grabnet/tools/utils.py#L80-90
    x = pose.view(-1, 3, 2)
    b1 = F.normalize(x[:, :, 0], dim=1)
    b2 = F.normalize(x[:, :, 1] - torch.sum(b1 * x[:, :, 1], dim=1, keepdim=True) * b1, dim=-1)
    return torch.stack([b1, b2, torch.cross(b1, b2, dim=1)], dim=-1)


def rodrigues(aa):  # float64 numpy, (n, 3) -> (n, 3, 3)
    out = []
    for r in aa:
        th = np.linalg.norm(r)
        if th < 1e-12:
            out.append(np.eye(3))
            continue
        k = r / th
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        out.append(np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K)
    return np.array(out)


def randomise(model, gen):
    with torch.no_grad():
        for name, m in model.named_modules():
            if isinstance(m, nn.BatchNorm1d):
                n = m.num_features
                m.weight.copy_(0.5 + torch.rand(n, generator=gen))
                m.bias.copy_(0.1 * torch.randn(n, generator=gen))
                m.running_mean.copy_(0.2 * torch.randn(n, generator=gen))
                m.running_var.copy_(0.5 + torch.rand(n, generator=gen))
                m.num_batches_tracked.fill_(int(torch.randint(1, 10000, (1,), generator=gen)))
    model.eval()


def synthetic_h2o(transl):
    """The distance function the 3-iteration test uses in both languages: depends on the
    decoded translation only, computed in float64 from the float32 state."""
    t = transl.astype(np.float64)
    s = np.abs(t.sum(axis=1, keepdims=True))
    return s + 1e-4 * np.arange(778, dtype=np.float64)[None, :]


def main(out, parts):
    torch.manual_seed(1234)
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(5678)
    ref = {}

    bps = 0.15 * torch.rand(B, 4096, generator=gen)
    rot = torch.tensor(rodrigues(np.random.RandomState(7).normal(0, 1, (B, 3))), dtype=torch.float32).reshape(B, 9)
    transl = 0.1 * torch.randn(B, 3, generator=gen)
    z = torch.randn(B, 16, generator=gen)
    giver = torch.cat([torch.tensor(rodrigues(np.random.RandomState(8).normal(0, 1, (B, 3))),
                                    dtype=torch.float32).reshape(B, 9), 0.1 * torch.randn(B, 3, generator=gen)], 1)
    intent = torch.tensor([0, 1, 1])
    ref.update(bps=bps, rot=rot, transl=transl, z=z, giver_rot=giver[:, :9], giver_transl=giver[:, 9:],
               intent=intent.double())

    with torch.no_grad():
        for variant in ('grasp', 'intent', 'handover') if 'coarse' in parts else ():
            net = CoarseNet(variant)
            randomise(net, gen)
            torch.save(net.state_dict(), f'{out}/coarse_{variant}.pt')
            cond = net.intent_embed.weight[intent] if variant == 'intent' else giver if variant == 'handover' else None
            mu, std = net.encode(bps, rot, transl, cond)
            pose, trans = net.decode(z, bps, cond)
            ref.update({f'coarse_{variant}_mu': mu, f'coarse_{variant}_std': std,
                        f'coarse_{variant}_pose': pose, f'coarse_{variant}_trans': trans,
                        f'coarse_{variant}_params': torch.tensor(float(sum(p.numel() for p in net.parameters())))})
            if variant == 'grasp':
                ref['coarse_grasp_rotmat'] = crot2rotmat(pose).reshape(B, 16, 9)

        h2o = 0.05 * torch.rand(B, 778, generator=gen)
        h2h = 0.2 * torch.rand(B, 778, generator=gen)
        start_aa = np.random.RandomState(9).normal(0, 0.5, (B, 16, 3))
        start_rot = rodrigues(start_aa.reshape(-1, 3)).reshape(B, 16, 3, 3)
        pose6d = torch.tensor(start_rot[..., :2].reshape(B, 96), dtype=torch.float32)
        ref.update(h2o=h2o, h2h=h2h, pose6d=pose6d, start_aa=torch.tensor(start_aa.reshape(B, 48)))
        for variant in ('grasp', 'handover') if 'refine' in parts else ():
            net = RefineNet(handover=variant == 'handover')
            randomise(net, gen)
            sd = net.state_dict()
            if variant == 'grasp':  # GN's trainer may save its MANO layer with the RefineNet (quirk)
                sd['rhm_train.betas'] = torch.zeros(1, 10)
            torch.save(sd, f'{out}/refine_{variant}.pt')
            p, t = net.iterate(h2o, h2h, pose6d, transl)
            ref.update({f'refine_{variant}_pose': p, f'refine_{variant}_trans': t,
                        f'refine_{variant}_params': torch.tensor(float(sum(q.numel() for q in net.parameters())))})
            # Three iterations from the start pose with the synthetic distances.
            p, t = pose6d, transl
            for i in range(3):
                d = torch.tensor(synthetic_h2o(t.numpy()), dtype=torch.float32)
                p, t = net.iterate(d, d, p, t)
            ref.update({f'refine3_{variant}_pose': p, f'refine3_{variant}_trans': t,
                        f'refine3_{variant}_rotmat': crot2rotmat(p).reshape(B, 16, 9)})

    np.savez(f'{out}/reference.npz', **{k: v.detach().numpy() for k, v in ref.items()})
    print(f'wrote {len(ref)} arrays and the {" and ".join(parts)} state dicts to {out}')


if __name__ == '__main__':
    main(sys.argv[1], sys.argv[2:] or ['coarse', 'refine'])
