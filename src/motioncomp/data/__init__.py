"""motioncomp.data"""
