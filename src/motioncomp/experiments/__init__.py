"""motioncomp.experiments"""
