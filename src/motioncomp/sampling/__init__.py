"""Sampling from denoisers and their compositions.

``denoiser`` (the protocol and its defaults), ``registry`` + ``samplers`` (the sampler registry and
``sample``), ``options`` (each sampler's options dataclass, torch-free), one module per sampler on the
shared ``steps`` and level loop ``levels``: ``ddpm``, ``ddim``, ``ula`` (annealed
Langevin), ``uhmc`` (annealed underdamped HMC), ``smc`` (Feynman-Kac corrected SMC, on the weighted
particles of ``particles``) and ``metropolis`` (``mala`` and ``hmc``, for energy-parameterised
denoisers); ``composition`` + ``groups`` + ``compatibility`` (weighted sums of denoisers),
``baselines`` (interpolate-config), ``rollout`` (samples to trajectory sets) and ``obs`` (initial
states).
"""
