"""Weight averaging of a run's epoch snapshots (SWA, Izmailov et al. 2018; for deep RL, Nikishin
et al. 2018).

Why: late in a run the snapshots differ by noise the last updates put in them as much as by skill,
and picking one of them by a few episodes on one home (`l2e pick-epoch`) picks that noise too. The
mean of the weights of snapshots from one run, which start from one behaviour-cloned network and
move little, lies in the same basin and averages the noise out instead of selecting on it.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch


def average_snapshots(states: Sequence[dict]) -> dict:
    """One acting checkpoint whose floating-point weights are the mean of `states`' (computed in
    float64, stored in each tensor's own dtype); integer buffers (lookup tables) must be equal in
    all of them and are kept. The counters and the rest of `extra` come from the last state, with
    `averaged_from` recording how many were averaged."""
    if not states:
        raise ValueError("no snapshots to average")
    models = [state["model"] for state in states]
    keys = list(models[-1])
    model_config = _model_config(states[-1])
    for index, model in enumerate(models):
        if list(model) != keys:
            raise ValueError(f"snapshot {index} has other weights than the last: not one model")
        if _model_config(states[index]) != model_config:
            raise ValueError(f"snapshot {index} has another model config than the last")
    averaged = {}
    for key in keys:
        tensors = [model[key] for model in models]
        if any(t.shape != tensors[-1].shape for t in tensors):
            raise ValueError(f"{key}: shapes differ between snapshots")
        if tensors[-1].is_floating_point():
            total = torch.stack([t.to(torch.float64) for t in tensors]).mean(dim=0)
            averaged[key] = total.to(tensors[-1].dtype)
        elif all(torch.equal(t, tensors[-1]) for t in tensors):
            averaged[key] = tensors[-1].clone()
        else:
            raise ValueError(f"{key}: a non-float buffer that differs between snapshots")
    last = states[-1]
    extra = dict(last.get("extra", {})) | {"averaged_from": len(states)}
    return {k: v for k, v in last.items() if k not in ("model", "extra")} | {
        "model": averaged,
        "extra": extra,
    }


def _model_config(state: dict) -> dict | None:
    return state.get("extra", {}).get("config", {}).get("learner", {}).get("model")
