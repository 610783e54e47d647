"""``python -m tavc_sched.cli``: the same as the ``tavc`` console script."""

import sys

from tavc_sched.cli import console

sys.exit(console())
