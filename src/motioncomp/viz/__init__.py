"""motioncomp.viz"""
