"""``viscogym reproduce``: every quantitative result of the paper as a figure, a table and a check.

    viscogym reproduce [NAME ...] [--quick] [--backend local|ray] [--address ADDR] [--out DIR] [--workers N]

Each NAME (default: all, see ``--list``) writes ``DIR/NAME.png`` (simulation with the paper's
analytic prediction drawn over it) and ``DIR/NAME.csv`` (the numbers behind it); the run ends with
``DIR/summary.md`` and ``DIR/summary.csv`` (quantity, the paper's value or claim, this project's
value, agreement within the stated tolerance), also printed; it covers the results of this run (run
without NAME for the whole table: stored points make that cheap). The simulations of all selected
figures run as one sweep (:mod:`viscogym.reproduce.sweep`) whose results are appended to ``DIR/sweep.jsonl``
as they complete: a rerun, or a run of other figures sharing points, only computes what is missing
(``--fresh`` starts over). Every line carries a checksum: an edited or damaged line is computed
again, with a warning. One run at a time per ``DIR`` (a second one fails at once naming the first's
pid); Ctrl-C stops the workers at once (exit status 130), and they end with a killed run.
``--quick`` uses N = 30 and smaller grids (a few minutes on 2 cores); the full run uses N = 50, the
paper's resolution. ``smoke`` (by name only: not a result of the paper) is a tiny sweep that tests
this machinery.

The command's arguments are in :mod:`viscogym.cli.reproduce`; the work is in :mod:`viscogym.reproduce.runner`, the figures in
:mod:`.symmetric`, :mod:`.asymmetric` and :mod:`.elasticity`, the simulations in :mod:`.tasks`.
"""
