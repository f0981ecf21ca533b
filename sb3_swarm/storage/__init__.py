"""Files this project writes and reads: atomic writes, run folders, training checkpoints and the
swarm metadata of model zips. Imports nothing above :mod:`sb3_swarm.envs`."""
