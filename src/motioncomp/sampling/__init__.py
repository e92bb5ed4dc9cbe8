"""Sampling from denoisers and their compositions.

``denoiser`` (the protocol and its defaults), ``registry`` + ``samplers`` (the sampler registry and
``sample``), one module per sampler (``ddpm``, ``ddim``, ``ula``) on the shared ``steps``,
``composition`` + ``groups`` + ``compatibility`` (weighted sums of denoisers), ``baselines``
(interpolate-config), ``rollout`` (samples to trajectory sets) and ``obs`` (initial states).
"""
