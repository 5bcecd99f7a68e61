"""The task room: scenarios, observations, rewards, metrics, the formation task core and its envs
(PettingZoo, vector, single-UAV Gymnasium), the step records they emit and their rendering."""
