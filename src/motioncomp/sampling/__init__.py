"""motioncomp.sampling"""
