"""The shell side of the baselines' commands (one line per refusal, exit statuses 2, 130, 141 and 143): the
helpers of ``viscogym.utils.shell``, shared with the ``viscogym`` commands."""
from viscogym.utils.shell import BROKEN_PIPE, INTERRUPTED, OneLineParser, exit_with, run_command

__all__ = ["BROKEN_PIPE", "INTERRUPTED", "OneLineParser", "exit_with", "run_command"]
