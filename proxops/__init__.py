"""The import name ``proxops``, resolvable from the source tree itself.

The repository keeps its specified layout (``master/``, ``units/`` and the
shared ``contract/`` at the top level) and installs them as ``proxops.master``,
``proxops.units`` and ``proxops.contract`` (setup.py's package map). This
folder gives the same names to anything that reads the tree without installing
it: its symbolic links serve static readers (editors, type checkers, jedi),
which follow links but run no code; for an interpreter started in the
repository (its root on ``sys.path``) the package's path is the root itself, so
``proxops.master.runner`` is imported from ``master/runner.py``, not through a
link, and file paths stay what they are in an installed run (README.md, Import names).
"""
import os

__path__ = [os.path.dirname(os.path.dirname(os.path.realpath(__file__)))]
