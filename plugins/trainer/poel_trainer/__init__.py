"""The POEL trainer: the run loop and everything around it, as a plugin of the kernel.

``poel run``, ``eval``, ``purpose``, ``config show``, ``demo``,
``experiment``, ``plot``, ``export``, ``diagnose``, ``report`` and
``export-agent`` are its commands (:mod:`.plugin`), registered through
``poel_commands`` like any plugin's. It asks the registry for the task
(:func:`poel_core.task.get_task`, by the name a run records) and for every
backend by name.
"""
