"""motioncomp.metrics"""
