"""Pictures of motions: end-effector path plots (with a scene's obstacles), camera framing, MP4 videos of paths and physics."""
