"""motioncomp.diffusion"""
