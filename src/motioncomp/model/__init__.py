"""The networks: the DiT-1D denoiser of trajectory tokens and its architecture size presets."""
