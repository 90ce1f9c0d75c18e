//! Trajectories and an MPU6050 error model (see the simulator issue); deterministic from a seed.
