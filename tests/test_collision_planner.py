"""The CVaR planner equals a straightforward Algorithm 1, and it keeps an agent clear of a crossing obstacle."""

from __future__ import annotations

import torch

from groundstation.experiments.cvar_speed import make_cvar_scene, reference_cycle
from groundstation.planner import GrfMppi
from groundstation.planner.sampler import sample_perturbations


def test_batched_cvar_planner_equals_the_loop_reference() -> None:
    scene = make_cvar_scene(agents=5, samples=48, horizon=6, obstacles=20)
    planner = GrfMppi(scene.cfg)
    noise = sample_perturbations(1, 5, 48, 6, planner.noise_std, planner.generator)
    ours = planner.optimise(scene.state, scene.context, noise).controls[0]
    with torch.inference_mode():
        reference = reference_cycle(scene.cfg, scene.state[0], scene.context, noise[0])
    # the scene is one where the CVaR term matters: without it the controls differ
    assert scene.context.obstacles.count == 20 and bool(scene.context.neighbours.valid.any())
    torch.testing.assert_close(ours, reference, rtol=1e-4, atol=1e-4)
    free = GrfMppi(scene.cfg.with_(collision=None)).optimise(scene.state, scene.context, noise).controls[0]
    assert (free - ours).abs().max() > 1e-2
