"""motioncomp.model"""
