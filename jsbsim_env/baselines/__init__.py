"""The baselines room: scripted and zero policies that fly the envs through their public
interface (observations, the observation layout they are handed, the scenario). The task does not
import it; the package's ``__init__`` registers the scripted policy as the task's ``scripted`` prior."""
