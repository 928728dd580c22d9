"""The links tests import `links` from the checkout (it is not part of the editable install's
package list), and run the end-to-end probes as subprocesses of the project's interpreter."""
from __future__ import annotations

import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
