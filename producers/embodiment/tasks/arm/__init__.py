"""The arms' class task: reach to a goal with gravity on (``arm.task``, ``arm.expert``,
``arm.episodes``; docs/tasks.md)."""
