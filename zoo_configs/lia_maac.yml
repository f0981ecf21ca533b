N30-M5:
  policy: MlpPolicy
  n_timesteps: 90000
  n_envs: 1
  learning_rate: 1.0e-3
  actor_learning_rate: 2.0e-3
  tau: 0.01
  batch_size: 32
  gamma: 1.0
  n_steps: 25
  ent_coef: 0.05
  learning_starts: 3000
  buffer_size: 100000
  train_freq: 1
  gradient_steps: 1
  attention_heads: 4
  policy_kwargs: "dict(hidden=128, n_hidden=2)"
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
