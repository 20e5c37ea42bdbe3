"""Peers: the same Müller step in Taichi and in NVIDIA Warp, beside glsph, in one run.

`glsph bench --peers` (scripts/peers.py) times each peer and glsph at each grid on the same
blocks, in both regimes (h = 0.2, the paper's, and h = 2.4 spacings), and states glsph's
force error against the float64 direct sums. Each peer is an honest implementation of the
model of peers/model.py (a neighbour grid rebuilt every step, nothing precomputed across
steps, float32) and is checked against glsph.reference.baseline's step on its first step
before it is timed: `first_step_error`.

Modules: model (the numbers the peers share), taichi_peer, warp_peer, run (the side-by-side
measurement and its tables). The peers need the optional extra: pip install -e .[peers].
"""
from __future__ import annotations

import importlib

import numpy as np

from ...accuracy import gravity_unit
from ....reference import baseline
from .model import PeerModel, peer_model

PEERS = {"taichi": ("taichi", ".taichi_peer"), "warp": ("warp", ".warp_peer")}


def available(name: str) -> bool:
    """True when the peer's package imports."""
    try:
        importlib.import_module(PEERS[name][0])
    except ImportError:
        return False
    return True


def make_peer(name: str, params, x, v, device: str = "cpu", threads: int = 2):
    """A peer holding the state (x, v): .step(), .sync(), .read() -> float64 (x, v)."""
    module = importlib.import_module(PEERS[name][1], __name__)
    alive = np.ones(len(x), bool)
    if np.asarray(x).shape[1] == 4:
        alive = np.asarray(x)[:, 3] > 0.5
    if not alive.all():
        raise ValueError("the peers hold alive particles only")
    return module.make(peer_model(params), x, v, device=device, threads=threads)


def first_step_error(peer, x, v, params) -> dict:
    """Step the peer once from (x, v) and compare with the float64 baseline's step (the direct
    sums by cell list, glsph.reference.baseline): the velocity error over dt in units of |g|
    (the acceleration's error, through the collision rule where a particle hits the box) and
    the position error in units of h; RMS and max over the particles."""
    ref = baseline.step(x, v, np.ones(len(x), bool), params)
    peer.step()
    peer.sync()
    px, pv = peer.read()
    acc = np.linalg.norm(pv - ref["velocity"], axis=1) / (params.dt * gravity_unit(params))
    pos = np.linalg.norm(px - ref["position"], axis=1) / params.h
    scale = np.linalg.norm(ref["velocity"] - np.asarray(v, np.float64)[:, :3], axis=1) / (
        params.dt * gravity_unit(params))
    return {"accel_g_rms": float(np.sqrt(np.mean(acc ** 2))), "accel_g_max": float(acc.max()),
            "position_h_max": float(pos.max()), "accel_scale_g_rms": float(np.sqrt(np.mean(scale ** 2))),
            "finite": bool(np.isfinite(px).all() and np.isfinite(pv).all())}


__all__ = ["PEERS", "PeerModel", "available", "first_step_error", "make_peer", "peer_model"]
