"""The Franka FR3: its MuJoCo model, kinematics and Jacobians, differential IK, joint limits, start region, timing."""
