"""Baselines: output shapes, masks, the Chamfer loss, and that they can learn."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from drake_tactile.shape.baselines import (
    PCN,
    DeepSetsEncoder,
    FoldingNet,
    PointNet2Encoder,
    TopNet,
    chamfer_loss,
    farthest_point_sample,
)
from drake_tactile.shape.metrics import chamfer_x1000

torch.set_num_threads(1)


def test_chamfer_loss_matches_metric_without_normalisation():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(70, 3))
    t = chamfer_loss(torch.tensor(a)[None], torch.tensor(b)[None]).item()
    assert np.isclose(1000 * t, chamfer_x1000(a, b, normalize=False), rtol=1e-9)


@pytest.mark.parametrize("cls,n_out", [(FoldingNet, 1024), (PCN, 1024), (TopNet, 1024)])
def test_decoder_baselines_output_and_masking(cls, n_out):
    torch.manual_seed(0)
    net = cls(code=32, hidden=32) if cls is not FoldingNet else cls(code=32, hidden=32)
    x = torch.rand(2, 40, 3) * 2 - 1
    mask = torch.ones(2, 40, dtype=torch.bool)
    mask[1, 20:] = False
    outs = net(x, mask)
    assert outs[-1].shape == (2, n_out, 3)
    # Padding does not change the output of the padded cloud.
    alone = net(x[1:2, :20])[-1]
    torch.testing.assert_close(outs[-1][1:2], alone)


def test_point_encoders_handle_masks_and_empty_clouds():
    torch.manual_seed(0)
    x = torch.rand(2, 30, 3) * 2 - 1
    mask = torch.ones(2, 30, dtype=torch.bool)
    mask[0, 10:] = False
    for enc in (DeepSetsEncoder(8, width=16, hidden=16), PointNet2Encoder(8, hidden=16)):
        mu, logvar = enc(x, mask)
        assert mu.shape == (2, 8) and torch.isfinite(mu).all()
        mu1, _ = enc(x[:1, :10])
        torch.testing.assert_close(mu[:1], mu1, atol=1e-5, rtol=1e-5)
        mu0, _ = enc(torch.zeros(1, 0, 3), torch.zeros(1, 0, dtype=torch.bool))
        assert torch.isfinite(mu0).all()


def test_farthest_point_sample_spreads_and_skips_padding():
    x = torch.tensor([[[0.0, 0, 0], [0.01, 0, 0], [1, 0, 0], [9, 9, 9]]])
    mask = torch.tensor([[True, True, True, False]])
    idx = farthest_point_sample(x, mask, 2)
    assert idx.tolist() == [[0, 2]]


def test_foldingnet_learns_a_fixed_cloud():
    torch.manual_seed(0)
    net = FoldingNet(code=32, grid=(8, 8), hidden=64)
    target = torch.rand(1, 64, 3) * 2 - 1
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    first = None
    for _ in range(80):
        loss = chamfer_loss(net(target)[-1], target)
        first = loss.item() if first is None else first
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert loss.item() < 0.5 * first


def test_time_budget_with_time_based_schedule():
    from drake_tactile.shape.baselines import fit_pointset
    from drake_tactile.shape.data import CloudSampler

    pools = np.random.default_rng(0).uniform(-0.5, 0.5, size=(2, 64, 3))
    sampler = CloudSampler(pools, 32, 0.5, 0.0)
    net = FoldingNet(code=16, grid=(4, 4), hidden=16)
    hist, secs = fit_pointset(
        net, sampler, pools, 0, batch_size=2, target_points=16, time_budget_s=0.3, progress=False, schedule_by_time=True
    )
    assert 0.3 <= secs < 5 and hist and hist[-1]["seconds"] >= 0.3
    with pytest.raises(ValueError, match="time_budget_s"):
        fit_pointset(net, sampler, pools, 1, schedule_by_time=True)
