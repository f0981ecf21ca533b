"""Where zips saved before the joint replay buffer moved to :mod:`sb3_swarm.common.buffers`
find its class (SB3 stores ``replay_buffer_class`` by import path)."""

from sb3_swarm.common.buffers import JointReplayBuffer

__all__ = ["JointReplayBuffer"]
