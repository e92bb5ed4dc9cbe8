"""``motioncomp explore``: a local web app (viser) for composing policies by hand and watching the FR3 move.

``engine`` is the only module here that calls into the rest of the library; ``worker`` keeps
only the latest request; ``scene`` draws the arm and the paths; ``app`` wires the GUI.
"""
