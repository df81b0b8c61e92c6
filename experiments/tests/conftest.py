"""The experiments' tests import the probe helpers as the scripts beside them do (``import
probes``); run them with ``pytest experiments/tests`` (the default ``pytest`` does not collect
them)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
