"""motioncomp.robot"""
