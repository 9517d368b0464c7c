#!/usr/bin/env python3
"""``make bench`` entry point (see gfvsi_tools.bench)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gfvsi_tools.bench import main

sys.exit(main())
