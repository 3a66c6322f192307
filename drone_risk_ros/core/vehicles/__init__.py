"""The vehicles: trajectories, the CA's flight plan, Brownian diffusion and the drone's reach."""
