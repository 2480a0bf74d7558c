"""``touchframe batch``: one illustration per subject (× view) of a cohort, on a Dask cluster.

A composition root beside ``touchframe.commands.render``: it wires the data layer (the manifest's
scenes), the one render function (``touchframe.commands.render_job.render``) and ``dask.distributed``,
which runs the tasks (a ``LocalCluster`` of worker processes by default, or an existing
scheduler). Its modules, one job each:

- ``manifest``: the cohort CSV (or ``participants.tsv`` + a path pattern) into subjects;
- ``tasks``: subject × view into picklable tasks, their fingerprints (the rerun's skip), and the
  function each worker runs;
- ``results``: ``results.json``, read back on a rerun and written atomically;
- ``sheet``: the ``index.html`` contact sheet;
- ``cluster``: the Dask client (local or remote), quiet unless asked;
- ``run``: submit, follow, report progress, stop cleanly on Ctrl-C;
- ``cli`` and ``bench``: the ``batch`` and ``bench batch`` commands.
"""
