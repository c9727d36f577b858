"""The argument parser of the baselines' commands: a bad argument is one line and exit status 2."""
from __future__ import annotations

import argparse


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):
        """One line (no usage block), exit status 2."""
        self.exit(2, f"{self.prog}: {message}\n")
