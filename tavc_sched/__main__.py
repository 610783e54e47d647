"""``python -m tavc_sched``: the same as the ``tavc`` console script."""

import sys

from tavc_sched.cli import console

sys.exit(console())
