"""Parameter sweeps: a task registry, sweep configs, and a runner on Dask or in-process.

* ``tasks``: register a computation with ``@task(name, params=...)``; ``linear`` holds the
  linear-model tasks (``linear-gap``, ``linear-decay``).
* ``config``: the TOML (or YAML) CONFIG naming a task and a grid of parameters and seeds.
* ``keys``: each task's key and seed, from a hash of its canonical configuration.
* ``cache``: atomic per-task result files, for resuming a killed sweep.
* ``runner``: serial, local Dask cluster, or an existing scheduler; the same table bit for bit.

``repro sweep CONFIG`` (``repro.commands.sweep``) is the command line.
"""

from .config import SweepConfig, load, parse
from .keys import TaskSpec
from .runner import RunOptions, SweepResult, run_sweep
from .tasks import Param, Task, get_task, load_all, task

__all__ = ["SweepConfig", "load", "parse", "TaskSpec", "RunOptions", "SweepResult", "run_sweep", "Param", "Task",
           "get_task", "load_all", "task"]
